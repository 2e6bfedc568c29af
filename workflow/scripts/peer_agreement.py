"""Snakemake wrapper: every peer's angles and objective beside GOM's, over all frames."""
from bonepose.io.results import read_angle_table, read_poses, write_csv
from bonepose.scripting import run
from bonepose.tables import agreement_table


def main() -> None:
    p, i = snakemake.params, snakemake.input
    angles = {m: [read_angle_table(f, side=p.side) for f in i[f"angles_{m}"]] for m in p.methods}
    costs = {m: [read_poses(f)[2]["cost"] for f in i[f"poses_{m}"]] for m in p.methods}
    write_csv(snakemake.output.agreement, agreement_table("gom", angles, costs))


run(main, snakemake.log[0])
