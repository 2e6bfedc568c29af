"""Snakemake wrapper: result tables and one trial's angles -> Figs 1-3."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.io.tables import read_angle_table, read_table
from bonepose.viz.paper import fig1_typical_trial, fig2_angle_errors, fig3_joint_centres
from bonepose.viz.style import save


def main() -> None:
    p, i, o = snakemake.params, snakemake.input, snakemake.output
    truth = read_angle_table(i.truth_angles, side=p.side)
    methods = {m: read_angle_table(i[m][0], side=p.side) for m in p.methods}
    save(
        fig1_typical_trial(truth, methods, title=f"A typical trial ({p.typical}), {p.side} side"),
        Path(o.fig1_png).with_suffix(""),
    )
    save(
        fig2_angle_errors(read_table(i.angle_errors), side=p.side, n_trials=p.n_trials),
        Path(o.fig2_png).with_suffix(""),
    )
    save(
        fig3_joint_centres(read_table(i.dislocation), read_table(i.centres), side=p.side, n_trials=p.n_trials),
        Path(o.fig3_png).with_suffix(""),
    )


run(main, snakemake.log[0])
