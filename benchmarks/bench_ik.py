"""Benchmark: bonepose's OpenSim IK (``bonepose.osim``) against OpenSim 4.6's own, on the same model, setup and trial.

1. **Solver to solver**, one core, alternated run by run: bonepose's :func:`~bonepose.osim.ik.solve_ik` (the model
   read, the trial in memory) against OpenSim's ``InverseKinematicsSolver`` (its ``assemble`` on the first frame and
   ``track`` on each after, as the IK tool runs it; the model, its system and the references built beforehand), at
   OpenSim's default accuracy (1e-5) and converged (1e-9). The frames per second of each, and the ratios.
2. **Whole process against whole process**, alternated: ``bonepose reconstruct --osim ... --ik-setup ...`` against a
   Python process that runs OpenSim's ``InverseKinematicsTool`` on the same setup (model loading included on both
   sides), by :mod:`wholeproc`.

The trial: the corpus's first Rajagopal subject (``opensim_schreiber2019/2014001`` C4_05, the whole trial) where
``../shared/data/corpus`` is on the machine, else the shipped subject01 on Gait2354. Skipped, and said so, without
``opensim`` (``uv sync --extra peers``). Writes results/bench/ik.csv and rows of results/bench/summary.csv. Never
part of the tests.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_v] = "1"
if hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

import argparse  # noqa: E402
import math  # noqa: E402
import re  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "bench"
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_workflow import update_summary  # noqa: E402
from wholeproc import paired  # noqa: E402

CORPUS = Path(os.environ.get("BONEPOSE_CORPUS", ROOT.parent / "shared" / "data" / "corpus"))


def case() -> tuple[str, Path, Path, Path]:
    """(name, model, setup, trial) of the benchmark's trial."""
    d = CORPUS / "opensim_schreiber2019" / "2014001"
    if d.is_dir():
        return (
            "rajagopal_2014001_C4_05",
            d / "scaling" / "2014001_scaledModelAdjusted.osim",
            d / "ik" / "C4_05" / "C4_05_ikSetup.xml",
            d / "dynamic" / "2014001_C4_05.trc",
        )
    s = ROOT / "resources" / "opensim_subject01"
    return "gait2354_subject01", s / "subject01_simbody.osim", s / "subject01_Setup_IK.xml", s / "subject01_walk1.trc"


def whole_trial_setup(setup: Path, tmp: Path, model: Path, trc: Path) -> Path:
    """The setup with the whole trial as its time range and absolute paths (a setup's own are another machine's)."""
    text = setup.read_text(encoding="utf-8")
    text = re.sub(r"<time_range>[^<]*</time_range>", "", text)
    text = re.sub(r"<model_file>[^<]*</model_file>", f"<model_file>{model.resolve()}</model_file>", text)
    text = re.sub(r"<marker_file>[^<]*</marker_file>", f"<marker_file>{trc.resolve()}</marker_file>", text)
    out = tmp / "setup.xml"
    out.write_text(text, encoding="utf-8")
    return out


