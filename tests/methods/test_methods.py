"""The methods against analytic truths: exact recovery without artefact, and
GOM's guarantees under artefact."""

import warnings

import numpy as np
import pytest

from bonepose.angles import joint_angles
from bonepose.experiment.metrics import dislocation, summarise
from bonepose.methods import gom, method_names, native, reconstruct
from bonepose.methods.gom import GomOptions, reconstruct_reference
from bonepose.model import Coordinates, HingeJoint

NEEDS_C = pytest.mark.skipif(not native.available(), reason="no C compiler: the C kernels are not built")


def _pose_error(poses, truth_poses):
    dR = np.abs(poses.R - truth_poses.R).max()
    dp = np.abs(poses.p - truth_poses.p).max()
    return dR, dp


@pytest.mark.parametrize("method", method_names())
def test_zero_artefact_exact_recovery(method, model, truth):
    """Without artefact every method recovers the truth; gom_hinge, whose knee is a hinge, a hinge-knee truth."""
    true_poses, markers = truth.poses, truth.markers
    if method == "gom_hinge":
        from bonepose.methods.hinge import hinge_model

        hm = hinge_model(model)
        true_poses = hm.forward(hm.coordinates(truth.poses))
        markers = hm.markers(true_poses)
    rec = reconstruct(method, model, markers)
    dR, dp = _pose_error(rec.poses, true_poses)
    assert dR < 1e-6 and dp < 1e-6, (dR, dp)
    assert rec.valid.all() and rec.converged.all()
    s = summarise(model, rec.poses, true_poses)
    for group in ("angle_mean_abs", "angle_rms"):
        for v in s[group].values():
            assert np.all(v <= 1e-6)
    for group in ("dislocation_mean", "joint_centre_error_mean"):
        for v in s[group].values():
            assert v <= 1e-6


@pytest.mark.parametrize("method", ["gom", "gom_ks", "gom_irls", "gom_hinge", "gom_sc"])
def test_gom_family_never_dislocates(method, model, trials):
    for t in trials[:5]:
        rec = reconstruct(method, model, t.markers)
        for d in dislocation(rec.model or model, rec.poses).values():
            assert d.max() <= 1e-9


def test_ta_ba_never_dislocate_but_dm_som_do(model, trials):
    t = trials[0]
    for m in ("ta", "ba"):
        for d in dislocation(model, reconstruct(m, model, t.markers).poses).values():
            assert d.max() <= 1e-9
    for m in ("dm", "som"):
        for d in dislocation(model, reconstruct(m, model, t.markers).poses).values():
            assert d.mean() > 1e-3


def test_gom_cost_never_rises_and_all_frames_converge(model, trials):
    for t in trials:
        rec = reconstruct("gom", model, t.markers)
        assert np.all(rec.cost <= rec.initial_cost)
        assert rec.converged.all()
        assert np.all(rec.iterations >= 1) and np.all(rec.iterations < GomOptions().max_iter)


def _distance_to_optimum(model, poses, markers):
    """The Newton distance |H⁻¹g|∞ (rad or m) from a solution to the optimum of Eq. (3)."""
    q = model.coordinates(poses, project=False)
    _, w, _ = gom.start(model, markers, GomOptions())
    H, g, _ = gom.Problem(model).normal_equations(q, markers, w)
    return np.abs(np.linalg.solve(H, g[..., None])[..., 0]).max()


#: The least-squares reference of each trial, as the backends' cases share it.
_REFERENCES: dict[int, object] = {}


@pytest.mark.parametrize("backend", [pytest.param("c", marks=NEEDS_C), "numba", "numpy"])
@pytest.mark.parametrize("k", [0, 7, 13])
def test_batched_gom_matches_least_squares_reference(model, trials, k, backend):
    """Both GOM backends and the polished least_squares reference sit on the optimum: |H⁻¹g| < 1e-12 for all
    three, and so they agree to 1e-10 rad. (The reference's trust region alone can stop 1e-7 rad short;
    its Newton polish, not GOM's code, takes it the rest of the way.)"""
    markers = trials[k].markers
    fast = gom.reconstruct(model, markers, GomOptions(backend=backend))
    if k not in _REFERENCES:  # the reference is the same for every backend: solved once per trial and worker
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            _REFERENCES[k] = reconstruct_reference(model, markers)
    ref = _REFERENCES[k]
    assert ref.converged.all()
    a_fast = joint_angles(model, fast.poses)
    a_ref = joint_angles(model, ref.poses)
    for j in a_fast:
        np.testing.assert_allclose(a_fast[j], a_ref[j], rtol=0, atol=1e-10)
    np.testing.assert_allclose(fast.poses.p, ref.poses.p, rtol=0, atol=1e-10)
    assert _distance_to_optimum(model, fast.poses, markers) < 1e-12
    assert _distance_to_optimum(model, ref.poses, markers) < 1e-12
    assert np.all(fast.cost <= ref.cost * (1 + 1e-12))


