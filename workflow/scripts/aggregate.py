"""Snakemake wrapper: per-trial error records -> results/tables/*.csv."""
from bonepose.io.results import read_csv, write_csv
from bonepose.scripting import run
from bonepose.tables import convergence_table, ensemble_tables, paper_comparison


def main() -> None:
    p = snakemake.params
    n = len(p.trials)
    records = {m: [read_csv(f) for f in snakemake.input.errors[i * n : (i + 1) * n]] for i, m in enumerate(p.methods)}
    tables = ensemble_tables(records, ci_seed=int(p.seed))
    out = snakemake.output
    write_csv(out.angle_errors, tables["joint_angle_errors"])
    write_csv(out.dislocation, tables["joint_dislocation"])
    write_csv(out.centres, tables["joint_centre_errors"])
    write_csv(out.paper, paper_comparison(tables, side=p.side))
    write_csv(out.convergence, convergence_table(records))


run(main, snakemake.log[0])
