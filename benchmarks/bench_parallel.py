"""Benchmark: GOM on 100,000 frames, one batch against the threaded blocks on 2 cores (gom.reconstruct_parallel).

The paper's model, its 20 simulated trials repeated to 100,000 frames. The two are timed alternately, ``--repeats``
times each, in one process (the same machine state for both), and the ratio of the medians is the speed-up; the
results are checked to be the same bytes. Writes the row parallel_speedup_2_cores of results/bench/summary.csv.
Never part of the tests.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))
from bench_workflow import update_summary  # noqa: E402
from bonepose.experiment.settings import DataSettings, TruthSettings  # noqa: E402
from bonepose.experiment.simulation import calibrate_experiment, simulate_trials, true_motion  # noqa: E402
from bonepose.methods import gom  # noqa: E402
from conftest import load_config, simulation_settings  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    cfg = load_config()
    data = DataSettings(**cfg["data"])
    model = calibrate_experiment(data)
    truth = true_motion(model, data, TruthSettings(**cfg["truth"]))
    one = np.concatenate([t.markers for t in simulate_trials(model, truth, simulation_settings(cfg))])
    markers = np.concatenate([one] * (a.frames // len(one) + 1))[: a.frames]
    gom.reconstruct(model, markers[:100])  # load the kernels
    serial, parallel = [], []
    for _ in range(a.repeats):
        t = time.perf_counter()
        r1 = gom.reconstruct(model, markers)
        serial.append(time.perf_counter() - t)
        t = time.perf_counter()
        r2 = gom.reconstruct_parallel(model, markers, workers=a.workers)
        parallel.append(time.perf_counter() - t)
    if not (np.array_equal(r1.poses.R, r2.poses.R) and np.array_equal(r1.poses.p, r2.poses.p)):
        sys.exit("bench_parallel: the threaded blocks gave other poses")
    s, p = statistics.median(serial), statistics.median(parallel)
    print(f"{a.frames} frames: one batch {s:.2f} s, {a.workers} workers {p:.2f} s, speed-up {s / p:.2f}")
    out = ROOT / "results" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    update_summary(
        out / "summary.csv",
        {
            f"parallel_speedup_{a.workers}_cores": (s / p, "x"),
            "gom_100k_frames_serial_s": (s, "s"),
            f"gom_100k_frames_{a.workers}_workers_s": (p, "s"),
        },
    )


if __name__ == "__main__":
    main()
