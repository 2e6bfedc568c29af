"""Snakemake wrapper: subject01 by GOM against OpenSim IK."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.io.tables import write_csv
from bonepose.lab.options import OutputOptions, TrialInputs, TrialOptions
from bonepose.lab.pipeline import reconstruct_files
from bonepose.studies.realdata import opensim_comparison
from bonepose.viz.studies import fig_realdata_overlay
from bonepose.viz.style import save


def main() -> None:
    i, o = snakemake.input, snakemake.output
    r = reconstruct_files(
        TrialInputs(static=i.static, trial=i.trial, markers=i.marker_map),
        TrialOptions(side="both", **snakemake.params.gom),
        out=Path(o.poses).parent,
        outputs=OutputOptions(report=False),
    )
    table, curves = opensim_comparison(r.model, r.reconstruction.poses, r.time_s, i.ik, i.body)
    write_csv(o.table, table)
    save(
        fig_realdata_overlay(curves, reference="OpenSim IK", title="subject01 walk: OpenSim 4.6 IK vs bonepose GOM"),
        Path(o.figure).with_suffix(""),
    )


run(main, snakemake.log[0])