def test_compiled_kernel_equals_numpy_path(model, trials):
    """The Numba kernel and the numpy iteration run one algorithm: same poses to rounding, same iterations."""
    hinge = model.with_joint("shank_r", HingeJoint(axis=(0.0, 0.0, 1.0)))
    gappy = trials[3].markers.copy()
    gappy[10:20, 2] = np.nan
    for m, markers in (
        (model, np.concatenate([t.markers for t in trials[:4]])),
        (hinge, trials[1].markers),
        (model, gappy),
    ):
        a = gom.reconstruct(m, markers, GomOptions(backend="numba"))
        b = gom.reconstruct(m, markers, GomOptions(backend="numpy"))
        assert np.max(np.abs(a.poses.R - b.poses.R)) < 1e-11
        assert np.max(np.abs(a.poses.p - b.poses.p)) < 1e-11
        assert a.converged.all() and b.converged.all()
        assert (
            np.mean(a.iterations == b.iterations) > 0.95
        )  # the same algorithm: the same iterations, bar rounding ties


class _VaryingAxesBall:
    """A ball joint that does not give its axes as constant (as a joint whose axes move with it would not)."""

    kind = "ball"
    n_dof = 3

    def __init__(self) -> None:
        from bonepose.model import BallJoint

        self._ball = BallJoint()

    def axes(self, R_rel):
        return self._ball.axes(R_rel)

    def constant_axes(self):
        return None

    def retract(self, R_rel, delta):
        return self._ball.retract(R_rel, delta)

    def project(self, R_rel):
        return self._ball.project(R_rel)

    def to_dict(self):
        return {"kind": "ball"}


def test_a_joint_without_constant_axes_is_solved_by_numpy(model, trials):
    """A joint that cannot give its axes as constant keeps the compiled kernels out: "auto" solves it in numpy, to the
    compiled solution's rounding; naming a compiled backend is an error that says why."""
    varying = model.with_joint("shank_r", _VaryingAxesBall())
    assert gom.Problem(varying).kernel_model is None and gom.Problem(model).kernel_model is not None
    a = gom.reconstruct(varying, trials[0].markers)
    b = gom.reconstruct(model, trials[0].markers)
    assert np.max(np.abs(a.poses.R - b.poses.R)) < 1e-11 and a.converged.all()
    with pytest.raises(RuntimeError, match="axes are not constant"):
        gom.reconstruct(varying, trials[0].markers, GomOptions(backend="numba"))


def test_newton_hessian_equals_finite_differences(model, trials):
    """JᵀWJ plus the second-order moment terms is the Hessian of Eq. (3) in the solver's increments."""
    for m in (model, model.with_joint("shank_r", HingeJoint(axis=(0.3, 0.2, 0.9)))):
        markers = trials[4].markers[:2]
        q0, w, _ = gom.start(m, markers, GomOptions())
        problem = gom.Problem(m)
        H, g, c, Hs = problem.normal_equations(q0, markers, w, newton=True)
        P = problem.n_params
        h = 1e-4
        f = lambda d, problem=problem, q0=q0, markers=markers, w=w: problem.objective(
            problem.retract(q0, d), markers, w
        )
        fd = np.zeros((2, P, P))
        for i in range(P):
            for j in range(P):
                ei, ej = np.zeros((2, P)), np.zeros((2, P))
                ei[:, i], ej[:, j] = h, h
                fd[:, i, j] = (f(ei + ej) - f(ei - ej) - f(-ei + ej) + f(-ei - ej)) / (4 * h * h) / 2
        np.testing.assert_allclose(H + Hs, fd, rtol=1e-5, atol=1e-7 * np.abs(fd).max())
        assert np.abs(Hs).max() > 1e-6 * np.abs(H).max()  # the second-order part is not nothing


def test_gom_with_missing_marker_uses_the_rest(model, truth):
    markers = truth.markers.copy()
    markers[10:20, model.marker_labels.index(model.segment("thigh_r").markers[0])] = np.nan
    rec = reconstruct("gom", model, markers)
    assert rec.valid.all()
    assert np.all(rec.markers_used[10:20] == len(model.marker_labels) - 1)
    _, dp = _pose_error(rec.poses, truth.poses)
    assert dp < 1e-6


