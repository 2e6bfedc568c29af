"""Benchmark: GOM's speed, single-threaded, against its competitors in the same run.

1. Throughput on the paper's model (20 simulated trials, 940 frames): the
   batched solver (the C kernel, the default; Numba's kernel, alternated with
   it; the pure-numpy path), the per-frame
   ``scipy.optimize.least_squares`` reference, and a per-frame Python
   Gauss–Newton loop.
2. Real data: bilateral GOM against OpenSim 4.6's ``InverseKinematicsTool``
   on subject01's walk (151 frames), with and without start-up, the two alternated
   run by run. Skipped, and said so, where ``opensim`` cannot be imported
   (``uv sync --extra bench``).
3. Scaling: time against trials (20, 100, 1,000), frames per trial (47,
   1,000, 10,000, 100,000; long trials repeat the gait cycle with a fresh
   artefact draw per cycle and are solved in chunks), and segments (3, 5,
   7); peak memory (max RSS) of each frames case in its own process; the
   fitted log–log exponent in frames from 1,000 to 100,000.

One core: the process is pinned to CPU 0 and every BLAS/OpenMP/Numba pool is
set to one thread before numpy is imported. Each time is the median of
``--repeats`` runs. Writes results/bench/{gom_throughput,opensim,scaling}.csv,
results/bench/scaling.png, and rows of results/bench/summary.csv. Never part
of the tests.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS", "VECLIB_MAXIMUM_THREADS"):
    os.environ[_v] = "1"
if hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

import argparse  # noqa: E402
import json  # noqa: E402
import resource  # noqa: E402
import shutil  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "bench"
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_workflow import update_summary  # noqa: E402


def median_time(f, repeats: int) -> float:
    return median_times_alternated([f], repeats)[0]


def median_times_alternated(fs, repeats: int) -> list[float]:
    """The median time of each of ``fs``, run in turn ``repeats`` times (a drift of the machine's speed hits them alike)."""
    ts: list[list[float]] = [[] for _ in fs]
    for _ in range(repeats):
        for f, t in zip(fs, ts, strict=True):
            t0 = time.perf_counter()
            f()
            t.append(time.perf_counter() - t0)
    return [statistics.median(t) for t in ts]


def config() -> dict:
    """config.yaml validated against the workflow's schema, its defaults filled, as the workflow reads it."""
    from snakemake.utils import validate

    with open(ROOT / "config.yaml", encoding="utf-8") as f:
        cfg = yaml.safe_load(f)
    validate(cfg, str(ROOT / "workflow" / "schemas" / "config.schema.yaml"))
    return cfg


def paper_setup(n_trials: int):
    from bonepose.experiment.settings import ArtefactSettings, DataSettings, SimulationSettings, TruthSettings
    from bonepose.experiment.simulation import calibrate_experiment, simulate_trial, true_motion
    from bonepose.methods.gom import GomOptions

    cfg = config()
    sim = SimulationSettings(
        seed=int(cfg["seed"]), trials=max(n_trials, int(cfg["trials"])), artefact=ArtefactSettings(**cfg["artefact"])
    )
    data = DataSettings(**cfg["data"]).under(ROOT)
    model = calibrate_experiment(data)
    truth = true_motion(model, data, TruthSettings(**cfg["truth"]), GomOptions(**cfg["gom"]))
    return sim, model, truth, [simulate_trial(model, truth, sim, k).markers for k in range(n_trials)]


def python_gauss_newton(model, markers, xtol=1e-12, max_iter=50):
    """Per-frame Gauss–Newton in plain numpy: one frame, one iteration at a time."""
    from bonepose.methods import gom

    q0, w, _ = gom.start(model, markers, gom.GomOptions())
    problem = gom.Problem(model)
    for k in range(len(markers)):
        q = q0.take([k])
        for _ in range(max_iter):
            H, g, _c = problem.normal_equations(q, markers[k : k + 1], w[k : k + 1])
            d = -np.linalg.solve(H[0], g[0])
            q = problem.retract(q, d[None])
            if np.abs(d).max() < xtol:
                break


def throughput(repeats: int) -> dict[str, tuple[float, str]]:
    from bonepose.methods import gom

    _, model, _, trials = paper_setup(20)
    frames = sum(len(t) for t in trials)
    few = trials[:2]
    few_frames = sum(len(t) for t in few)
    gom.reconstruct_many(model, trials)  # compile / warm the cache
    rows = []

    def add(name, n, t):
        rows.append((name, n, t, n / t))
        print(f"  {name:28s} {n:6d} frames  {t * 1e3:9.2f} ms  {n / t:10.0f} frames/s", flush=True)

    gom.reconstruct_many(model, trials, gom.GomOptions(backend="numba"))
    t_c, t_numba = median_times_alternated(
        [
            lambda: gom.reconstruct_many(model, trials),
            lambda: gom.reconstruct_many(model, trials, gom.GomOptions(backend="numba")),
        ],
        max(repeats, 9),
    )
    add("gom_batched_c", frames, t_c)
    add("gom_batched_numba", frames, t_numba)
    add(
        "gom_batched_numpy",
        frames,
        median_time(lambda: gom.reconstruct_many(model, trials, gom.GomOptions(backend="numpy")), repeats),
    )
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        add(
            "least_squares_per_frame",
            few_frames,
            median_time(lambda: [gom.reconstruct_reference(model, t) for t in few], repeats),
        )
    add(
        "python_gauss_newton_per_frame",
        few_frames,
        median_time(lambda: [python_gauss_newton(model, t) for t in few], repeats),
    )
    with open(OUT / "gom_throughput.csv", "w") as f:
        f.write("solver,frames,seconds,frames_per_s\n")
        for r in rows:
            f.write(f"{r[0]},{r[1]},{r[2]:.6f},{r[3]:.1f}\n")
    fps = {r[0]: r[3] for r in rows}
    return {
        "gom_paper_fps": (fps["gom_batched_c"], "frames/s"),
        "gom_numba_paper_fps": (fps["gom_batched_numba"], "frames/s"),
        "gom_c_vs_numba_ratio": (fps["gom_batched_c"] / fps["gom_batched_numba"], "x"),
        "gom_numpy_paper_fps": (fps["gom_batched_numpy"], "frames/s"),
        "least_squares_fps": (fps["least_squares_per_frame"], "frames/s"),
        "python_gauss_newton_fps": (fps["python_gauss_newton_per_frame"], "frames/s"),
        "gom_vs_least_squares_ratio": (fps["gom_batched_c"] / fps["least_squares_per_frame"], "x"),
        "gom_vs_python_gauss_newton_ratio": (fps["gom_batched_c"] / fps["python_gauss_newton_per_frame"], "x"),
    }


def opensim_vs_gom(repeats: int) -> dict[str, tuple[float, str]]:
    from bonepose.calibration.static import calibrate
    from bonepose.io.markermap import load_markermap
    from bonepose.io.trc import read_trc
    from bonepose.methods import gom

    res = ROOT / "resources" / "opensim_subject01"
    cfg = config()["realdata"]["opensim"]

    def ours() -> tuple[float, float, int]:
        t0 = time.perf_counter()
        st, tr = read_trc(ROOT / cfg["static"]), read_trc(ROOT / cfg["trial"])
        model = calibrate(st, load_markermap(ROOT / cfg["marker_map"]), ("right", "left"))
        mk = tr.select(list(model.marker_labels), what="marker")
        t1 = time.perf_counter()
        gom.reconstruct(model, mk)
        t2 = time.perf_counter()
        return t2 - t0, t2 - t1, len(mk)

    ours()  # warm
    n = ours()[2]
    out: dict[str, tuple[float, str]] = {}
    try:
        import opensim as osim
    except ImportError as e:
        print(f"  opensim not importable ({e}): the OpenSim rows are skipped (uv sync --extra bench)")
        osim = None
    runs: list[tuple[float, float, int]] = []
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tool = None
        if osim is not None:
            for name in ("subject01_simbody.osim", "subject01_Setup_IK.xml", "subject01_walk1.trc"):
                shutil.copy(res / name, Path(tmp) / name)
            (Path(tmp) / "out").mkdir()
            osim.Logger.removeFileSink()
            osim.Logger.setLevelString("error")

            def tool(t_end: float) -> float:
                cwd = os.getcwd()
                os.chdir(tmp)
                try:
                    t0 = time.perf_counter()
                    ik = osim.InverseKinematicsTool("subject01_Setup_IK.xml")
                    ik.setStartTime(0.0)
                    ik.setEndTime(t_end)
                    ik.setResultsDir("out")
                    ik.setOutputMotionFileName("out/ik.mot")
                    ik.run()
                    return time.perf_counter() - t0
                finally:
                    os.chdir(cwd)

            tool(2.5)  # warm
        # alternated, one repeat of each in turn, so that a drift of the machine's speed hits both alike
        t_alls, t_ones = [], []
        for _ in range(max(repeats, 5)):
            runs.append(ours())
            if tool is not None:
                t_alls.append(tool(2.5))
                t_ones.append(tool(0.0))
    g_all, g_solve = statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)
    out["gom_bilateral_fps"] = (n / g_solve, "frames/s")
    out["gom_bilateral_fps_with_startup"] = (n / g_all, "frames/s")
    rows.append(("bonepose_gom_bilateral", n, g_solve, g_all))
    if tool is not None:
        t_all, t_one = statistics.median(t_alls), statistics.median(t_ones)
        per_frame = (t_all - t_one) / (n - 1)
        out["opensim_fps"] = (1.0 / per_frame, "frames/s")
        out["opensim_fps_with_startup"] = (n / t_all, "frames/s")
        out["gom_vs_opensim_ratio"] = (out["gom_bilateral_fps"][0] / out["opensim_fps"][0], "x")
        out["gom_vs_opensim_ratio_with_startup"] = (
            out["gom_bilateral_fps_with_startup"][0] / out["opensim_fps_with_startup"][0],
            "x",
        )
        rows.append(("opensim_ik_tool", n, per_frame * n, t_all))
    with open(OUT / "opensim.csv", "w") as f:
        f.write("solver,frames,solve_s,with_startup_s,frames_per_s,frames_per_s_with_startup\n")
        for r in rows:
            f.write(f"{r[0]},{r[1]},{r[2]:.6f},{r[3]:.6f},{r[1] / r[2]:.1f},{r[1] / r[3]:.1f}\n")
    for k, (v, u) in out.items():
        print(f"  {k:36s} {v:12.1f} {u}")
    return out


