"""On the 20 default trials, the ordering of the methods matches Lu & O'Connor (1999).

Each claim here holds at any draw of the trials (any ``seed``), except one:
DM's rotation error exceeds SOM's by less than either's spread across seeds
(hip 6.59 vs 6.23 deg, SD 0.47 and 0.44 over 20 seeds), and at seed 55 SOM's
is the larger. That ordering is tested on the mean over ten fixed seeds,
what the paper's claim is about, and the seed study reports it per seed.
"""

import numpy as np
import pytest

from bonepose.experiment.metrics import ensemble, summarise
from bonepose.experiment.tables import PAPER_METHODS as METHODS  # the paper's orderings are among its own methods
from bonepose.methods import reconstruct


@pytest.fixture(scope="module")
def results(model, truth, trials):
    out = {}
    for m in METHODS:
        out[m] = [summarise(model, reconstruct(m, model, t.markers).poses, truth.poses) for t in trials]
    return out


def _angle(results, method, joint, comp):
    k = ("flexion", "adduction", "rotation").index(comp)
    return ensemble(np.array([s["angle_mean_abs"][joint][k] for s in results[method]]))[0]


@pytest.mark.parametrize("joint", ["hip_r", "knee_r"])
@pytest.mark.parametrize("comp", ["adduction", "rotation"])
def test_gom_smallest_dm_largest_in_frontal_and_transverse_planes(results, joint, comp):
    err = {m: _angle(results, m, joint, comp) for m in METHODS}
    assert min(err, key=err.get) == "gom", err
    if comp == "adduction":
        assert max(err, key=err.get) == "dm", err


@pytest.mark.parametrize("joint", ["hip", "knee"])
def test_dm_has_the_largest_rotation_error_on_the_mean_over_seeds(model, truth, sim, cfg, joint):
    from bonepose.methods.gom import GomOptions
    from bonepose.studies.seeds import seed_cells, seed_study

    c = seed_cells(seed_study(model, truth, sim, range(1, 11), METHODS, GomOptions(**cfg["gom"])))
    err = {
        m: v
        for t, m, j, side, comp, v in zip(
            c["table"], c["method"], c["joint"], c["side"], c["component"], c["mean"], strict=True
        )
        if t == "joint_angle_errors" and j == joint and side == "right" and comp == "rotation"
    }
    assert max(err, key=err.get) == "dm", err


def test_dislocations(results):
    for joint in ("hip_r", "knee_r"):
        d = {m: ensemble(np.array([s["dislocation_mean"][joint] for s in results[m]]))[0] for m in METHODS}
        assert d["dm"] > d["som"] > 0.005, d
        assert d["ta"] < 1e-9 and d["ba"] < 1e-9 and d["gom"] < 1e-9, d


def test_gom_hip_centre_beats_som_and_ta(results):
    h = {m: ensemble(np.array([s["joint_centre_error_mean"]["HJC_r"] for s in results[m]]))[0] for m in METHODS}
    assert h["gom"] < h["som"] and h["gom"] < h["ta"], h
    assert h["dm"] == max(h.values()), h  # the paper: DM's hip centre is worst
