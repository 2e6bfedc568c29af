"""Snakemake wrapper: every method's per-frame flags -> results/tables/convergence.csv."""

from bonepose._workflow.scripting import run
from bonepose.experiment.tables import convergence_table
from bonepose.io.poses import read_poses
from bonepose.io.tables import write_csv


def main() -> None:
    flags = {m: [read_poses(f)[2] for f in snakemake.input[m]] for m in snakemake.params.methods}
    write_csv(snakemake.output.convergence, convergence_table(flags))


run(main, snakemake.log[0])