@pytest.mark.parametrize("backend", [pytest.param("c", marks=NEEDS_C), "numba", "numpy"])
def test_hinge_knee_recovers_a_hinge_truth_from_a_perturbed_start(model, truth, backend):
    """A hinge joint plugs into GOM unchanged: from a start 0.3 rad off at the knee, 0.1 rad at the hip and
    pelvis and 2 cm at the root, a hinge-knee truth is recovered exactly, knee flexion included."""
    hinge = model.with_joint("shank_r", HingeJoint(axis=(0.0, 0.0, 1.0)))
    q = truth.coordinates
    i = hinge.names.index("shank_r")
    rot = q.rotations.copy()
    rot[:, i] = hinge.segments[i].joint.project(rot[:, i])
    q_h = Coordinates(q.root_position, rot)
    poses = hinge.forward(q_h)
    markers = hinge.markers(poses)
    problem = gom.Problem(hinge)
    n = markers.shape[0]
    delta = np.zeros((n, problem.n_params))
    delta[:, 0:3] = 0.02
    delta[:, 3:6] = 0.1  # the pelvis
    delta[:, problem.cols[1]] = -0.1  # the hip
    delta[:, problem.cols[i]] = 0.3  # the knee's one DOF
    q0 = problem.retract(q_h, delta)
    q_sol, info = gom.solve(problem, markers, q0, np.ones(markers.shape[:2]), GomOptions(backend=backend))
    assert info["converged"].all() and np.all(info["initial_cost"] > 1e-4)
    dR, dp = _pose_error(hinge.forward(q_sol), poses)
    assert dR < 1e-9 and dp < 1e-9
    got, want = joint_angles(hinge, hinge.forward(q_sol))["knee_r"], joint_angles(hinge, poses)["knee_r"]
    np.testing.assert_allclose(got[:, 0], want[:, 0], atol=1e-9)  # knee flexion, which the start had 0.3 rad wrong


def test_dm_refuses_a_two_marker_segment(model, truth):
    seg = model.segments[1]
    from dataclasses import replace

    from bonepose.model import Model

    two = replace(seg, markers=seg.markers[:2], marker_local=seg.marker_local[:2])
    m2 = Model(segments=(model.segments[0], two, model.segments[2]), points=model.points)
    markers = m2.markers(m2.forward(truth.coordinates))
    with pytest.raises(ValueError, match="thigh_r.*2 cluster markers"):
        reconstruct("dm", m2, markers)
    # GOM still works on it: the joint constraints carry the thigh
    rec = reconstruct("gom", m2, markers)
    assert np.abs(rec.poses.p - m2.forward(truth.coordinates).p).max() < 1e-6


def test_moment_normal_equations_equal_the_dense_jacobian(model, trials):
    """The structured JᵀWJ / JᵀWr (per-segment moments) equals the explicit Jacobian's, also with a hinge and a gap."""
    from bonepose.methods import gom

    for m in (model, model.with_joint("shank_r", HingeJoint(axis=(0.0, 0.0, 1.0)))):
        markers = trials[2].markers.copy()
        markers[5:9, 4] = np.nan
        q0, w, _ = gom.start(m, markers, GomOptions())
        problem = gom.Problem(m)
        H1, g1, c1 = problem.normal_equations(q0, markers, w)
        H2, g2, c2 = problem.normal_equations_dense(q0, markers, w)
        np.testing.assert_allclose(H1, H2, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(g1, g2, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(c1, c2, rtol=1e-12)


def test_gom_on_many_trials_equals_gom_one_at_a_time(model, trials):
    """Batching trials (one SOM pass, one solve) changes nothing but rounding."""
    many = gom.reconstruct_many(model, [t.markers for t in trials[:5]])
    for t, b in zip(trials[:5], many, strict=True):
        a = gom.reconstruct(model, t.markers)
        assert np.max(np.abs(a.poses.R - b.poses.R)) < 1e-12
        np.testing.assert_allclose(a.extra["weights"], b.extra["weights"], rtol=1e-13)
        assert np.array_equal(a.iterations, b.iterations)


@pytest.mark.parametrize("workers, block", [(1, 100), (2, 100), (2, 333), (3, 10_000)])
def test_parallel_gom_is_gom_whatever_the_workers_and_blocks(model, trials, workers, block):
    """The threaded blocks solve every frame as one batch does: the same bytes, gaps and flags included."""
    markers = np.concatenate([t.markers for t in trials[:8]])
    markers[50:60, 3] = np.nan
    one = gom.reconstruct(model, markers)
    par = gom.reconstruct_parallel(model, markers, workers=workers, block_frames=block)
    for name in ("converged", "iterations", "cost", "initial_cost"):
        np.testing.assert_array_equal(getattr(par, name), getattr(one, name))
    np.testing.assert_array_equal(par.poses.R, one.poses.R)
    np.testing.assert_array_equal(par.poses.p, one.poses.p)
