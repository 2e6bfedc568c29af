"""Side-by-side comparisons of bonepose's real-data angles with other tools.

- **OpenSim IK** (Gait2354): ``hip_flexion``, ``hip_adduction``,
  ``hip_rotation`` have bonepose's clinical signs; ``knee_angle`` is
  negative in flexion. Its knee is one DOF with coupled translations, so
  only knee flexion is compared. Joint centres: the femur's origin is the
  hip centre, the tibia's the knee's (``*_body_poses_*.csv``).
- **Vicon Plug-in Gait**: ``RHipAngles``/``RKneeAngles`` (X flexion,
  Y adduction/varus, Z internal rotation), stored as C3D points. Joint
  centres: its femur's origin (``RFEO``) is the knee centre, and its
  proximal axis point (``RFEP``, one femur length up the axis) the hip
  centre.

Each measure is computed over the frames both have: the RMS difference,
the RMS difference after removing each curve's mean (the offset that
different anatomical frame definitions cause), and Pearson's correlation.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose.angles import COMPONENTS, joint_angles
from bonepose.experiment.metrics import joint_centres
from bonepose.io.c3d import read_c3d, read_c3d_points
from bonepose.io.mot import read_mot
from bonepose.model import CENTRE_LABELS, SIDE_PREFIX, Model, Poses

__all__ = [
    "rows_for_angles",
    "row_for_centre",
    "angle_agreement",
    "opensim_reference",
    "opensim_joint_centres",
    "pig_reference",
    "match_times",
    "opensim_comparison",
    "pig_comparison",
    "COLUMNS",
    "opensim_hip_centres",
    "pig_joint_centres",
    "pig_hip_centres",
    "pelvis_local",
    "cgm1_agreement",
    "read_c3d_points_raw",
    "CGM1_COLUMNS",
    "hip_rule_rows",
    "HIP_RULE_COLUMNS",
]

COLUMNS = (
    "reference",
    "side",
    "quantity",
    "unit",
    "n_frames",
    "rms",
    "rms_offset_removed",
    "mean_offset",
    "correlation",
    "mean_distance",
)


def rows_for_angles(reference: str, side: str, agreement: dict[tuple[str, str], dict[str, float]]) -> list[dict]:
    """Table rows (see :data:`COLUMNS`) for angle agreements."""
    return [
        {
            "reference": reference,
            "side": side,
            "quantity": f"{j}_{c}",
            "unit": "deg",
            "n_frames": a["n_frames"],
            "rms": a["rms_deg"],
            "rms_offset_removed": a["rms_offset_removed_deg"],
            "mean_offset": a["mean_offset_deg"],
            "correlation": a["correlation"],
            "mean_distance": float("nan"),
        }
        for (j, c), a in agreement.items()
    ]


def row_for_centre(reference: str, side: str, name: str, ours: NDArray, ref: NDArray) -> dict:
    """A table row: mean distance (cm) between two (N, 3) joint-centre trajectories in m."""
    d = np.linalg.norm(ours - ref, axis=1)
    ok = np.isfinite(d)
    nan = float("nan")
    return {
        "reference": reference,
        "side": side,
        "quantity": f"{name}_distance",
        "unit": "cm",
        "n_frames": int(ok.sum()),
        "rms": nan,
        "rms_offset_removed": nan,
        "mean_offset": nan,
        "correlation": nan,
        "mean_distance": float(100 * d[ok].mean()),
    }


def angle_agreement(ours: NDArray, ref: NDArray) -> dict[str, float]:
    """RMS, offset-removed RMS, mean offset (ours − ref) and correlation of two (N,) curves in deg."""
    ok = np.isfinite(ours) & np.isfinite(ref)
    d = ours[ok] - ref[ok]
    return {
        "n_frames": int(ok.sum()),
        "rms_deg": float(np.sqrt(np.mean(d * d))),
        "rms_offset_removed_deg": float(np.sqrt(np.mean((d - d.mean()) ** 2))),
        "mean_offset_deg": float(d.mean()),
        "correlation": float(np.corrcoef(ours[ok], ref[ok])[0, 1]),
    }


def match_times(ours_t: NDArray, ref_t: NDArray, tol: float = 1e-4) -> tuple[NDArray, NDArray]:
    """Indices (i_ours, i_ref) of the frames whose times agree within ``tol`` s."""
    j = np.searchsorted(ours_t, ref_t - tol)
    j = np.clip(j, 0, len(ours_t) - 1)
    ok = np.abs(ours_t[j] - ref_t) <= tol
    return j[ok], np.flatnonzero(ok)


def opensim_reference(
    mot_time: NDArray, mot: dict[str, NDArray], side: str, knee_sign: float = -1.0
) -> dict[tuple[str, str], NDArray]:
    """{(joint, component): (N,) deg} in bonepose's signs, from an OpenSim IK .mot. ``knee_sign``: the sign of knee
    flexion in the model's ``knee_angle`` (-1 on Gait2354/2392, +1 on Rajagopal's walker knee)."""
    s = "r" if side == "right" else "l"
    return {
        ("hip", "flexion"): mot[f"hip_flexion_{s}"],
        ("hip", "adduction"): mot[f"hip_adduction_{s}"],
        ("hip", "rotation"): mot[f"hip_rotation_{s}"],
        ("knee", "flexion"): knee_sign * mot[f"knee_angle_{s}"],
    }


def opensim_joint_centres(csv_path: str | Path, side: str) -> tuple[NDArray, dict[str, NDArray]]:
    """(time, {"HJC": (N, 3), "KJC": (N, 3)}) in m from OpenSim's body-pose CSV (femur and tibia origins)."""
    data = np.genfromtxt(csv_path, delimiter=",", names=True)
    s = "r" if side == "right" else "l"
    pick = lambda body: np.column_stack([data[f"{body}_{s}_p{x}"] for x in "xyz"])  # noqa: E731
    return data["time"], {"HJC": pick("femur"), "KJC": pick("tibia")}


