import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bonepose.so3 import compose, cross, exp_so3, finite_points, frame_from_axes, rigid_fit, rotate, skew
from conftest import random_rotations


def test_exp_matches_scipy(rng):
    w = rng.normal(size=(200, 3)) * 1.5
    w[:5] *= 1e-9  # the series branch
    np.testing.assert_allclose(exp_so3(w), Rotation.from_rotvec(w).as_matrix(), atol=1e-13)
    np.testing.assert_array_equal(exp_so3(np.zeros(3)), np.eye(3))


def test_skew_is_cross(rng):
    a, b = rng.normal(size=(2, 10, 3))
    np.testing.assert_allclose(np.einsum("nij,nj->ni", skew(a), b), np.cross(a, b), atol=1e-14)


def test_frame_from_axes_is_right_handed(rng):
    u, v = rng.normal(size=(2, 50, 3))
    for order in ("xy", "zx", "yz", "yx", "xz", "zy"):
        F = frame_from_axes(u, v, order)
        np.testing.assert_allclose(np.linalg.det(F), 1.0, atol=1e-12)
        np.testing.assert_allclose(F.transpose(0, 2, 1) @ F, np.broadcast_to(np.eye(3), F.shape), atol=1e-12)
        i = "xyz".index(order[0])
        np.testing.assert_allclose(F[:, :, i], u / np.linalg.norm(u, axis=1, keepdims=True), atol=1e-12)


def test_rigid_fit_recovers_random_transform_exactly(rng):
    """SOM recovers a random rigid transform of a random marker array, to 1e-9."""
    n, m = 100, 5
    local = rng.normal(scale=0.1, size=(m, 3))
    R = random_rotations(rng, n)
    v = rng.normal(size=(n, 3))
    y = np.einsum("nij,mj->nmi", R, local) + v[:, None]
    R_fit, v_fit, e = rigid_fit(local, y)
    np.testing.assert_allclose(R_fit, R, atol=1e-9)
    np.testing.assert_allclose(v_fit, v, atol=1e-9)
    assert np.all(e < 1e-18)


def test_rigid_fit_handles_reflection_case(rng):
    # a planar array, where the SVD can return a reflection: det must be +1
    local = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.1, 0.1, 0]], float)
    R = random_rotations(rng, 20)
    y = np.einsum("nij,mj->nmi", R, local)
    R_fit, _, _ = rigid_fit(local, y)
    np.testing.assert_allclose(np.linalg.det(R_fit), 1.0, atol=1e-12)
    np.testing.assert_allclose(R_fit, R, atol=1e-9)


def test_rigid_fit_flags_too_few_or_collinear_markers(rng):
    local = rng.normal(scale=0.1, size=(4, 3))
    y = np.broadcast_to(local, (3, 4, 3)).copy()
    y[0, 1:3] = np.nan  # only two markers left
    y[1, :, :] = np.linspace(0, 1, 4)[:, None] * np.array([1.0, 2.0, 3.0])  # collinear
    R, v, e = rigid_fit(local, y)
    assert np.isnan(R[0]).all() and np.isnan(e[0])
    assert np.isnan(R[1]).all()
    assert np.isfinite(R[2]).all() and e[2] < 1e-20


@pytest.mark.parametrize("shape", [(7, 5, 3), (4, 3), (3,), (0, 2, 3), (6, 2)])
def test_finite_points_is_all_finite_over_the_last_axis(shape):
    """finite_points is np.all(np.isfinite(v), axis=-1) exactly, NaN and infinities in any coordinate, any leading axes."""
    rng = np.random.default_rng(3)
    v = rng.standard_normal(shape)
    flat = v.reshape(-1)
    flat[rng.random(flat.size) < 0.2] = np.nan
    flat[rng.random(flat.size) < 0.1] = -np.inf
    got = finite_points(v)
    assert got.dtype == np.bool_ and got.shape == shape[:-1]
    np.testing.assert_array_equal(got, np.all(np.isfinite(v), axis=-1))


def test_compose_and_rotate_are_matrix_products(rng):
    """compose is A @ B and rotate R @ v to rounding, over any leading axes with broadcasting; compose of rotations is
    a rotation; both are the same whatever the number of frames (each frame's entries alone)."""
    A, B = random_rotations(rng, 50), random_rotations(rng, 50)
    np.testing.assert_allclose(compose(A, B), A @ B, atol=1e-15)
    np.testing.assert_allclose(compose(A[:, None], B[None, :5]), A[:, None] @ B[None, :5], atol=1e-15)
    C = compose(A, B)
    np.testing.assert_allclose(compose(np.swapaxes(C, -1, -2), C), np.broadcast_to(np.eye(3), C.shape), atol=1e-14)
    v = rng.normal(size=(50, 3))
    np.testing.assert_allclose(rotate(A, v), (A @ v[..., None])[..., 0], atol=1e-15)
    np.testing.assert_allclose(rotate(A, v[0]), A @ v[0], atol=1e-15)
    np.testing.assert_array_equal(compose(A[7:9], B[7:9]), compose(A, B)[7:9])
    np.testing.assert_array_equal(rotate(A[7:9], v[7:9]), rotate(A, v)[7:9])


def test_cross_is_numpys_bit_for_bit(rng):
    """cross gives np.cross's bits (the same products and differences), broadcast, along another axis, and on a
    single vector; extreme magnitudes included, where a reordered sum would round differently."""
    a = rng.normal(size=(40, 7, 3)) * np.exp(rng.normal(size=(40, 7, 1)) * 20)
    b = rng.normal(size=(40, 7, 3)) * np.exp(rng.normal(size=(40, 7, 1)) * 20)
    np.testing.assert_array_equal(cross(a, b), np.cross(a, b))
    np.testing.assert_array_equal(cross(a[:, :1], b), np.cross(a[:, :1], b))
    np.testing.assert_array_equal(cross(a[0, 0], b), np.cross(a[0, 0], b))
    m, A = rng.normal(size=(40, 3, 1)), rng.normal(size=(40, 3, 2))
    np.testing.assert_array_equal(cross(m, A, axis=1), np.cross(m, A, axis=1))
    assert cross(m, A, axis=1).shape == (40, 3, 2)
