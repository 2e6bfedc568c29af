"""The solver's claims at 20 seeds, not at one: every draw of the artefact, not only seed 1999's (issue 25).

At each seed, on two trials: GOM converges on every frame and sits on the
optimum (Newton distance |H⁻¹g| < 1e-12) on the C kernel and numpy, which agree (and C gives Numba's bits); a
batch of trials equals the trials alone, for GOM and gom_irls; the polished
least_squares reference agrees with GOM; every method converges and flags
no frame, gom_irls's weights settle; and, without artefact, every method
recovers a pose drawn from the seed exactly.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest

from bonepose.experiment.simulation import simulate_trial
from bonepose.methods import gom, method_names, native, reconstruct
from bonepose.methods.irls import irls_many, reconstruct_irls

pytestmark = pytest.mark.slow

SEEDS = [1, 2, 3, 5, 8, 13, 21, 34, 55, 89, 144, 233, 377, 610, 987, 1999, 2026, 31337, 424242, 2**31 - 1]


def _certificate(model, poses, markers) -> float:
    q = model.coordinates(poses, project=False)
    _, w, _ = gom.start(model, markers, gom.GomOptions())
    H, g, _ = gom.Problem(model).normal_equations(q, markers, w)
    return float(np.abs(np.linalg.solve(H, g[..., None])[..., 0]).max())


@pytest.mark.parametrize("seed", SEEDS)
def test_gom_claims_hold_at_every_seed(seed, model, truth, sim):
    s = replace(sim, seed=seed)
    trials = [simulate_trial(model, truth, s, k).markers for k in (0, s.trials - 1)]
    many = gom.reconstruct_many(model, trials)
    for m, b in zip(trials, many, strict=True):
        a = gom.reconstruct(model, m, gom.GomOptions(backend="c" if native.available() else "numba"))
        n = gom.reconstruct(model, m, gom.GomOptions(backend="numba"))
        c = gom.reconstruct(model, m, gom.GomOptions(backend="numpy"))
        assert np.array_equal(a.poses.R, n.poses.R) and np.array_equal(a.iterations, n.iterations), (
            seed
        )  # C = Numba, bit for bit
        assert a.converged.all() and c.converged.all(), seed
        assert _certificate(model, a.poses, m) < 1e-12 and _certificate(model, c.poses, m) < 1e-12, seed
        assert np.abs(a.poses.R - c.poses.R).max() < 1e-11  # kernel = numpy
        assert np.abs(a.poses.R - b.poses.R).max() < 1e-12  # batch = alone
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        ref = gom.reconstruct_reference(model, trials[0])
    assert ref.converged.all(), seed
    assert np.abs(ref.poses.R - many[0].poses.R).max() < 1e-10, seed


@pytest.mark.parametrize("seed", SEEDS)
def test_every_method_converges_and_flags_no_frame_at_every_seed(seed, model, truth, sim):
    s = replace(sim, seed=seed)
    trials = [simulate_trial(model, truth, s, k).markers for k in (0, s.trials - 1)]
    for method in method_names():
        r = reconstruct(method, model, trials[0])
        assert r.valid.all() and r.converged.all(), (seed, method)
    many = irls_many(model, trials)
    for m, b in zip(trials, many, strict=True):
        a = reconstruct_irls(model, m)
        assert a.extra["irls_settled"][0] and a.converged.all(), seed
        assert np.abs(a.poses.R - b.poses.R).max() < 1e-12, seed  # batch = alone
        assert a.extra["irls_rounds"][0] == b.extra["irls_rounds"][0], seed


def _drawn_pose(model, truth, seed: int):
    """The true motion moved by the seed: each joint turned by up to 10° about a random axis, the root by up to 10 cm."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    q = model.coordinates(truth.poses)
    n, S = q.rotations.shape[:2]
    turn = Rotation.from_rotvec(
        (rng.standard_normal((n * S, 3)) * np.deg2rad(4.0)).clip(-np.deg2rad(10), np.deg2rad(10))
    ).as_matrix()
    q.rotations = q.rotations @ turn.reshape(n, S, 3, 3)
    for i in range(1, S):  # back onto what each joint admits (a hinge stays a hinge)
        q.rotations[:, i] = model.segments[i].joint.project(q.rotations[:, i])
    q.root_position = q.root_position + rng.uniform(-0.1, 0.1, 3)
    return model.forward(q)


@pytest.mark.parametrize("seed", SEEDS)
def test_zero_artefact_recovery_is_exact_at_every_seed(seed, model, truth):
    from bonepose.methods.hinge import hinge_model

    for method in method_names():
        truth_model = hinge_model(model) if method == "gom_hinge" else model  # a hinge knee recovers a hinge-knee truth
        poses = _drawn_pose(truth_model, truth, seed)
        r = reconstruct(method, model, truth_model.markers(poses))
        assert r.valid.all() and r.converged.all(), (seed, method)
        assert np.abs(r.poses.R - poses.R).max() < 1e-6 and np.abs(r.poses.p - poses.p).max() < 1e-6, (seed, method)
