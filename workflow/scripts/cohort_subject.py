"""Snakemake wrapper: a cohort subject's cycle averages, summaries and report figures (bonepose.cohort.summary)."""

from bonepose._workflow.scripting import run
from bonepose.cohort.summary import kinematic_summary, subject_cycles, subject_spatiotemporal
from bonepose.io.tables import write_csv
from bonepose.viz.kinematics import fig_subject_kinematics
from bonepose.viz.style import save


def main() -> None:
    o, p = snakemake.output, snakemake.params
    trials = [tuple(t) for t in p.trials]
    cycles = subject_cycles(trials)
    st = subject_spatiotemporal(p.subject, trials)
    for path, table in zip(o.tables, (cycles, st, kinematic_summary(p.subject, cycles)), strict=True):
        write_csv(path, table)
    for condition, png in zip(p.conditions, o.figures, strict=True):
        save(fig_subject_kinematics(cycles, st, subject=p.subject, condition=condition), png[: -len(".png")])


run(main, snakemake.log[0])
