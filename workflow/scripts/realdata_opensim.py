"""Snakemake wrapper: subject01 by GOM against OpenSim IK."""
from pathlib import Path

import numpy as np

from bonepose.angles import joint_angles
from bonepose.comparison import COLUMNS, angle_agreement, match_times, opensim_joint_centres, opensim_reference, row_for_centre, rows_for_angles
from bonepose.figures import fig_realdata_overlay, save
from bonepose.io.mot import read_mot
from bonepose.io.results import read_poses, write_csv
from bonepose.metrics import joint_centres
from bonepose.model import Model
from bonepose.pipeline import reconstruct_files
from bonepose.scripting import run


def main() -> None:
    i, o = snakemake.input, snakemake.output
    out = Path(o.poses).parent
    reconstruct_files(static=i.static, trial=i.trial, markers=i.marker_map, out=out, side="both")
    model = Model.load(out / "model.json")
    poses, t, _ = read_poses(o.poses)
    ang = {k: np.degrees(v) for k, v in joint_angles(model, poses).items()}
    t_ref, mot = read_mot(i.ik)
    io_, ir = match_times(t, t_ref)
    rows, curves = [], {}
    centres = joint_centres(model, poses)
    for side, sfx in (("right", "r"), ("left", "l")):
        ref = opensim_reference(t_ref, mot, side)
        agree, curves[side] = {}, {}
        for (j, c), r in ref.items():
            ours = ang[f"{j}_{sfx}"][:, ("flexion", "adduction", "rotation").index(c)]
            agree[(j, c)] = angle_agreement(ours[io_], r[ir])
            curves[side][(j, c)] = (t, ours, t_ref, r)
        rows += rows_for_angles("opensim_ik", side, agree)
        t_body, body = opensim_joint_centres(i.body, side)
        jb, kb = match_times(t, t_body, tol=0.25 / 60.0)  # the CSV's times are rounded to 1 ms
        for name in ("HJC", "KJC"):
            rows.append(row_for_centre("opensim_ik", side, name, centres[f"{name}_{sfx}"][jb], body[name][kb]))
    write_csv(o.table, {c: [r[c] for r in rows] for c in COLUMNS})
    save(fig_realdata_overlay(curves, reference="OpenSim IK", title="subject01 walk: OpenSim 4.6 IK vs bonepose GOM"), Path(o.figure).with_suffix(""))


run(main, snakemake.log[0])
