"""Benchmark: the cohort workflow from clean at 10, 40 and 200 trials, and the cost of each extra trial.

Two layouts of each size, of synthetic subjects (python -m bonepose.cohort.example --no-real): more
subjects of 5 trials each (2, 8 and 40 subjects: an extra trial brings a fifth of a subject's own jobs,
its calibration, recordings job and report figures), and 2 subjects of more trials (5, 20 and 100 each:
an extra trial is its reconstruction and its share of a recordings job). Each is written into a scratch
copy of the project, and `snakemake --configfile config/cohort.yaml --cores N`
is timed from clean (benchmarks/wholeproc.py, one run each: the whole process, start-up included; the example's
writing is timed apart). The cost of an extra trial is the slope of the wall time between the sizes.
Each job's own wall time is read from its benchmark file, per rule.

Writes results/bench/cohort.csv (one row per size, and the rows per rule) and the rows cohort_*_s
of results/bench/summary.csv. Never part of the tests.
"""

from __future__ import annotations

import argparse
import csv
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from helpers import scratch_copy  # noqa: E402

sys.path.insert(0, str(ROOT / "benchmarks"))
from bench_workflow import update_summary  # noqa: E402
from wholeproc import run_once  # noqa: E402

SNAKEMAKE = Path(sys.executable).with_name("snakemake")
TRIALS_PER_SUBJECT = 5
FIXED_SUBJECTS = 2


def timed(cmd: list[str], workdir: Path, timeout: int) -> dict[str, float]:
    """Wall (s), CPU (s) and peak memory (MB) of one run of ``cmd`` in ``workdir``, the whole process (wholeproc)."""
    r = run_once(cmd, cwd=str(workdir), timeout=timeout)
    return {"wall": r.wall_s, "cpu": r.cpu_s, "peak": r.peak_mb}


def per_rule(results: Path) -> dict[str, tuple[int, float]]:
    jobs: dict[str, list[float]] = defaultdict(list)
    for f in (results / ".benchmarks").rglob("*.tsv"):
        rule = f.relative_to(results / ".benchmarks").parts[0].removesuffix(".tsv")
        jobs[rule].append(float(f.read_text().splitlines()[1].split("\t")[0]))
    return {k: (len(v), sum(v)) for k, v in sorted(jobs.items())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--sizes", type=int, nargs="+", default=[10, 40, 200])
    ap.add_argument("--layouts", nargs="+", default=["subjects", "trials"], choices=["subjects", "trials"])
    a = ap.parse_args()
    out = ROOT / "results" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory(prefix="bonepose-cohort-bench-") as tmp:
        for layout, n in [(layout, n) for layout in a.layouts for n in a.sizes]:
            subjects, per = (
                (n // TRIALS_PER_SUBJECT, TRIALS_PER_SUBJECT)
                if layout == "subjects"
                else (FIXED_SUBJECTS, n // FIXED_SUBJECTS)
            )
            work = scratch_copy(Path(tmp) / f"{layout}{n}")
            t = time.perf_counter()
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "bonepose.cohort.example",
                    "results/cohort_example",
                    "--no-real",
                    "--subjects",
                    str(subjects),
                    "--trials",
                    str(per),
                    "--root",
                    str(work),
                ],
                cwd=work,
                check=True,
                capture_output=True,
            )
            t_example = time.perf_counter() - t
            m = timed(
                [str(SNAKEMAKE), "--configfile", "config/cohort.yaml", "--cores", str(a.cores), "-q"],
                work,
                timeout=3600,
            )
            rules = per_rule(work / "results" / "cohort")
            rows.append(
                {
                    "layout": layout,
                    "trials": n,
                    "subjects": subjects,
                    "cores": a.cores,
                    "example_s": round(t_example, 2),
                    "workflow_wall_s": m["wall"],
                    "workflow_cpu_s": m["cpu"],
                    "peak_mib": m["peak"],
                    **{f"{k}_jobs": v[0] for k, v in rules.items()},
                    **{f"{k}_job_s": round(v[1], 2) for k, v in rules.items()},
                }
            )
            print(rows[-1], flush=True)
            shutil.rmtree(work)
    cols = list(dict.fromkeys(c for r in rows for c in r))
    with open(out / "cohort.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows(rows)
    summary: dict[str, tuple[float, str]] = {}
    for layout in a.layouts:
        by = {r["trials"]: r["workflow_wall_s"] for r in rows if r["layout"] == layout}
        summary |= {f"cohort_{layout}_{n}_trials_s": (v, "s") for n, v in by.items()}
        if 40 in by and 200 in by:
            summary[f"cohort_{layout}_s_per_extra_trial"] = ((by[200] - by[40]) / 160, "s")
    update_summary(out / "summary.csv", summary)
    print(summary)


if __name__ == "__main__":
    main()
