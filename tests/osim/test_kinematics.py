"""Forward kinematics of OpenSim models against OpenSim 4.6's own (the peers extra), and analytic truths."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bonepose.osim.kinematics import axis_rotation, forward, marker_positions
from bonepose.osim.model import OsimModel, read_osim
from helpers import CORPUS, S01, needs_corpus
from osim_helpers import opensim_coordinates, opensim_positions, synthetic_model

MOTION = {"rotational": 1, "translational": 2, "coupled": 3}


def _random_q(model: OsimModel, rng: np.random.Generator, n: int) -> np.ndarray:
    lo = np.array([max(c.range[0], -2.0) for c in model.coordinates])
    hi = np.array([min(c.range[1], 2.0) for c in model.coordinates])
    return rng.uniform(lo, hi, (n, len(lo)))


def _against_opensim(path: Path, frames: int = 6) -> tuple[float, float]:
    """The largest difference (m, and of rotation-matrix entries) from OpenSim's body poses and markers over random
    coordinates, each set without enforcing the couplers, as OpenSim's are."""
    pytest.importorskip("opensim", reason="the peers extra is not installed")
    model = read_osim(path)
    assert [(c.name, MOTION[c.motion]) for c in model.coordinates] == opensim_coordinates(path)
    q = _random_q(model, np.random.default_rng(7), frames)
    poses = forward(model, q)
    markers = marker_positions(model, q, poses)
    worst_p = worst_R = 0.0
    for k in range(frames):
        bodies, theirs = opensim_positions(path, list(q[k]), model.coordinate_names)
        for name, (R, p) in bodies.items():
            worst_p = max(worst_p, float(np.abs(poses.p[name][k] - p).max()))
            worst_R = max(worst_R, float(np.abs(poses.R[name][k] - R).max()))
        for j, name in enumerate(model.marker_names):
            worst_p = max(worst_p, float(np.abs(markers[k, j] - theirs[name]).max()))
    return worst_p, worst_R


def test_every_joint_type_and_function_as_opensim_moves_them(tmp_path: Path) -> None:
    """Free, ball, universal, gimbal, custom (a line, a polynomial, both splines, a multiplier, a piecewise line and a
    constant), slider, planar, weld and pin joints in one chain, an offset frame on another found by a relative path."""
    worst_p, worst_R = _against_opensim(synthetic_model(tmp_path / "synthetic.osim"))
    assert worst_p < 1e-9 and worst_R < 1e-9


def test_the_shipped_gait2354_model_as_opensim_moves_it() -> None:
    worst_p, worst_R = _against_opensim(S01 / "subject01_simbody.osim")
    assert worst_p < 1e-9 and worst_R < 1e-9


@needs_corpus
@pytest.mark.parametrize(
    "model",
    sorted(str(p.relative_to(CORPUS)) for p in CORPUS.glob("opensim_*/**/*.osim")) if CORPUS.is_dir() else [],
)
def test_every_corpus_model_as_opensim_moves_it(model: str) -> None:
    """Gait2392 (subject01) and the Rajagopal-based scaled models (patellofemoral couplers, walker knees)."""
    worst_p, worst_R = _against_opensim(CORPUS / model, frames=4)
    assert worst_p < 1e-9 and worst_R < 1e-9


def test_a_pin_turns_its_marker_about_the_axis(tmp_path: Path) -> None:
    """Analytic: the chain's last pin turns its body about its frame's Z; the marker keeps its distance from the axis
    and moves by the chord of the angle."""
    model = read_osim(synthetic_model(tmp_path / "synthetic.osim"))
    q = np.tile(model.default_coordinates(), (2, 1))
    pin = model.coordinate_names.index("pin_coupled")
    q[1, pin] += 0.7
    j = next(j for j in model.joints if j.child == "b9")
    poses = forward(model, q)
    m = marker_positions(model, q, poses)[:, model.marker_names.index("m9_1")]
    RF = poses.R["b8"] @ j.parent_R
    pF = poses.p["b8"] + poses.R["b8"] @ j.parent_p
    local = np.einsum("nji,nj->ni", RF, m - pF)  # the marker in the joint's parent frame
    assert np.allclose(local[0, 2], local[1, 2], atol=1e-12)
    r0, r1 = np.hypot(*local[0, :2]), np.hypot(*local[1, :2])
    assert np.isclose(r0, r1, atol=1e-12)
    ang = np.arctan2(local[1, 1], local[1, 0]) - np.arctan2(local[0, 1], local[0, 0])
    assert np.isclose((ang + np.pi) % (2 * np.pi) - np.pi, 0.7, atol=1e-12)


def test_axis_rotation_is_a_rotation() -> None:
    axis = np.array([0.3, -0.5, 0.81])
    axis /= np.linalg.norm(axis)
    R = axis_rotation(axis, np.array([0.0, 0.4, -2.0]))
    assert np.allclose(R @ np.swapaxes(R, 1, 2), np.eye(3), atol=1e-15)
    assert np.allclose(np.linalg.det(R), 1.0)
    assert np.allclose(R @ axis, axis, atol=1e-15)
    assert np.allclose(R[0], np.eye(3))


def test_couplers_set_the_dependent_coordinate(tmp_path: Path) -> None:
    model = read_osim(synthetic_model(tmp_path / "synthetic.osim"))
    q = model.couple(np.zeros((1, len(model.coordinates))))
    # pin_coupled = 0.8 * spline(pin) and the spline passes through (0, 0.1)
    assert np.isclose(q[0, model.coordinate_names.index("pin_coupled")], 0.08, atol=1e-15)
