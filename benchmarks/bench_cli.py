"""Benchmark: `bonepose reconstruct` as a user runs it, whole process against whole process (benchmarks/wholeproc.py).

1. A 500-frame trial (subject01's walk by GOM, resampled onto 500 frames at 200 Hz, 2 mm noise), warm: the
   default outputs, with --no-report, and the tables alone (--no-report --no-recording: every table, the .mot
   and the summary, no figure, no recording). Median wall and peak memory of 5 runs after a warm-up.
2. subject01's walk (151 frames) against OpenSim 4.6's InverseKinematicsTool run from subject01_Setup_IK.xml
   (full Gait2354, model loading included) in its own process, alternated (wholeproc.paired), the ratio of the
   pairs (OpenSim's wall over bonepose's): with bonepose's default outputs, and with its tables alone (what
   OpenSim's tool writes is its .mot).
3. The first run: with empty caches (BONEPOSE_CACHE_DIR and NUMBA_CACHE_DIR new folders: the C kernels are
   built), once.

4. The side jobs (bonepose.lab.sidejob: the figure and the recording in forked children) against one process
   (BONEPOSE_SIDE_JOBS=0), alternated.

Writes the rows cli_500_frames_warm_s, cli_500_frames_no_report_s, cli_500_frames_tables_s, cli_peak_mem_mb,
cli_tables_peak_mem_mb, cli_side_jobs_wall_ratio, cli_vs_opensim_whole_process_ratio,
cli_tables_vs_opensim_whole_process_ratio and first_run_s of results/bench/summary.csv. Never part of the tests.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from bench_workflow import update_summary  # noqa: E402
from wholeproc import paired, runs  # noqa: E402

BONEPOSE = Path(sys.executable).with_name("bonepose")
RES = ROOT / "resources" / "opensim_subject01"
MAP = ROOT / "src" / "bonepose" / "data" / "markermaps" / "opensim_gait2354.yaml"


def trial_500(path: Path) -> None:
    from bonepose.calibration.static import calibrate
    from bonepose.experiment.settings import TruthSettings
    from bonepose.experiment.truth import smoothed_cycle
    from bonepose.io.markermap import load_markermap
    from bonepose.io.trc import read_trc, write_trc
    from bonepose.io.trial import MarkerTrial
    from bonepose.methods import gom

    st, walk = read_trc(RES / "subject01_static.trc"), read_trc(RES / "subject01_walk1.trc")
    model = calibrate(st, load_markermap(MAP), ("right", "left"), feet="ball")
    rec = gom.reconstruct(model, walk.select(list(model.marker_labels)))
    t = smoothed_cycle(
        model,
        model.coordinates(rec.poses),
        walk,
        TruthSettings(
            cycle_start_s=float(walk.time_s[0]),
            cycle_end_s=float(walk.time_s[-1]),
            cutoff_hz=6.0,
            frames=500,
            rate_hz=200.0,
            filter_order=4,
        ),
    )
    noise = np.random.default_rng(0).normal(scale=0.002, size=t.markers.shape)
    write_trc(path, MarkerTrial(model.marker_labels, t.markers + noise, 200.0, t.time_s))


def main() -> None:
    out: dict[str, tuple[float, str]] = {}
    with tempfile.TemporaryDirectory(prefix="bonepose-cli-bench-") as tmp:
        d = Path(tmp)
        trial_500(d / "walk500.trc")
        base = [
            str(BONEPOSE),
            "reconstruct",
            "--static",
            str(RES / "subject01_static.trc"),
            "--markers",
            str(MAP),
            "--feet",
            "ball",
        ]
        r = runs([*base, "--trial", str(d / "walk500.trc"), "--out", str(d / "o1")])
        out["cli_500_frames_warm_s"] = (r.wall_s, "s")
        out["cli_peak_mem_mb"] = (r.peak_mb, "MB")
        print(f"500 frames, default outputs: {r}")
        r = runs([*base, "--trial", str(d / "walk500.trc"), "--out", str(d / "o2"), "--no-report"])
        out["cli_500_frames_no_report_s"] = (r.wall_s, "s")
        print(f"500 frames, --no-report: {r}")
        r = runs([*base, "--trial", str(d / "walk500.trc"), "--out", str(d / "o7"), "--no-report", "--no-recording"])
        out["cli_500_frames_tables_s"] = (r.wall_s, "s")
        out["cli_tables_peak_mem_mb"] = (r.peak_mb, "MB")
        print(f"500 frames, the tables alone (--no-report --no-recording): {r}")
        a, b, ratio = paired(
            [*base, "--trial", str(d / "walk500.trc"), "--out", str(d / "o5")],
            ["env", "BONEPOSE_SIDE_JOBS=0", *base, "--trial", str(d / "walk500.trc"), "--out", str(d / "o6")],
        )
        out["cli_side_jobs_wall_ratio"] = (ratio, "x")
        print(f"side jobs {a} against one process {b}: wall ratio {ratio:.3f}")
        try:
            import opensim  # noqa: F401
        except ImportError as e:
            print(f"opensim not importable ({e}): the OpenSim comparison is skipped (uv sync --extra bench)")
        else:
            (d / "ik").mkdir()
            for name in ("subject01_simbody.osim", "subject01_Setup_IK.xml", "subject01_walk1.trc"):
                (d / "ik" / name).write_bytes((RES / name).read_bytes())
            (d / "ik" / "ik.py").write_text(
                "import opensim as o\no.Logger.setLevelString('error')\nt = o.InverseKinematicsTool('subject01_Setup_IK.xml')\n"
                "t.setResultsDir('.')\nt.setOutputMotionFileName('ik.mot')\nt.run()\n"
            )
            ours, ik, ratio = paired(
                [*base[:-2], "--trial", str(RES / "subject01_walk1.trc"), "--out", str(d / "o3"), "--side", "both"],
                [sys.executable, "ik.py"],
                cwd=str(d / "ik"),
            )
            out["cli_vs_opensim_whole_process_ratio"] = (1.0 / ratio, "x")
            print(f"subject01: bonepose {ours} against OpenSim {ik}: OpenSim's wall over ours {1.0 / ratio:.3f}")
            tables = [
                *base[:-2],
                "--trial",
                str(RES / "subject01_walk1.trc"),
                "--out",
                str(d / "o8"),
                "--side",
                "both",
                "--no-report",
                "--no-recording",
            ]
            ours, ik, ratio = paired(tables, [sys.executable, "ik.py"], cwd=str(d / "ik"))
            out["cli_tables_vs_opensim_whole_process_ratio"] = (1.0 / ratio, "x")
            print(
                f"subject01, the tables alone: bonepose {ours} against OpenSim {ik}: OpenSim's wall over ours {1.0 / ratio:.3f}"
            )
        env = dict(os.environ, NUMBA_CACHE_DIR=str(d / "numba-cache"), BONEPOSE_CACHE_DIR=str(d / "bonepose-cache"))
        r = runs(
            [*base, "--trial", str(d / "walk500.trc"), "--out", str(d / "o4"), "--no-report"], n=1, warmup=0, env=env
        )
        out["first_run_s"] = (r.wall_s, "s")
    update_summary(ROOT / "results" / "bench" / "summary.csv", out)
    for k, (v, u) in out.items():
        print(f"{k:40s} {v:10.3f} {u}")


if __name__ == "__main__":
    main()
