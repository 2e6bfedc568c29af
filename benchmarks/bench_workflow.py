"""Benchmark: the whole default workflow from clean, and a no-op rerun; the same for the paper's reproduction alone.

Runs `snakemake --cores N` (every stage: what `make reproduce` runs) in a scratch copy of the project, three
times from clean and three times with nothing to do, and reports the medians; then `snakemake paper` (the
paper's reproduction alone: calibration, truth, 20 trials by five methods, the tables, Figs 1-3 and the
recordings) the same way. Each job's
wall time (start-up included) and peak memory are read from the benchmark
file its rule declares (results/.benchmarks/), so the breakdown separates the
jobs of each stage from Snakemake's own scheduling.

Writes results/bench/workflow.csv (one row per run), results/bench/workflow_stages.csv,
and the rows workflow_clean_s, workflow_noop_s, workflow_paper_clean_s and workflow_paper_noop_s of
results/bench/summary.csv.
Never part of the tests.
"""

from __future__ import annotations

import argparse
import csv
import shutil
import statistics
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from helpers import scratch_copy  # noqa: E402

sys.path.insert(0, str(ROOT / "benchmarks"))
from wholeproc import run_once  # noqa: E402

SNAKEMAKE = Path(sys.executable).with_name("snakemake")


def run(workdir: Path, cores: int, *targets: str) -> float:
    """The wall time (s) of ``snakemake [targets] --cores N`` in ``workdir``, the whole process (wholeproc)."""
    return run_once([str(SNAKEMAKE), *targets, "--cores", str(cores), "-q"], cwd=str(workdir), timeout=3600).wall_s


def stage_work(workdir: Path) -> dict[str, tuple[int, float]]:
    """{stage: (jobs, summed wall seconds)} from the rules' benchmark files (the stage: the file's first path part)."""
    root = workdir / "results" / ".benchmarks"
    out: dict[str, list[float]] = defaultdict(list)
    for tsv in root.rglob("*.tsv"):
        rows = list(csv.DictReader(tsv.open(), delimiter="\t"))
        out[tsv.relative_to(root).parts[0].removesuffix(".tsv")] += [float(r["s"]) for r in rows]
    return {k: (len(v), sum(v)) for k, v in sorted(out.items())}


def update_summary(path: Path, rows: dict[str, tuple[float, str]]) -> None:
    lines = path.read_text().splitlines()[1:] if path.is_file() else []
    kept = [ln for ln in lines if ln.split(",")[0] not in rows]
    kept += [f"{k},{v:.3f},{u}" for k, (v, u) in rows.items()]
    path.write_text("name,value,unit\n" + "\n".join(sorted(kept)) + "\n")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    out = ROOT / "results" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    clean, noop = [], []
    with tempfile.TemporaryDirectory() as tmp:
        d = scratch_copy(Path(tmp) / "w")
        for _ in range(a.repeats):
            shutil.rmtree(d / "results", ignore_errors=True)
            shutil.rmtree(d / ".snakemake", ignore_errors=True)
            clean.append(run(d, a.cores))
            stages = stage_work(d)
        for _ in range(a.repeats):
            noop.append(run(d, a.cores))
        paper_clean, paper_noop = [], []
        for _ in range(a.repeats):
            shutil.rmtree(d / "results", ignore_errors=True)
            shutil.rmtree(d / ".snakemake", ignore_errors=True)
            paper_clean.append(run(d, a.cores, "paper"))
        for _ in range(a.repeats):
            paper_noop.append(run(d, a.cores, "paper"))
    with open(out / "workflow.csv", "w") as f:
        f.write("kind,run,wall_s,cores\n")
        for kind, vals in (("clean", clean), ("noop", noop), ("paper_clean", paper_clean), ("paper_noop", paper_noop)):
            for k, v in enumerate(vals):
                f.write(f"{kind},{k + 1},{v:.3f},{a.cores}\n")
    with open(out / "workflow_stages.csv", "w") as f:
        f.write("stage,jobs,job_wall_s\n")
        for s, (n, w) in stages.items():
            f.write(f"{s},{n},{w:.3f}\n")
    c, n = statistics.median(clean), statistics.median(noop)
    work = sum(w for _n, w in stages.values())
    jobs = sum(n_ for n_, _w in stages.values())
    pc, pn = statistics.median(paper_clean), statistics.median(paper_noop)
    update_summary(
        out / "summary.csv",
        {
            "workflow_clean_s": (c, "s"),
            "workflow_noop_s": (n, "s"),
            "workflow_paper_clean_s": (pc, "s"),
            "workflow_paper_noop_s": (pn, "s"),
        },
    )
    print(f"clean run, --cores {a.cores}: median {c:.1f} s of {clean}; no-op: median {n:.2f} s of {noop}")
    print(
        f"the paper alone (snakemake paper): clean median {pc:.1f} s of {paper_clean}; no-op median {pn:.2f} s of {paper_noop}"
    )
    print(
        f"{jobs} jobs ran {work:.1f} s in all (start-up included); the rest of {a.cores} x {c:.1f} s is Snakemake's scheduling and idle cores"
    )
    for s, (nj, w) in stages.items():
        print(f"  {s:16s} {nj:3d} jobs  {w:6.2f} s")


if __name__ == "__main__":
    main()
