"""Snakemake wrapper: every peer's angles and objective beside GOM's, over all frames."""
from bonepose.io.results import read_angle_table, read_poses, write_csv
from bonepose.scripting import run
from bonepose.tables import agreement_table


def main() -> None:
    p = snakemake.params
    n = len(p.trials)
    angles, costs = {}, {}
    for i, m in enumerate(p.methods):
        angles[m] = [read_angle_table(f, side=p.side) for f in snakemake.input.angles[i * n : (i + 1) * n]]
        costs[m] = [read_poses(f)[2]["cost"] for f in snakemake.input.poses[i * n : (i + 1) * n]]
    write_csv(snakemake.output.agreement, agreement_table("gom", angles, costs))


run(main, snakemake.log[0])