def own_peak_mb() -> float:
    """This process's peak resident memory (MB) since its exec: Linux's VmHWM.

    Not ``getrusage``'s ``ru_maxrss``: that keeps the high-water mark of the process image before the exec,
    so a child forked from this benchmark (which holds 1,000 trials) would report the benchmark's size.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def long_trial(n_frames: int) -> None:
    """Child process: one trial of ``n_frames`` (whole gait cycles, fresh artefact each); print time and peak RSS."""
    from bonepose.methods import gom

    cycles = -(-n_frames // 47)
    _, model, _, trials = paper_setup(cycles)
    markers = np.concatenate(trials, axis=0)[:n_frames]
    del trials
    gom.reconstruct(model, markers[:47])  # warm
    t0 = time.perf_counter()
    rec = gom.reconstruct_chunked(model, markers, chunk_frames=5000)
    dt = time.perf_counter() - t0
    print(
        json.dumps(
            {"frames": n_frames, "seconds": dt, "peak_mb": own_peak_mb(), "converged": float(rec.converged.mean())}
        )
    )


def scaling(repeats: int) -> dict[str, tuple[float, str]]:
    from bonepose.calibration.static import calibrate
    from bonepose.io.markermap import load_markermap
    from bonepose.io.trc import read_trc
    from bonepose.methods import gom

    rows = []
    _, model, _, trials = paper_setup(1000)
    gom.reconstruct_many(model, trials[:2])
    for n in (20, 100, 1000):
        t = median_time(lambda n=n: gom.reconstruct_many(model, trials[:n]), repeats if n < 1000 else 1)
        rows.append(("trials", n, n * 47, t, float("nan")))
        print(f"  trials {n:6d}: {n * 47:7d} frames {t:8.3f} s  {n * 47 / t:9.0f} frames/s", flush=True)
    for n in (47, 1000, 10000, 100000):
        r = subprocess.run(
            [sys.executable, __file__, "--long-trial", str(n)], capture_output=True, text=True, check=True
        )
        d = json.loads(r.stdout.strip().splitlines()[-1])
        rows.append(("frames", n, n, d["seconds"], d["peak_mb"]))
        print(
            f"  frames {n:7d}: {d['seconds']:8.3f} s  {n / d['seconds']:9.0f} frames/s  peak {d['peak_mb']:.0f} MB",
            flush=True,
        )
    cfg = config()["realdata"]["opensim"]
    st, tr = read_trc(ROOT / cfg["static"]), read_trc(ROOT / cfg["trial"])
    mmap = load_markermap(ROOT / cfg["marker_map"])
    for S, m in (
        (3, model),
        (5, calibrate(st, mmap, ("right", "left"))),
        (7, calibrate(st, mmap, ("right", "left"), feet="ball")),
    ):
        if S == 3:
            mk = np.concatenate(trials[:64])
        else:
            mk = np.tile(tr.select(list(m.marker_labels), what="marker"), (20, 1, 1))
        assert m.n_segments == S, (S, m.n_segments)
        gom.reconstruct(m, mk[:50])
        t = median_time(lambda m=m, mk=mk: gom.reconstruct(m, mk), repeats)
        rows.append(("segments", S, len(mk), t, float("nan")))
        print(
            f"  segments {S}: {len(mk)} frames {t:8.3f} s  {len(mk) / t:9.0f} frames/s ({m.n_dof} DOF, {len(m.marker_labels)} markers)",
            flush=True,
        )
    with open(OUT / "scaling.csv", "w") as f:
        f.write("axis,size,frames,seconds,peak_mb\n")
        for r in rows:
            f.write(f"{r[0]},{r[1]},{r[2]},{r[3]:.6f},{r[4]:.1f}\n")
    fr = [(r[2], r[3]) for r in rows if r[0] == "frames" and r[2] >= 1000]
    slope = float(np.polyfit(np.log([a for a, _ in fr]), np.log([b for _, b in fr]), 1)[0])
    tr_ = [(r[2], r[3]) for r in rows if r[0] == "trials"]
    slope_trials = float(np.polyfit(np.log([a for a, _ in tr_]), np.log([b for _, b in tr_]), 1)[0])
    plot(rows, slope)
    peak = [r[4] for r in rows if r[0] == "frames" and r[1] == 100000][0]
    return {
        "frames_scaling_exponent": (slope, "1"),
        "trials_scaling_exponent": (slope_trials, "1"),
        "peak_mem_100k_frames_mb": (peak, "MB"),
        "peak_mem_47_frames_mb": ([r[4] for r in rows if r[0] == "frames" and r[1] == 47][0], "MB"),
        "gom_100k_frames_s": ([r[3] for r in rows if r[0] == "frames" and r[1] == 100000][0], "s"),
    }


def plot(rows, slope: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.2))
    for axis, marker in (("trials", "o"), ("frames", "s"), ("segments", "^")):
        pts = [(r[2], r[3]) for r in rows if r[0] == axis]
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], marker=marker, label=f"{axis}")
        for r in rows:
            if r[0] == axis:
                ax.annotate(str(r[1]), (r[2], r[3]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("frames solved")
    ax.set_ylabel("time (s), one core")
    ax.set_title(f"GOM scaling (frames exponent {slope:.3f})", fontsize=10)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(OUT / "scaling.png", dpi=120, metadata={"Software": None})
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", choices=["throughput", "opensim", "scaling"], action="append")
    ap.add_argument("--long-trial", type=int, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.long_trial:
        long_trial(a.long_trial)
        return
    OUT.mkdir(parents=True, exist_ok=True)
    summary: dict[str, tuple[float, str]] = {}
    for name, f in (("throughput", throughput), ("opensim", opensim_vs_gom), ("scaling", scaling)):
        if a.only and name not in a.only:
            continue
        print(f"{name} (one core, BLAS threads 1):", flush=True)
        summary.update(f(a.repeats))
    update_summary(OUT / "summary.csv", summary)
    print(f"wrote {OUT / 'summary.csv'}")


if __name__ == "__main__":
    main()
