"""Snakemake wrapper: the Vicon trial through CGM1 frame by frame, against Plug-in Gait's own angles."""
from pathlib import Path

from bonepose.cgm1_trial import cgm1_files
from bonepose.figures import fig_realdata_overlay, save
from bonepose.io.results import write_csv
from bonepose.references import cgm1_agreement
from bonepose.scripting import run


def main() -> None:
    i, o = snakemake.input, snakemake.output
    _, angles = cgm1_files(static=Path(i.static), trial=Path(i.trial), markers=Path(i.marker_map), vsk=Path(i.vsk), out=Path(o.angles).parent)
    table, curves = cgm1_agreement(angles, i.trial)
    write_csv(o.table, table)
    fig = fig_realdata_overlay(curves, reference="Plug-in Gait", ours="bonepose CGM1", ours_colour="tab:orange", xlabel="frame", title="Vicon movement trial: Plug-in Gait's own output vs bonepose's CGM1 (sagittal components)")
    save(fig, Path(o.figure).with_suffix(""))


run(main, snakemake.log[0])
