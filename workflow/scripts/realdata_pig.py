"""Snakemake wrapper: the Vicon movement trial by GOM against Plug-in Gait's stored angles."""
from pathlib import Path

from bonepose.figures import fig_realdata_overlay, save
from bonepose.io.results import write_csv
from bonepose.labtrial import reconstruct_files
from bonepose.references import pig_comparison
from bonepose.scripting import run


def main() -> None:
    i, o = snakemake.input, snakemake.output
    r = reconstruct_files(static=i.static, trial=i.trial, markers=i.marker_map, vsk=i.vsk, out=Path(o.poses).parent, side="both", report=False)
    table, curves = pig_comparison(r.model, r.reconstruction.poses, r.time_s, i.trial)
    write_csv(o.table, table)
    save(fig_realdata_overlay(curves, reference="Plug-in Gait", title="Vicon movement trial: Plug-in Gait vs bonepose GOM"), Path(o.figure).with_suffix(""))


run(main, snakemake.log[0])
