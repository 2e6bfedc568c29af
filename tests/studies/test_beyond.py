"""Beyond the paper: the artefact models, the smoother's rule, IRLS, and the statistics."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from bonepose.experiment.simulation import simulate_trial
from bonepose.experiment.stats import bootstrap_ci, holm, paired_tests


@pytest.mark.parametrize("kind", ["sinusoid", "joint_driven", "rigid_cluster"])
def test_artefact_models_keep_the_amplitude_budget_and_the_seed(kind, model, truth, sim):
    c = replace(sim, artefact=sim.artefact.with_model(kind))
    a = simulate_trial(model, truth, c, 3)
    b = simulate_trial(model, truth, c, 3)
    assert np.array_equal(a.markers, b.markers)  # the same seed, byte for byte
    d = np.abs(a.markers - truth.markers)
    lim = c.artefact.amplitude_max_m
    for i, s in enumerate(model.segments):
        peak = d[:, model.marker_segment == i].max()
        # the same order as the sinusoid's limit: above a tenth of it, below twice it
        assert 0.1 * lim[s.kind] < peak < 2.0 * lim[s.kind], (kind, s.name, peak)


def test_rigid_cluster_part_is_invisible_to_som(model, truth, sim):
    """With rigid_fraction 1 every cluster keeps its shape: SOM's residuals stay zero."""
    from bonepose.methods.som import segment_fits

    c = replace(sim, artefact=sim.artefact.with_model("rigid_cluster", 1.0))
    t = simulate_trial(model, truth, c, 0)
    _, e = segment_fits(model, t.markers)
    assert np.abs(t.markers - truth.markers).max() > 5e-3
    assert e.max() < 1e-20


def test_joint_driven_artefact_is_linear_in_the_angles(model, truth, sim):
    c = replace(sim, artefact=sim.artefact.with_model("joint_driven"))
    art = simulate_trial(model, truth, c, 1).artefact
    d = art.displacement(truth.time_s).reshape(len(truth.time_s), -1)
    X = np.column_stack([art.angles, np.ones(len(art.angles))])
    coef, *_ = np.linalg.lstsq(X, d, rcond=None)
    assert np.abs(X @ coef - d).max() < 1e-12


def test_regularised_step_limits(model, trials):
    """λ = 0 leaves GOM's solution; a huge λ makes the coordinates linear in time; noise-free data are left alone."""
    from bonepose.methods import gom, smoother

    m = trials[2].markers
    rec = gom.reconstruct(model, m)
    q = model.coordinates(rec.poses, project=False)
    H, _, cost = gom.Problem(model).normal_equations(q, m, rec.extra["weights"])
    z, J = smoother.chart(model, q), smoother.chart_jacobian(model, q)
    winv = np.ones(z.shape[1])
    assert np.abs(smoother.regularised_step(H, J, z, winv, 0.0)).max() < 1e-12
    d = smoother.regularised_step(H, J, z, winv, 1e12)
    lin = z + np.einsum("tdp,tp->td", J, d)
    assert np.abs(np.diff(lin, 2, axis=0)).max() < 1e-6 * np.abs(np.diff(z, 2, axis=0)).max()
    lam, d0 = smoother.discrepancy(H / 1e-30, J, z, winv, z.size)
    assert np.abs(d0).max() < 1e-12  # a noise-free fit leaves no budget to move


def test_chart_jacobian_matches_finite_differences(model, trials):
    from bonepose.methods import gom, smoother

    rec = gom.reconstruct(model, trials[0].markers[:3])
    q = model.coordinates(rec.poses, project=False)
    problem = gom.Problem(model)
    J = smoother.chart_jacobian(model, q)
    h = 1e-7
    for k in range(J.shape[2]):
        e = np.zeros((3, J.shape[2]))
        e[:, k] = h
        fd = (smoother.chart(model, problem.retract(q, e)) - smoother.chart(model, problem.retract(q, -e))) / (2 * h)
        np.testing.assert_allclose(J[:, :, k], fd, atol=1e-6)


def test_bootstrap_ci_brackets_the_mean_and_is_seeded():
    v = np.arange(20.0)
    a = bootstrap_ci(v, np.random.default_rng(1))
    b = bootstrap_ci(v, np.random.default_rng(1))
    assert a == b and a[0] < v.mean() < a[1]


def test_holm_matches_its_definition():
    p = np.array([0.01, 0.04, 0.03, np.nan, 0.2])
    adj = holm(p)
    assert np.allclose(adj[[0, 2, 1, 4]], [0.04, 0.09, 0.09, 0.2])
    assert np.isnan(adj[3])


def test_paired_tests_find_a_real_difference_and_not_a_null_one(rng):
    ref = rng.uniform(1, 2, 20)
    vals = {
        "gom": {("m", "hip", "right", "x"): ref},
        "worse": {("m", "hip", "right", "x"): ref + 0.5 + 0.01 * rng.standard_normal(20)},
        "same": {("m", "hip", "right", "x"): ref.copy()},
    }
    t = paired_tests(vals)
    p = dict(zip(t["method"], t["p_holm"], strict=True))
    assert p["worse"] < 1e-4 and p["same"] == 1.0


def test_irls_in_a_batch_equals_irls_alone(model, trials):
    from bonepose.methods.irls import irls_many, reconstruct_irls

    batch = irls_many(model, [t.markers for t in trials[:3]])
    for t, b in zip(trials[:3], batch, strict=True):
        a = reconstruct_irls(model, t.markers)
        assert np.max(np.abs(a.poses.R - b.poses.R)) < 1e-12
        assert a.extra["irls_rounds"][0] == b.extra["irls_rounds"][0]
    assert all(b.converged.all() for b in batch)


def test_smoother_in_a_batch_equals_smoother_alone(model, trials):
    from bonepose.methods.smoother import reconstruct_smoothed, smoothed_many

    batch = smoothed_many(model, [t.markers for t in trials[:3]])
    for t, b in zip(trials[:3], batch, strict=True):
        a = reconstruct_smoothed(model, t.markers)
        assert np.max(np.abs(a.poses.R - b.poses.R)) < 1e-9
