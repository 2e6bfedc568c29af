"""Snakemake wrapper: per-trial error records -> the result tables."""

from bonepose._workflow.scripting import run
from bonepose.experiment.tables import ensemble_tables, paper_comparison
from bonepose.io.tables import read_csv, write_csv


def main() -> None:
    p, out = snakemake.params, snakemake.output
    records = {m: [read_csv(f) for f in snakemake.input[m]] for m in p.methods}
    tables = ensemble_tables(records, ci_seed=int(p.seed))
    write_csv(out.angle_errors, tables["joint_angle_errors"])
    write_csv(out.dislocation, tables["joint_dislocation"])
    write_csv(out.centres, tables["joint_centre_errors"])
    write_csv(out.paper, paper_comparison(tables, side=p.side))


run(main, snakemake.log[0])
