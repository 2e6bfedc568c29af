"""Snakemake wrapper: the Vicon movement trial by GOM against Plug-in Gait's stored angles."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.io.tables import write_csv
from bonepose.lab.options import OutputOptions, TrialInputs, TrialOptions
from bonepose.lab.pipeline import reconstruct_files
from bonepose.studies.realdata import pig_comparison
from bonepose.viz.studies import fig_realdata_overlay
from bonepose.viz.style import save


def main() -> None:
    i, o = snakemake.input, snakemake.output
    r = reconstruct_files(
        TrialInputs(static=i.static, trial=i.trial, markers=i.marker_map, vsk=i.vsk),
        TrialOptions(side="both", **snakemake.params.gom),
        out=Path(o.poses).parent,
        outputs=OutputOptions(report=False),
    )
    table, curves = pig_comparison(r.model, r.reconstruction.poses, r.time_s, i.trial)
    write_csv(o.table, table)
    save(
        fig_realdata_overlay(
            curves, reference="Plug-in Gait", title="Vicon movement trial: Plug-in Gait vs bonepose GOM"
        ),
        Path(o.figure).with_suffix(""),
    )


run(main, snakemake.log[0])
