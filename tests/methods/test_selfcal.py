"""Self-calibrated GOM (gom_sc) and the recalibration it rests on: exact identities, derivatives, recovery."""

import numpy as np
import pytest

from bonepose.calibration.hip_centre import HipCentre
from bonepose.calibration.static import calibrate, recalibrate
from bonepose.experiment.metrics import dislocation
from bonepose.io.markermap import load_markermap
from bonepose.io.trc import read_trc
from bonepose.methods import gom, reconstruct, selfcal
from helpers import ROOT

STATIC = ROOT / "resources/opensim_subject01/subject01_static.trc"
GAIT2354 = ROOT / "src/bonepose/data/markermaps/opensim_gait2354.yaml"


def _pelvis_frame(model):
    f = model.meta["static_frames"]["pelvis"]
    return np.array(f["R"]), np.array(f["origin_m"])


def _same(a, b, tol=1e-12):
    for sa, sb in zip(a.segments, b.segments, strict=True):
        assert np.abs(sa.marker_local - sb.marker_local).max() <= tol
        assert np.abs(sa.joint_centre - sb.joint_centre).max() <= tol
        if sa.joint.kind == "hinge":
            assert np.abs(np.array(sa.joint.offset) - np.array(sb.joint.offset)).max() <= tol
    for k in a.points:
        assert np.abs(a.points[k][1] - b.points[k][1]).max() <= tol


@pytest.mark.parametrize("feet", [None, "ball", "hinge"])
def test_recalibrate_without_a_move_is_the_model_and_with_one_is_calibrate_with_that_centre(feet):
    static, mmap = read_trc(STATIC), load_markermap(GAIT2354)
    model = calibrate(static, mmap, ("right", "left"), feet=feet, hip=HipCentre("harrington"))
    _same(recalibrate(model, {}), model, 1e-15)
    R, o = _pelvis_frame(model)
    given = {
        s: tuple(
            np.array(model.meta["hip_joint_centres_m"][s])
            + np.array([0.02, -0.01, 0.015 * (1 if s == "right" else -1)])
        )
        for s in ("right", "left")
    }
    direct = calibrate(static, mmap, ("right", "left"), feet=feet, hip=HipCentre("given", given))
    moved = recalibrate(model, {"HJC_r": R @ given["right"] + o, "HJC_l": R @ given["left"] + o})
    _same(moved, direct)
    for side in ("right", "left"):
        assert moved.meta["static_check"]["angles_deg"][side] == pytest.approx(
            direct.meta["static_check"]["angles_deg"][side], abs=1e-9
        )
    assert moved.meta["static_check"]["warnings"] == direct.meta["static_check"]["warnings"]
    with pytest.raises(ValueError, match="unknown centres"):
        recalibrate(model, {"HJC_x": o})


def test_the_reduced_gradient_and_hessian_are_those_of_the_objective(model, trials):
    """Σ J_θᵀWr is half the derivative of Σ_frames min_ξ f(ξ; θ) (the envelope theorem), checked by central differences."""
    mk = trials[0].markers
    blocks = selfcal.unknowns(model, selfcal.CentrePrior(joints=("hip", "knee")))
    opts = gom.GomOptions(xtol=1e-14)
    q0, w, _ = gom.start(model, mk, opts)
    wm = np.where(np.all(np.isfinite(mk), axis=-1), w, 0.0)
    frames = np.arange(mk.shape[0])

    def total(theta):
        m = selfcal.shifted(model, blocks, theta)
        q, info = gom.solve(gom.Problem(m), mk, q0, w, opts)
        return float(np.sum(info["cost"])), q

    theta = np.array([0.004, -0.003, 0.002, 0.005])
    _, q = total(theta)
    g, H = selfcal.reduced(selfcal.shifted(model, blocks, theta), blocks, q, mk, wm, frames)
    h = 1e-5
    for k in range(theta.size):
        e = np.zeros_like(theta)
        e[k] = h
        fd = (total(theta + e)[0] - total(theta - e)[0]) / (2 * h)
        assert 2 * g[k] == pytest.approx(fd, rel=1e-4, abs=1e-10)
    assert np.all(np.linalg.eigvalsh(H) > 0)


