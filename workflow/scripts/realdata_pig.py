"""Snakemake wrapper: the Vicon movement trial by GOM against Plug-in Gait's stored angles."""
from pathlib import Path

import numpy as np

from bonepose.angles import joint_angles
from bonepose.comparison import COLUMNS, angle_agreement, pig_reference, rows_for_angles
from bonepose.figures import fig_realdata_overlay, save
from bonepose.io.c3d import read_c3d_points
from bonepose.io.results import read_poses, write_csv
from bonepose.model import Model
from bonepose.pipeline import reconstruct_files
from bonepose.scripting import run


def main() -> None:
    i, o = snakemake.input, snakemake.output
    out = Path(o.poses).parent
    reconstruct_files(static=i.static, trial=i.trial, markers=i.marker_map, vsk=i.vsk, out=out, side="both")
    model = Model.load(out / "model.json")
    poses, t, _ = read_poses(o.poses)
    ang = {k: np.degrees(v) for k, v in joint_angles(model, poses).items()}
    points = read_c3d_points(i.trial, ["RHipAngles", "RKneeAngles", "LHipAngles", "LKneeAngles"])
    rows, curves = [], {}
    for side, sfx in (("right", "r"), ("left", "l")):
        ref = pig_reference(points, side)
        agree, curves[side] = {}, {}
        for (j, c), r in ref.items():
            ours = ang[f"{j}_{sfx}"][:, ("flexion", "adduction", "rotation").index(c)]
            agree[(j, c)] = angle_agreement(ours, r)
            curves[side][(j, c)] = (t, ours, t, r)
        rows += rows_for_angles("plugin_gait", side, agree)
    write_csv(o.table, {c: [r[c] for r in rows] for c in COLUMNS})
    save(fig_realdata_overlay(curves, reference="Plug-in Gait", title="Vicon movement trial: Plug-in Gait vs bonepose GOM"), Path(o.figure).with_suffix(""))


run(main, snakemake.log[0])