def pig_reference(points: dict[str, NDArray], side: str) -> dict[tuple[str, str], NDArray]:
    """{(joint, component): (N,) deg} from Plug-in Gait's angle points; an all-zero frame is a gap."""
    p = SIDE_PREFIX[side]
    out = {}
    for joint, name in (("hip", f"{p}HipAngles"), ("knee", f"{p}KneeAngles")):
        a = _zero_frames_as_gaps(points[name])
        for k, comp in enumerate(("flexion", "adduction", "rotation")):
            out[(joint, comp)] = a[:, k]
    return out


def _clinical_deg(model: Model, poses: Poses) -> dict[str, NDArray]:

    return {k: np.degrees(v) for k, v in joint_angles(model, poses).items()}


def _joint_of(model: Model, kind: str, side: str) -> str:
    return next(j.name for j in model.joint_list() if j.kind == kind and j.side == side)


def opensim_comparison(
    model: Model,
    poses: Poses,
    time_s: NDArray,
    ik_mot: str | Path,
    body_poses_csv: str | Path,
    knee_sign: float = -1.0,
) -> tuple[dict[str, list], dict]:
    """A bilateral reconstruction against OpenSim IK: the table (:data:`COLUMNS`) and the overlay curves.

    Angles against the IK motion file (over the frames both have), and the
    hip and knee centres against the bodies' origins in ``body_poses_csv``.
    The curves are ``{side: {(joint, component): (t, ours, t_ref, ref)}}``
    for :func:`bonepose.viz.studies.fig_realdata_overlay`.
    """

    ang = _clinical_deg(model, poses)
    t_ref, mot = read_mot(ik_mot)
    io_, ir = match_times(time_s, t_ref)
    centres = joint_centres(model, poses)
    rows: list[dict] = []
    curves: dict = {}
    for side in ("right", "left"):
        ref = opensim_reference(t_ref, mot, side, knee_sign)
        agree, curves[side] = {}, {}
        for (j, c), r in ref.items():
            ours = ang[_joint_of(model, j, side)][:, COMPONENTS.index(c)]
            agree[(j, c)] = angle_agreement(ours[io_], r[ir])
            curves[side][(j, c)] = (time_s, ours, t_ref, r)
        rows += rows_for_angles("opensim_ik", side, agree)
        t_body, body = opensim_joint_centres(body_poses_csv, side)
        jb, kb = match_times(time_s, t_body, tol=0.25 / 60.0)  # the CSV's times are rounded to 1 ms
        for kind in ("hip", "knee"):
            joint = model.joint_map()[_joint_of(model, kind, side)]
            name = CENTRE_LABELS[kind]
            rows.append(row_for_centre("opensim_ik", side, name, centres[joint.centre_label][jb], body[name][kb]))
    return {c: [r[c] for r in rows] for c in COLUMNS}, curves


