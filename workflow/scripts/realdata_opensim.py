"""Snakemake wrapper: subject01 by GOM against OpenSim IK."""
from pathlib import Path

from bonepose.figures import fig_realdata_overlay, save
from bonepose.io.results import write_csv
from bonepose.labtrial import reconstruct_files
from bonepose.references import opensim_comparison
from bonepose.scripting import run


def main() -> None:
    i, o = snakemake.input, snakemake.output
    r = reconstruct_files(static=i.static, trial=i.trial, markers=i.marker_map, out=Path(o.poses).parent, side="both", report=False)
    table, curves = opensim_comparison(r.model, r.reconstruction.poses, r.time_s, i.ik, i.body)
    write_csv(o.table, table)
    save(fig_realdata_overlay(curves, reference="OpenSim IK", title="subject01 walk: OpenSim 4.6 IK vs bonepose GOM"), Path(o.figure).with_suffix(""))


run(main, snakemake.log[0])
