"""Snakemake wrapper: the Vicon trial through CGM1 frame by frame, against Plug-in Gait's own angles."""
from pathlib import Path

import numpy as np

from bonepose.cgm1_trial import cgm1_files
from bonepose.figures import fig_realdata_overlay, save
from bonepose.io.results import read_csv, write_csv
from bonepose.references import cgm1_agreement
from bonepose.scripting import run


def main() -> None:
    i, o = snakemake.input, snakemake.output
    cgm1_files(static=Path(i.static), trial=Path(i.trial), markers=Path(i.marker_map), vsk=Path(i.vsk), out=Path(o.angles).parent)
    t = read_csv(o.angles)
    angles = {}
    for name in dict.fromkeys(t["output"]):
        rows = [k for k, n in enumerate(t["output"]) if n == name]
        angles[name] = np.array([[float(t[c][k]) if t[c][k] else np.nan for c in ("sagittal_deg", "frontal_deg", "transverse_deg")] for k in rows])
    table, curves = cgm1_agreement(angles, i.trial)
    write_csv(o.table, table)
    fig = fig_realdata_overlay(curves, reference="Plug-in Gait", ours="bonepose CGM1", ours_colour="tab:orange", xlabel="frame", title="Vicon movement trial: Plug-in Gait's own output vs bonepose's CGM1 (sagittal components)")
    save(fig, Path(o.figure).with_suffix(""))


run(main, snakemake.log[0])
