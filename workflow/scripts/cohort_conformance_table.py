"""Snakemake wrapper: the cohort's conformance with Nexus, a table and a figure (bonepose.cohort.summary.cohort_conformance)."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.cgm1.conform import TOLERANCE_MAX_DEG, TOLERANCE_MEAN_DEG
from bonepose.cohort.summary import cohort_conformance
from bonepose.io.tables import write_csv
from bonepose.viz.studies import fig_conformance
from bonepose.viz.style import save


def main() -> None:
    o, p = snakemake.output, snakemake.params
    table = cohort_conformance([(s, t, Path(f)) for s, t, f in p.trials])
    write_csv(o.table, table)
    save(fig_conformance(table, TOLERANCE_MAX_DEG, TOLERANCE_MEAN_DEG), Path(o.figure).with_suffix(""))


run(main, snakemake.log[0])