def pig_joint_centres(c3d: str | Path, side: str) -> dict[str, NDArray]:
    """Plug-in Gait's hip and knee centres (N, 3) in m, in bonepose's lab axes (Y up), from the femur's bone points."""

    p = SIDE_PREFIX[side]
    t = read_c3d(c3d, labels=[f"{p}FEP", f"{p}FEO"])
    return {"HJC": t.positions[:, 0], "KJC": t.positions[:, 1]}


def pig_comparison(model: Model, poses: Poses, time_s: NDArray, c3d: str | Path) -> tuple[dict[str, list], dict]:
    """A bilateral reconstruction against the Plug-in Gait angles and joint centres stored in the trial's C3D: the table and the curves."""

    ang = _clinical_deg(model, poses)
    centres = joint_centres(model, poses)
    points = read_c3d_points(c3d, ["RHipAngles", "RKneeAngles", "LHipAngles", "LKneeAngles"])
    rows: list[dict] = []
    curves: dict = {}
    for side in ("right", "left"):
        ref = pig_reference(points, side)
        agree, curves[side] = {}, {}
        for (j, c), r in ref.items():
            ours = ang[_joint_of(model, j, side)][:, COMPONENTS.index(c)]
            agree[(j, c)] = angle_agreement(ours, r)
            curves[side][(j, c)] = (time_s, ours, time_s, r)
        rows += rows_for_angles("plugin_gait", side, agree)
        pig = pig_joint_centres(c3d, side)
        for kind in ("hip", "knee"):
            joint = model.joint_map()[_joint_of(model, kind, side)]
            name = CENTRE_LABELS[kind]
            rows.append(row_for_centre("plugin_gait", side, name, centres[joint.centre_label], pig[name]))
    return {c: [r[c] for r in rows] for c in COLUMNS}, curves


def pelvis_local(poses: Poses, points: NDArray) -> tuple[float, float, float]:
    """A lab trajectory (N, 3) m in the pelvis frame of ``poses`` (root first): the median over frames (m)."""
    local = np.einsum("nji,nj->ni", poses.R[:, 0], points - poses.p[:, 0])
    c = np.nanmedian(local, axis=0)
    return (float(c[0]), float(c[1]), float(c[2]))


def opensim_hip_centres(
    model: Model, poses: Poses, time_s: NDArray, body_poses_csv: str | Path
) -> dict[str, tuple[float, float, float]]:
    """OpenSim's hip centres (the femurs' origins) in ``model``'s pelvis frame: per side, the median over the frames both have (m)."""
    out = {}
    for side in ("right", "left"):
        t_body, body = opensim_joint_centres(body_poses_csv, side)
        a, b = match_times(time_s, t_body, tol=0.25 / 60.0)
        sub = Poses(R=poses.R[a], p=poses.p[a], segments=poses.segments)
        out[side] = pelvis_local(sub, body["HJC"][b])
    return out


def pig_hip_centres(poses: Poses, c3d: str | Path) -> dict[str, tuple[float, float, float]]:
    """Plug-in Gait's hip centres (``RFEP``, ``LFEP``) in the pelvis frame of ``poses``, the trial's own frames: per side, the median (m)."""
    return {side: pelvis_local(poses, pig_joint_centres(c3d, side)["HJC"]) for side in ("right", "left")}