def test_without_artefact_gom_sc_finds_a_displaced_hip_centre(model, truth):
    """The truth's markers, a model whose hip centre is 2 cm off along one pelvis axis: gom_sc moves it back.

    The data weigh as if the markers had the 1 mm noise floor, against the
    prior's few mm, so the recovery is partial: most of the way in the
    sagittal plane, where gait moves the hip, and less medio-laterally.
    """
    R, o = _pelvis_frame(model)
    hjc = np.array(model.meta["static_frames"]["thigh_r"]["origin_m"])
    for axis in range(3):
        d = np.zeros(3)
        d[axis] = 0.02
        off = recalibrate(model, {"HJC_r": hjc + R @ d})
        rec, est = selfcal.self_calibrate(off, truth.markers)
        assert est.settled
        back = -est.shift_m[axis] / 0.02  # the share of the displacement undone
        assert back > (0.7 if axis < 2 else 0.3), (axis, est.shift_m)
        assert np.linalg.norm(est.centres_m["HJC_r"] - hjc) < 0.02 * (1.0 - 0.8 * back) + 0.003
        # the final solve on the rebuilt model is GOM's optimum of the estimate (ball joints: the frames are a gauge)
        assert rec.model is not None and rec.model.meta["self_calibration"]["settled"]
        for dd in dislocation(rec.model, rec.poses).values():
            assert dd.max() <= 1e-9


def test_gom_sc_is_a_method_that_carries_its_model_and_flags_unsettled_trials(model, trials, monkeypatch):
    rec = reconstruct("gom_sc", model, trials[0].markers)
    assert rec.method == "gom_sc" and rec.model is not None and rec.extra["centres_settled"].all()
    assert rec.converged.all()
    monkeypatch.setattr(selfcal, "OUTER_ITERATIONS", 1)
    monkeypatch.setattr(selfcal, "STEP_TOL_M", 0.0)
    rec = reconstruct("gom_sc", model, trials[0].markers)
    assert not rec.extra["centres_settled"].any() and not rec.converged.any()


def test_gom_sc_refuses_a_model_without_static_frames_or_with_a_hinge(model):
    from bonepose.methods.hinge import hinge_model
    from bonepose.model import Model

    bare = Model(
        segments=model.segments, points=model.points, meta={k: v for k, v in model.meta.items() if k != "static_frames"}
    )
    with pytest.raises(ValueError, match="static frames"):
        selfcal.unknowns(bare, selfcal.CentrePrior())
    with pytest.raises(ValueError, match="ball joints"):
        selfcal.unknowns(hinge_model(model), selfcal.CentrePrior(joints=("hip", "knee")))


def test_the_cli_runs_gom_sc_and_writes_its_own_model_and_estimate(tmp_path):
    import json

    from bonepose.model import Model
    from helpers import WALK, run_cli

    args = (
        "reconstruct",
        "--static",
        str(STATIC),
        "--trial",
        str(WALK),
        "--markers",
        str(GAIT2354),
        "--method",
        "gom_sc",
    )
    r = run_cli(*args, "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    sc = s["joint_centres"]["self_calibration"]
    assert sc["settled"] and set(sc["shift_mm"]) == {f"HJC_{x}.{a}" for x in "rl" for a in "xyz"}
    model = Model.load(tmp_path / "out" / "model.json")
    assert (
        model.meta["self_calibration"] == sc
        and s["joint_centres"]["hip_centres_pelvis_m"] == model.meta["hip_joint_centres_m"]
    )
    r = run_cli(*args, "--gom-sc-centres", "hip,knee", "--out", str(tmp_path / "knee"))
    assert r.returncode == 0, r.stderr
    assert (
        "KJC_r.axis"
        in json.loads((tmp_path / "knee" / "summary.json").read_text())["joint_centres"]["self_calibration"]["shift_mm"]
    )
    for extra, message in (
        (("--gom-sc-centres", "hip,elbow"), "expected a comma-separated list"),
        (("--method", "gom", "--gom-sc-centres", "hip"), "used only with --method gom_sc"),
    ):
        cmd = [a for a in args if a not in ("--method", "gom_sc")] if "--method" in extra else list(args)
        r = run_cli(*cmd, *extra, "--out", str(tmp_path / "bad"))
        assert r.returncode in (1, 2) and r.stderr.count("\n") == 1 and message in r.stderr, r.stderr
        assert not (tmp_path / "bad").exists()