def opensim_solver(model_path: Path, setup, trc: Path, accuracy: float):
    """A function running OpenSim's IK solver over the trial's frames (what the IK tool's loop does)."""
    import opensim as osim

    osim.Logger.setLevelString("error")
    model = osim.Model(str(model_path))
    state = model.initSystem()
    weights = osim.SetMarkerWeights()
    for name, w in setup.tasks.marker_weights.items():
        weights.cloneAndAppend(osim.MarkerWeight(name, w))
    markers = osim.MarkersReference(str(trc), weights)
    coords = osim.SimTKArrayCoordinateReference()
    for name, (w, v) in setup.tasks.coordinates.items():
        value = model.getCoordinateSet().get(name).getDefaultValue() if v is None else v
        ref = osim.CoordinateReference(name, osim.Constant(value))
        ref.setWeight(w)
        coords.push_back(ref)
    times = markers.getMarkerTable().getIndependentColumn()

    def run() -> None:
        solver = osim.InverseKinematicsSolver(model, markers, coords, math.inf)
        solver.setAccuracy(accuracy)
        state.setTime(times[0])
        solver.assemble(state)
        for t in times[1:]:
            state.setTime(t)
            solver.track(state)

    return run, len(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    try:
        import opensim  # noqa: F401
    except ImportError:
        print("bench_ik: skipped: opensim is not installed (uv sync --extra peers)")
        return
    from bonepose.io.trc import read_trc
    from bonepose.osim.ik import solve_ik
    from bonepose.osim.model import read_osim
    from bonepose.osim.setup import read_ik_setup
    from bonepose.osim.warm import warm

    warm()
    name, model_path, setup_path, trc = case()
    OUT.mkdir(parents=True, exist_ok=True)
    model, setup, trial = read_osim(model_path), read_ik_setup(setup_path), read_trc(trc)
    n = trial.n_frames
    ours = lambda: solve_ik(model, trial, setup.tasks)  # noqa: E731
    rows: dict[str, tuple[float, str]] = {}
    lines = ["case,frames,what,seconds_median,frames_per_s"]
    ratios = {}
    for acc in (1e-5, 1e-9):
        theirs, frames = opensim_solver(model_path, setup, trc, acc)
        assert frames == n, (frames, n)
        ts: dict[str, list[float]] = {"bonepose": [], "opensim": []}
        for _ in range(a.repeats):
            for key, f in (("bonepose", ours), ("opensim", theirs)):
                t0 = time.perf_counter()
                f()
                ts[key].append(time.perf_counter() - t0)
        med = {k: statistics.median(v) for k, v in ts.items()}
        pair = statistics.median([o / b for o, b in zip(ts["opensim"], ts["bonepose"], strict=True)])
        ratios[acc] = pair
        for k, v in med.items():
            lines.append(f"{name},{n},{k} accuracy {acc:g},{v:.5f},{n / v:.1f}")
        print(f"{name}: {n} frames; accuracy {acc:g}: bonepose {med['bonepose'] * 1e3:.1f} ms ({n / med['bonepose']:.0f} "
              f"frames/s), OpenSim {med['opensim']:.2f} s: {pair:.0f}x")  # fmt: skip
        rows["ik_bonepose_fps"] = (n / med["bonepose"], "frames/s")
    rows["ik_vs_opensim_ratio"] = (ratios[1e-5], "x (solver to solver, OpenSim at its default accuracy)")
    rows["ik_vs_opensim_converged_ratio"] = (ratios[1e-9], "x (solver to solver, OpenSim at 1e-9)")
    with tempfile.TemporaryDirectory() as tmp:
        s = whole_trial_setup(setup_path, Path(tmp), model_path, trc)
        code = (
            "import opensim as o; o.Logger.setLevelString('error'); "
            f"t = o.InverseKinematicsTool({str(s)!r}); t.setOutputMotionFileName({str(Path(tmp) / 'os.mot')!r}); t.run()"
        )
        cli = [sys.executable, "-m", "bonepose.cli", "reconstruct", "--osim", str(model_path), "--ik-setup", str(s),
               "--trial", str(trc), "--out", str(Path(tmp) / "out")]  # fmt: skip
        b, o, ratio = paired(cli, [sys.executable, "-c", code], n=a.repeats)
    lines.append(f"{name},{n},bonepose whole process,{b.wall_s:.3f},{n / b.wall_s:.1f}")
    lines.append(f"{name},{n},opensim IK tool whole process,{o.wall_s:.3f},{n / o.wall_s:.1f}")
    print(f"whole process: bonepose {b.wall_s:.2f} s, OpenSim's IK tool {o.wall_s:.2f} s: {1 / ratio:.1f}x")
    rows["ik_vs_opensim_whole_process_ratio"] = (1 / ratio, "x (whole process, model loading included)")
    (OUT / "ik.csv").write_text("\n".join(lines) + "\n")
    update_summary(OUT / "summary.csv", rows)
    print(f"wrote {OUT / 'ik.csv'}")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
