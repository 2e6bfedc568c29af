"""Snakemake wrapper: the cohort's tables (bonepose.cohort.summary)."""

from bonepose._workflow.scripting import run
from bonepose.cohort.summary import cohort_tables
from bonepose.io.tables import write_csv


def main() -> None:
    o, p = snakemake.output, snakemake.params
    tables = cohort_tables(p.results, p.subjects, [tuple(t) for t in p.trials])
    for name in ("spatiotemporal", "kinematics", "trials"):
        write_csv(getattr(o, name), tables[name])


run(main, snakemake.log[0])
