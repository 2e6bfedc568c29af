"""The fidelity stage: the default reading is the reproduction (its first 20 trials give the paper comparison's
dislocations), each factor does what the module says, and DM's triplet enumeration contains DM's own frame."""

import numpy as np
import pytest

from bonepose.experiment.artefacts import amplitude_limits, trial_generators
from bonepose.io.tables import read_table
from bonepose.studies.fidelity import (
    Reading,
    artefact,
    augmented,
    closest,
    dm_triplets,
    fidelity_table,
    grid,
    score_reading,
)
from helpers import ROOT


def _limits(cfg):
    return dict(cfg["artefact"]["amplitude_max_m"])


@pytest.fixture(scope="module")
def default_scores(model, truth, cfg):
    return score_reading(
        model,
        truth.poses,
        truth.time_s,
        truth.gait_frequency_hz,
        _limits(cfg),
        Reading(),
        trial_generators(int(cfg["seed"]), 20),
    )


def test_the_default_reading_is_the_reproduction(default_scores):
    """Its 20 trials give the paper comparison's DM and SOM dislocations, to the last digits."""
    base = read_table(ROOT / "tests" / "baselines" / "tables" / "paper_comparison.csv")
    want = {
        (m, j): v
        for q, m, j, v in zip(base["quantity"], base["method"], base["joint"], base["ours"], strict=True)
        if q == "dislocation"
    }
    for (m, j), v in default_scores.items():
        assert 100.0 * v[:, 0].mean() == pytest.approx(want[(m, j)], rel=1e-12), (m, j)
        assert np.all(v[:, 1] >= v[:, 0])  # an RMS over time is at least the mean


def test_augmented_markers_sit_on_the_segment_surface_and_spread_scales_the_cluster(model):
    same = augmented(model, 4, 1.0)
    for a, b in zip(model.segments, same.segments, strict=True):
        np.testing.assert_allclose(a.marker_local, b.marker_local, atol=1e-15)
    aug = augmented(model, 12, 1.0)
    for seg, base in zip(aug.segments, model.segments, strict=True):
        if seg.kind not in ("thigh", "shank"):
            assert seg.markers == base.markers
            continue
        assert len(seg.markers) == 12 and seg.markers[:4] == base.markers
        distal = next((s.joint_centre for s in model.segments if s.parent == seg.name), None)
        distal = distal if distal is not None else model.points[f"AJC{seg.name[-2:]}"][1]
        u = distal / np.linalg.norm(distal)
        new = seg.marker_local[4:]
        along = new @ u / np.linalg.norm(distal)
        assert np.all((along > 0.249) & (along < 0.751))
        radial = np.linalg.norm(new - np.outer(new @ u, u), axis=1)
        own = np.linalg.norm(base.marker_local - np.outer(base.marker_local @ u, u), axis=1).mean()
        np.testing.assert_allclose(radial, own, rtol=1e-9)
        lateral = 1.0 if seg.side == "right" else -1.0
        assert np.all(new[:, 2] * lateral > -0.5 * own)  # anterior to posterolateral: never deep on the medial side
    wide = augmented(model, 4, 2.0)
    for a, b in zip(model.segments, wide.segments, strict=True):
        if a.kind in ("thigh", "shank"):
            c = a.marker_local.mean(axis=0)
            np.testing.assert_allclose(b.marker_local - c, 2.0 * (a.marker_local - c), atol=1e-14)


def test_each_artefact_reading_draws_what_it_says(model, cfg):
    lim = amplitude_limits(model, _limits(cfg))
    t = np.linspace(0.0, 1.0, 51)
    w = 3 * 2 * np.pi
    per_marker = artefact(np.random.default_rng(1), lim, w, Reading(draw="marker"), t)
    np.testing.assert_array_equal(per_marker[..., 0], per_marker[..., 2])
    direction = artefact(np.random.default_rng(1), lim, w, Reading(draw="direction"), t)
    unit = direction / np.linalg.norm(direction, axis=-1, keepdims=True)
    np.testing.assert_allclose(np.abs(np.einsum("nmc,mc->nm", unit, unit[0])), 1.0, atol=1e-9)  # one line per marker
    assert np.all(np.linalg.norm(direction, axis=-1) <= lim + 1e-12)
    p2p = artefact(np.random.default_rng(1), lim, w, Reading(amplitude="peak_to_peak"), t)
    peak = artefact(np.random.default_rng(1), lim, w, Reading(), t)
    np.testing.assert_allclose(p2p, peak / 2, atol=1e-15)
    slow = artefact(np.random.default_rng(1), lim, w, Reading(omega="ordinary"), t)
    np.testing.assert_allclose(slow, artefact(np.random.default_rng(1), lim, w, Reading(), t / (2 * np.pi)), atol=1e-14)


def test_dm_triplets_hold_dms_own_frame(model, truth, cfg, default_scores):
    t = dm_triplets(
        model,
        truth.poses,
        truth.time_s,
        truth.gait_frequency_hz,
        _limits(cfg),
        Reading(),
        trial_generators(int(cfg["seed"]), 20),
    )
    assert t["joint"].count("hip") == 6 * 24 and t["joint"].count("knee") == 24 * 24
    first = {s.name: " ".join(s.markers[:3]) for s in model.segments}
    for joint, parent, child in (("hip", "pelvis", "thigh_r"), ("knee", "thigh_r", "shank_r")):
        k = next(
            k
            for k in range(len(t["joint"]))
            if t["joint"][k] == joint
            and t["proximal_triplet"][k] == first[parent]
            and t["distal_triplet"][k] == first[child]
        )
        assert t["dislocation_cm"][k] == pytest.approx(100.0 * default_scores[("dm", joint)][:, 0].mean(), rel=1e-9)


def test_the_table_and_the_closest_reading():
    readings = grid((4, 8), (1.0,))
    assert readings[0] == Reading() and len(readings) == 3 * 2 * 2 * 2 and len(set(readings)) == len(readings)
    fake = {("dm", "hip"): 3.88, ("dm", "knee"): 3.24, ("som", "hip"): 1.33, ("som", "knee"): 0.69}
    results = [
        (r, {k: np.full((30, 2), v / 100 * (1 + 0.1 * i)) for k, v in fake.items()}) for i, r in enumerate(readings[:3])
    ]
    table = fidelity_table(results, sample=20)
    assert len(table["reading"]) == 6 and table["dislocation"][:2] == ["mean", "rms"]
    assert closest(table) == 0 and table["max_abs_vs_paper"][0] == pytest.approx(0.0, abs=1e-12)
    assert table["max_abs_vs_paper"][2] == pytest.approx(0.1)
