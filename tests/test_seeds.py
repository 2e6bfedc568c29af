"""The solver's claims at 20 seeds, not at one: every draw of the artefact, not only seed 1999's (issue 25).

At each seed, on two trials: GOM converges on every frame and sits on the
optimum (Newton distance |H⁻¹g| < 1e-12) on both backends, which agree; a
batch of trials equals the trials alone; the polished least_squares
reference agrees with GOM; and DM, SOM, TA, BA, gom_ks and gom_hinge flag no
frame. gom_irls is left out of the last claim: at some seeds (1999 among
them) a few of its frames stop at the iteration cap, flagged; why is open.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest

from bonepose.methods import gom, reconstruct
from bonepose.simulation import simulate_trial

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
        a = gom.reconstruct(model, m, gom.GomOptions(backend="numba"))
        c = gom.reconstruct(model, m, gom.GomOptions(backend="numpy"))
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
def test_every_method_but_irls_flags_no_frame_at_every_seed(seed, model, truth, sim):
    m = simulate_trial(model, truth, replace(sim, seed=seed), 0).markers
    for method in ("dm", "som", "ta", "ba", "gom_ks", "gom_hinge"):
        r = reconstruct(method, model, m)
        assert r.valid.all() and r.converged.all(), (seed, method)
