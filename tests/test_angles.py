import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bonepose.angles import cardan_zxy, grood_suntay, rotation_from_cardan_zxy
from conftest import random_rotations


def _abc(rng, n):
    # avoid gimbal lock at |b| = 90 deg, where the floating axis is undefined
    return np.column_stack([rng.uniform(-np.pi, np.pi, n), rng.uniform(-1.4, 1.4, n), rng.uniform(-np.pi, np.pi, n)])


def test_round_trip_angles_rotation_angles(rng):
    abc = _abc(rng, 500)
    Rp = random_rotations(rng, 500)
    Rd = Rp @ rotation_from_cardan_zxy(abc)
    np.testing.assert_allclose(cardan_zxy(Rp, Rd), abc, atol=1e-10)


def test_agrees_with_scipy_intrinsic_zxy(rng):
    """The geometric (floating-axis) formulation equals scipy's intrinsic Z-X-Y Cardan."""
    Rp = random_rotations(rng, 500)
    Rd = random_rotations(rng, 500)
    ours = cardan_zxy(Rp, Rd)
    ref = Rotation.from_matrix(Rp.transpose(0, 2, 1) @ Rd).as_euler("ZXY")
    np.testing.assert_allclose(ours, ref, atol=1e-9)


def test_scipy_builds_the_same_rotation(rng):
    abc = _abc(rng, 100)
    np.testing.assert_allclose(rotation_from_cardan_zxy(abc), Rotation.from_euler("ZXY", abc).as_matrix(), atol=1e-12)


@pytest.mark.parametrize("side", ["right", "left"])
def test_clinical_signs(side):
    """Flexion, adduction and internal rotation are positive on both sides."""
    eye = np.eye(3)[None]
    s = 1.0 if side == "right" else -1.0
    deg = np.radians(20.0)
    # hip flexion: the thigh's long axis swings so the knee moves anterior (+X)
    R = rotation_from_cardan_zxy(np.array([[deg, 0, 0]]))
    knee_dir = R[0] @ np.array([0, -1.0, 0])
    assert knee_dir[0] > 0
    np.testing.assert_allclose(grood_suntay(eye, R, joint="hip", side=side)[0], [deg, 0, 0], atol=1e-12)
    # knee flexion: the ankle moves posterior (-X) relative to the thigh
    R = rotation_from_cardan_zxy(np.array([[-deg, 0, 0]]))
    assert (R[0] @ np.array([0, -1.0, 0]))[0] < 0
    np.testing.assert_allclose(grood_suntay(eye, R, joint="knee", side=side)[0, 0], deg, atol=1e-12)
    # adduction: the distal end moves medially (towards -Z on the right, +Z on the left)
    R = rotation_from_cardan_zxy(np.array([[0, s * deg, 0]]))
    distal = R[0] @ np.array([0, -1.0, 0])
    assert distal[2] * s < 0
    np.testing.assert_allclose(grood_suntay(eye, R, joint="hip", side=side)[0], [0, deg, 0], atol=1e-12)
    # internal rotation: the anterior axis turns medially
    R = rotation_from_cardan_zxy(np.array([[0, 0, s * deg]]))
    assert (R[0] @ np.array([1.0, 0, 0]))[2] * s < 0
    np.testing.assert_allclose(grood_suntay(eye, R, joint="hip", side=side)[0], [0, 0, deg], atol=1e-12)
