"""Snakemake wrapper: every peer's angles and objective beside GOM's, over all frames."""

from bonepose._workflow.scripting import run
from bonepose.io.poses import read_poses
from bonepose.io.tables import read_angle_table, write_csv
from bonepose.studies.peers import agreement_table


def main() -> None:
    p, i = snakemake.params, snakemake.input
    angles = {m: [read_angle_table(f, side=p.side) for f in i[f"angles_{m}"]] for m in p.methods}
    costs = {m: [read_poses(f)[2]["cost"] for f in i[f"poses_{m}"]] for m in p.methods}
    write_csv(snakemake.output.agreement, agreement_table("gom", angles, costs))


run(main, snakemake.log[0])
