import numpy as np

from bonepose.model import BallJoint, Coordinates, HingeJoint, Model
from conftest import random_rotations


def random_coordinates(model: Model, rng, n: int) -> Coordinates:
    rot = np.stack([random_rotations(rng, n) for _ in range(model.n_segments)], axis=1)
    for i, s in enumerate(model.segments[1:], start=1):
        rot[:, i] = s.joint.project(rot[:, i])
    return Coordinates(root_position=rng.normal(size=(n, 3)), rotations=rot)


def test_forward_kinematics_keeps_joints_together(model, rng):
    q = random_coordinates(model, rng, 30)
    poses = model.forward(q)
    for _name, ip, ic in model.joints():
        from_parent = np.einsum("nij,j->ni", poses.R[:, ip], model.segments[ic].joint_centre) + poses.p[:, ip]
        np.testing.assert_allclose(from_parent, poses.p[:, ic], atol=1e-12)
    # markers are rigid in their segment frames
    x = model.markers(poses)
    seg = model.marker_segment
    back = np.einsum("nmji,nmj->nmi", poses.R[:, seg], x - poses.p[:, seg])
    np.testing.assert_allclose(back, np.broadcast_to(model.marker_local, back.shape), atol=1e-12)


def test_coordinates_round_trip(model, rng):
    q = random_coordinates(model, rng, 30)
    q2 = model.coordinates(model.forward(q))
    np.testing.assert_allclose(q2.rotations, q.rotations, atol=1e-12)
    np.testing.assert_allclose(q2.root_position, q.root_position, atol=1e-12)


def test_json_round_trip(model, tmp_path):
    path = tmp_path / "model.json"
    model.save(path)
    back = Model.load(path)
    assert back.names == model.names
    assert back.marker_labels == model.marker_labels
    np.testing.assert_array_equal(back.marker_local, model.marker_local)
    for a, b in zip(back.segments, model.segments, strict=True):
        np.testing.assert_array_equal(a.joint_centre, b.joint_centre)
        assert a.joint == b.joint
    assert back.points.keys() == model.points.keys()


def test_hinge_joint_projects_and_moves_on_its_axis(rng):
    h = HingeJoint(axis=(0.0, 0.0, 1.0))
    R = random_rotations(rng, 40)
    P = h.project(R)
    theta = h.angle(P)
    np.testing.assert_allclose(P[:, 2, 2], 1.0, atol=1e-12)  # a rotation about Z
    np.testing.assert_allclose(h.project(P), P, atol=1e-12)
    moved = h.retract(P, np.full((40, 1), 0.1))
    np.testing.assert_allclose(h.angle(moved), np.angle(np.exp(1j * (theta + 0.1))), atol=1e-12)
    # the projection is the nearest hinge rotation: no sampled angle is closer
    grid = np.linspace(-np.pi, np.pi, 721)
    for k in range(5):
        cand = h.project(np.broadcast_to(np.eye(3), (1, 3, 3)))  # identity
        dists = [np.linalg.norm(h.retract(cand, np.array([[g]]))[0] - R[k]) for g in grid]
        assert np.linalg.norm(P[k] - R[k]) <= min(dists) + 1e-9


def test_with_joint_replaces_one_segment(model):
    hinge = model.with_joint("shank_r", HingeJoint())
    assert hinge.segment("shank_r").joint.kind == "hinge"
    assert hinge.segment("thigh_r").joint == BallJoint()
    assert hinge.n_dof == model.n_dof - 2
