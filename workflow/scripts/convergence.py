"""Snakemake wrapper: every method's per-frame flags -> results/tables/convergence.csv."""
from bonepose.io.results import read_poses, write_csv
from bonepose.scripting import run
from bonepose.tables import convergence_table


def main() -> None:
    flags = {m: [read_poses(f)[2] for f in snakemake.input[m]] for m in snakemake.params.methods}
    write_csv(snakemake.output.convergence, convergence_table(flags))


run(main, snakemake.log[0])
