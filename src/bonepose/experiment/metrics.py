"""The paper's error measures, per trial and over an ensemble of trials.

- **Angle errors:** estimated minus true Grood & Suntay angle, per frame;
  summarised per trial by the time-averaged absolute error and the RMS.
- **Joint dislocation:** at each joint, the distance between the joint
  centre carried by the proximal segment and the distal segment's origin
  (its proximal end). Zero for any linked-model method.
- **Joint-centre error:** the distance of the estimated joint centre from
  the true one, taking the distal segment's proximal end as the joint
  centre (HJC, KJC) and the shank's distal end as the AJC.

Ensemble statistics are the mean and the sample SD (ddof=1) over trials of
the per-trial time averages.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bonepose.angles import joint_angles
from bonepose.model import SIDE_SUFFIX, Model, Poses
from bonepose.so3 import rotate

Array = NDArray[np.float64]

__all__ = [
    "dislocation",
    "joint_centres",
    "measure_sides",
    "joint_centre_error",
    "angle_errors",
    "summarise",
    "ensemble",
]


def dislocation(model: Model, poses: Poses) -> dict[str, Array]:
    """Per joint, (N,) distance in m between its proximal and distal estimates."""
    out = {}
    for name, ip, ic in model.joints():
        from_parent = (
            rotate(poses.R[:, ip], model.segments[ic].joint_centre) + poses.p[:, ip]
        )  # as Model.forward places the child: exactly 0 on a joint
        out[name] = np.linalg.norm(from_parent - poses.p[:, ic], axis=-1)
    return out


def joint_centres(model: Model, poses: Poses) -> dict[str, Array]:
    """Lab positions (N, 3) in m of HJC, KJC (distal segments' origins) and AJC.

    Keys: ``HJC_r``, ``KJC_r``, ``AJC_r`` (and ``_l``).
    """
    out = {j.centre_label: poses.p[:, j.child] for j in model.joint_list()}
    for name in model.points:
        out[name] = model.point(poses, name)
    return out


def measure_sides(model: Model) -> dict[str, tuple[str, str]]:
    """The name and side of everything measured per joint: ``{"hip_r": ("hip", "right"), "HJC_r": ("HJC", "right"), ...}``.

    Joints by their kind, joint centres (:func:`joint_centres`) by their
    label, named points by their name less the side suffix of the segment
    that carries them.
    """
    out = {}
    for j in model.joint_list():
        out[j.name] = (j.kind, j.side)
        out[j.centre_label] = (j.centre_label.removesuffix(SIDE_SUFFIX[j.side]), j.side)
    for name, (seg, _xyz) in model.points.items():
        side = model.segment(seg).side
        out[name] = (name.removesuffix(SIDE_SUFFIX[side]) if SIDE_SUFFIX[side] else name, side)
    return out


def joint_centre_error(model: Model, poses: Poses, truth: Poses, truth_model: Model | None = None) -> dict[str, Array]:
    """Per joint centre, (N,) distance in m from the true position (the truth's named points by ``truth_model``, ``model`` when None)."""
    est = joint_centres(model, poses)
    ref = joint_centres(truth_model or model, truth)
    return {k: np.linalg.norm(est[k] - ref[k], axis=-1) for k in est}


def angle_errors(model: Model, poses: Poses, truth: Poses) -> dict[str, Array]:
    """Per joint, (N, 3) estimated − true (flexion, adduction, rotation), rad."""
    est = joint_angles(model, poses)
    ref = joint_angles(model, truth)
    return {k: est[k] - ref[k] for k in est}


def summarise(
    model: Model, poses: Poses, truth: Poses, truth_model: Model | None = None
) -> dict[str, dict[str, Array]]:
    """One trial's time-averaged measures.

    ``model`` is the one the estimated poses belong to; ``truth_model`` the
    truth's, where a method calibrated its own (``gom_sc``; ``model`` when
    None).

    Returns
    -------
    dict with
        ``angle_mean_abs`` / ``angle_rms``: joint -> (3,) rad;
        ``dislocation_mean``: joint -> float, m;
        ``joint_centre_error_mean``: centre -> float, m.
    """
    ae = angle_errors(model, poses, truth)
    return {
        "angle_mean_abs": {k: np.nanmean(np.abs(v), axis=0) for k, v in ae.items()},
        "angle_rms": {k: np.sqrt(np.nanmean(v * v, axis=0)) for k, v in ae.items()},
        "dislocation_mean": {k: float(np.nanmean(v)) for k, v in dislocation(model, poses).items()},
        "joint_centre_error_mean": {
            k: float(np.nanmean(v)) for k, v in joint_centre_error(model, poses, truth, truth_model).items()
        },
    }


def ensemble(values: Array) -> tuple[Array, Array]:
    """Mean and sample SD over the first axis (trials)."""
    v = np.asarray(values, dtype=float)
    sd = np.std(v, axis=0, ddof=1) if v.shape[0] > 1 else np.zeros(v.shape[1:])
    return np.mean(v, axis=0), sd