#: The columns of :func:`hip_rule_rows`.
HIP_RULE_COLUMNS = (
    "reference",
    "hip_centre",
    "side",
    "knee_flexion_offset_deg",
    "knee_flexion_r",
    "hip_adduction_offset_deg",
    "hip_adduction_r",
    "hjc_distance_cm",
    "static_knee_flexion_deg",
    "note",
)


def hip_rule_rows(reference: str, rule: str, model: Model, table: dict[str, list], note: str = "") -> list[dict]:
    """One row per side: how one hip-centre rule's reconstruction agrees with ``reference`` (from its comparison table)."""
    rows = []
    for side in ("right", "left"):
        get = {q: i for i, (s, q) in enumerate(zip(table["side"], table["quantity"], strict=True)) if s == side}
        pick = lambda q, c, get=get: float(table[c][get[q]]) if q in get else float("nan")  # noqa: E731
        static = model.meta.get("static_check", {}).get("angles_deg", {}).get(side, {})
        rows.append(
            {
                "reference": reference,
                "hip_centre": rule,
                "side": side,
                "knee_flexion_offset_deg": pick("knee_flexion", "mean_offset"),
                "knee_flexion_r": pick("knee_flexion", "correlation"),
                "hip_adduction_offset_deg": pick("hip_adduction", "mean_offset"),
                "hip_adduction_r": pick("hip_adduction", "correlation"),
                "hjc_distance_cm": pick("HJC_distance", "mean_distance"),
                "static_knee_flexion_deg": float(static.get("knee_flexion", float("nan"))),
                "note": note,
            }
        )
    return rows


#: The columns of :func:`cgm1_agreement`.
CGM1_COLUMNS = (
    "output",
    "side",
    "component",
    "n_frames",
    "mean_abs_diff_deg",
    "max_abs_diff_deg",
    "reference_range_deg",
)


def cgm1_agreement(angles: dict[str, NDArray], c3d: str | Path) -> tuple[dict[str, list], dict]:
    """bonepose's CGM1 angle outputs ({``RHipAngles``: (N, 3) deg ...}) against Plug-in Gait's own in the trial's C3D.

    Per output, side and component (sagittal, frontal, transverse): the mean
    and largest |difference| over the frames both have, and the reference's
    range. Also the overlay curves of the sagittal components and the
    knee's frontal one, as :func:`bonepose.viz.studies.fig_realdata_overlay` takes them.
    """
    points = read_c3d_points_raw(c3d, list(angles))
    rows: dict[str, list] = {c: [] for c in CGM1_COLUMNS}
    curves: dict = {"right": {}, "left": {}}
    for name, ours in angles.items():
        ref = points[name]
        side = "right" if name.startswith("R") else "left"
        for k, comp in enumerate(("sagittal", "frontal", "transverse")):
            d = np.abs(ours[:, k] - ref[:, k])
            ok = np.isfinite(d)
            for c, v in zip(
                CGM1_COLUMNS,
                (
                    name[1:],
                    side,
                    comp,
                    int(ok.sum()),
                    float(d[ok].mean()),
                    float(d[ok].max()),
                    float(np.ptp(ref[ok, k])),
                ),
                strict=True,
            ):
                rows[c].append(v)
        t = np.arange(len(ours))
        joint = name[1:].removesuffix("Angles")
        curves[side][(joint, "sagittal")] = (t, ours[:, 0], t, ref[:, 0])
        if joint == "Knee":
            curves[side][(joint, "frontal")] = (t, ours[:, 1], t, ref[:, 1])
    return rows, curves


def read_c3d_points_raw(c3d: str | Path, names: list[str]) -> dict[str, NDArray]:
    """Named C3D points as stored (Plug-in Gait's angles: degrees in the point slots); an all-zero frame is a gap."""

    return {k: _zero_frames_as_gaps(a) for k, a in read_c3d_points(c3d, names).items()}


def _zero_frames_as_gaps(values: NDArray) -> NDArray:
    """A copy of a point's (N, 3) values with its all-zero frames NaN: how a C3D writer marks a frame it could not compute."""
    a = np.array(values, dtype=float)
    a[np.all(a == 0.0, axis=1)] = np.nan
    return a
