"""The "true" motion: real experimental kinematics applied to the calibrated model.

As in the paper, a real walking trial drives the simulation:

1. GOM reconstructs the whole walking trial with the calibrated model;
2. the generalised coordinates (root position, and every rotation as a
   rotation vector — the root's relative to its mean orientation) are
   low-passed by a zero-lag Butterworth filter (``scipy.signal.sosfiltfilt``);
3. one gait cycle, heel strike to heel strike, is time-normalised onto the
   requested number of frames by a cubic spline, and labelled at the
   requested rate (the paper: 47 frames at 50 Hz, so the simulated cycle
   lasts 0.92 s and the gait frequency is 50/46 Hz);
4. the result is applied to the model; the true markers are the cluster
   markers rigidly attached to it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError
from bonepose.experiment.settings import TruthSettings
from bonepose.io.trial import MarkerTrial
from bonepose.methods import gom
from bonepose.model import Coordinates, Model, Poses
from bonepose.signal import lowpass

Array = NDArray[np.float64]

# scipy is imported inside the functions that use it: the workflow's
# per-trial jobs load a saved Truth and should not pay for scipy's import.

__all__ = ["Truth", "experimental_motion", "smoothed_cycle"]


@dataclass
class Truth:
    """The true motion.

    Attributes
    ----------
    coordinates : Coordinates
        (n_frames) generalised coordinates.
    poses : Poses
    markers : (n_frames, M, 3) array, m
        True cluster marker positions, in ``model.marker_labels`` order.
    time_s : (n_frames,) array, s
        From 0 at the first heel strike.
    gait_frequency_hz : float
        1 / duration of the simulated cycle.
    """

    coordinates: Coordinates
    poses: Poses
    markers: Array
    time_s: Array
    gait_frequency_hz: float


def _to_vectors(q: Coordinates, R_ref: Array) -> Array:
    from scipy.spatial.transform import Rotation  # scipy's submodule on first use: start-up does not pay for it

    n, S = q.rotations.shape[:2]
    rel = q.rotations.copy()
    rel[:, 0] = R_ref.T @ q.rotations[:, 0]
    rv = Rotation.from_matrix(rel.reshape(-1, 3, 3)).as_rotvec().reshape(n, S * 3)
    return np.concatenate([q.root_position, rv], axis=1)


def _from_vectors(model: Model, v: Array, R_ref: Array) -> Coordinates:
    from scipy.spatial.transform import Rotation  # scipy's submodule on first use: start-up does not pay for it

    n = v.shape[0]
    S = model.n_segments
    rot = Rotation.from_rotvec(v[:, 3:].reshape(-1, 3)).as_matrix().reshape(n, S, 3, 3)
    rot[:, 0] = R_ref @ rot[:, 0]
    for i in range(1, S):
        rot[:, i] = model.segments[i].joint.project(rot[:, i])
    return Coordinates(root_position=v[:, :3].copy(), rotations=rot)


def experimental_motion(
    model: Model, walk: MarkerTrial, truth: TruthSettings, gom_options: gom.GomOptions = gom.GomOptions()
) -> Truth:
    """Build the true motion from a real walking trial (see the module docstring) as ``truth`` says; step 1 runs
    GOM with ``gom_options``."""
    truth.check_against(walk)
    markers = walk.select(list(model.marker_labels), what="walking-trial marker", absent="nan")
    # markers the model carries but the walk lacks (landmarks kept on in the
    # simulation) are missing values: GOM drops their residuals
    rec = gom.reconstruct(model, markers, gom_options)
    if not rec.valid.all():
        bad = int((~rec.valid).sum())
        raise InputError(
            walk.source, "markers", f"GOM could not reconstruct {bad} frames of the walking trial (missing markers)"
        )
    return smoothed_cycle(model, model.coordinates(rec.poses), walk, truth)


def smoothed_cycle(model: Model, q: Coordinates, walk: MarkerTrial, cycle: TruthSettings) -> Truth:
    """Steps 2–4 of the module docstring on coordinates ``q`` of every frame of ``walk``: low-pass, the cycle resampled, forward kinematics."""
    from scipy.interpolate import CubicSpline  # scipy's submodule on first use: start-up does not pay for it
    from scipy.spatial.transform import Rotation  # scipy's submodule on first use: start-up does not pay for it

    cycle.check_against(walk)
    cycle_start_s, cycle_end_s, n_frames, rate_hz = cycle.cycle_start_s, cycle.cycle_end_s, cycle.frames, cycle.rate_hz
    R_ref = Rotation.from_matrix(q.rotations[:, 0]).mean().as_matrix()
    v = lowpass(_to_vectors(q, R_ref), walk.rate_hz, cycle.cutoff_hz, cycle.filter_order)
    spline = CubicSpline(walk.time_s, v, axis=0)
    t_src = np.linspace(cycle_start_s, cycle_end_s, n_frames)
    q_true = _from_vectors(model, spline(t_src), R_ref)
    poses = model.forward(q_true)
    time_s = np.arange(n_frames) / rate_hz
    return Truth(
        coordinates=q_true,
        poses=poses,
        markers=model.markers(poses),
        time_s=time_s,
        gait_frequency_hz=float(rate_hz / (n_frames - 1)),
    )
