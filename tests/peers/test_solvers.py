"""The peers (OpenSim IK, biorbd): generated models, and their agreement with GOM.

These need the peers extra (installed by `make env`); without it they skip
and say so.
"""

from __future__ import annotations

import locale

import numpy as np
import pytest

from bonepose.methods import reconstruct
from bonepose.model import Coordinates
from bonepose.peers import models
from conftest import random_rotations


def _random_coordinates(model, rng, n=5) -> Coordinates:
    # keep every Euler Y angle away from ±90°, where XYZ angles are singular
    rot = random_rotations(rng, n * model.n_segments).reshape(n, model.n_segments, 3, 3)
    e = models.euler_xyz(rot)
    e[..., 1] = np.clip(e[..., 1], -1.2, 1.2)
    return Coordinates(root_position=rng.uniform(-1.0, 1.0, (n, 3)), rotations=models.matrix_xyz(e))


def test_peer_coordinate_layouts_round_trip(model, rng):
    q = _random_coordinates(model, rng)
    for layout in ("opensim", "biorbd"):
        back = models.from_vector(model, models.to_vector(model, q, layout), layout)
        assert np.max(np.abs(back.rotations - q.rotations)) < 1e-12
        assert np.array_equal(back.root_position, q.root_position)


def test_opensim_model_has_our_forward_kinematics(model, rng, tmp_path):
    osim = pytest.importorskip("opensim", reason="the peers extra is not installed")
    path = tmp_path / "model.osim"
    models.write_osim(model, path)
    om = osim.Model(str(path))  # from the file, as a user would
    state = om.initSystem()
    q = _random_coordinates(model, rng)
    v = models.to_vector(model, q, "opensim")
    poses = model.forward(q)
    x = model.markers(poses)
    cs = om.getCoordinateSet()
    assert [cs.get(i).getName() for i in range(cs.getSize())] == models.opensim_coordinate_names(model)
    for k in range(len(v)):
        for i in range(cs.getSize()):
            cs.get(i).setValue(state, float(v[k, i]), False)
        om.realizePosition(state)
        for j, label in enumerate(model.marker_labels):
            loc = om.getMarkerSet().get(label).getLocationInGround(state)
            assert np.max(np.abs([loc.get(a) - x[k, j, a] for a in range(3)])) < 1e-9
        for s, seg in enumerate(model.segments):
            T = om.getBodySet().get(seg.name).getTransformInGround(state)
            R = np.array([[T.R().get(a, b) for b in range(3)] for a in range(3)])
            p = np.array([T.p().get(a) for a in range(3)])
            assert np.max(np.abs(R - poses.R[k, s])) < 1e-9
            assert np.max(np.abs(p - poses.p[k, s])) < 1e-9


def test_biorbd_model_has_our_forward_kinematics(model, rng, tmp_path):
    biorbd = pytest.importorskip("biorbd", reason="the peers extra is not installed")
    path = tmp_path / "model.bioMod"
    models.write_biomod(model, path)
    saved = locale.setlocale(locale.LC_ALL)
    try:
        bm = biorbd.Model(str(path))
    finally:  # biorbd's reader sets the process's locale to "C": the later tests' text would decode as ASCII
        locale.setlocale(locale.LC_ALL, saved)
    assert [bm.markerNames()[i].to_string() for i in range(bm.nbMarkers())] == list(model.marker_labels)
    q = _random_coordinates(model, rng)
    v = models.to_vector(model, q, "biorbd")
    poses = model.forward(q)
    x = model.markers(poses)
    for k in range(len(v)):
        xb = np.array([m.to_array() for m in bm.markers(v[k])])
        assert np.max(np.abs(xb - x[k])) < 1e-9
        jcs = bm.allGlobalJCS(v[k])
        for s in range(model.n_segments):
            T = jcs[s].to_array()
            assert np.max(np.abs(T[:3, :3] - poses.R[k, s])) < 1e-9
            assert np.max(np.abs(T[:3, 3] - poses.p[k, s])) < 1e-9


def test_a_hinge_model_is_refused_by_name(model):
    from bonepose.exceptions import InputError
    from bonepose.model import HingeJoint

    hinge = model.with_joint("shank_r", HingeJoint())
    with pytest.raises(InputError, match="knee_r.*hinge"):
        models.check_supported(hinge)


@pytest.mark.parametrize("peer", ["opensim_ik", "opensim_ik_w", "biorbd_lsq", "biorbd_ekf"])
def test_peers_recover_a_noise_free_trial(peer, model, truth):
    pytest.importorskip(
        "opensim" if peer.startswith("opensim") else "biorbd", reason="the peers extra is not installed"
    )
    from bonepose.peers import reconstruct_peer

    x = model.markers(truth.poses)
    before = locale.setlocale(locale.LC_ALL)
    rec = reconstruct_peer(peer, model, x, truth.time_s)
    assert locale.setlocale(locale.LC_ALL) == before  # biorbd's reader sets the "C" locale; the peer restores it
    # a filter lags; OpenSim stops at its default accuracy 1e-5, biorbd at xtol 1e-6
    tol = {"biorbd_ekf": 5e-3, "opensim_ik": 2e-4, "biorbd_lsq": 1e-4}.get(peer, 1e-6)
    assert np.nanmax(np.abs(rec.poses.p - truth.poses.p)) < tol
    assert rec.valid.all()


def test_opensim_with_gom_weights_minimises_gom_objective(model, trials):
    """opensim_ik_w and GOM minimise the same objective, so they agree in angle and cost."""
    pytest.importorskip("opensim", reason="the peers extra is not installed")
    from bonepose.angles import joint_angles
    from bonepose.peers import reconstruct_peer

    for trial in trials[:3]:
        markers = trial.markers
        t = np.arange(len(markers)) / 50.0
        g = reconstruct("gom", model, markers)
        o = reconstruct_peer("opensim_ik_w", model, markers, t)
        ag, ao = joint_angles(model, g.poses), joint_angles(model, o.poses)
        for j in ag:
            assert np.max(np.abs(np.degrees(ag[j] - ao[j]))) < 0.5
        # GOM is never worse on its own objective, beyond the peer's accuracy
        assert np.all(g.cost <= o.cost * (1 + 1e-6))


@pytest.mark.slow
def test_workflow_with_peers(tmp_path):
    """The peers in the DAG on the small config's 4 trials: they join the tables and figures, and
    opensim_ik_w (GOM's objective, by OpenSim) agrees with GOM to 0.05° mean and 0.5° max."""
    pytest.importorskip("opensim", reason="the peers extra is not installed")
    pytest.importorskip("biorbd", reason="the peers extra is not installed")
    from bonepose.io.tables import read_table
    from helpers import scratch_copy, snakemake, write_config

    d = scratch_copy(tmp_path / "w")

    def edit(c):
        c["realdata"]["enabled"] = False
        c["beyond"]["enabled"] = False

    cfg = write_config(
        d, edit, trials=4, peers=["opensim_ik", "opensim_ik_w", "biorbd_lsq", "biorbd_ekf"], speed_repeats=1
    )
    r = snakemake(
        d,
        "results/tables/peer_agreement.csv",
        "results/tables/speed.csv",
        "results/figures/fig2_angle_errors.png",
        timeout=900,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert (d / "results" / "peers" / "model.osim").is_file() and (d / "results" / "peers" / "model.bioMod").is_file()
    ag = read_table(d / "results" / "tables" / "peer_agreement.csv")
    w = [i for i, m in enumerate(ag["method"]) if m == "opensim_ik_w"]
    assert len(w) == 6
    assert max(float(ag["mean_abs_diff_deg"][i]) for i in w) < 0.05
    assert max(float(ag["max_abs_diff_deg"][i]) for i in w) < 0.5
    assert int(ag["frames_cost_lower"][w[0]]) == 0  # OpenSim never beats GOM on GOM's objective
    errs = read_table(d / "results" / "tables" / "joint_angle_errors.csv")
    assert set(cfg["peers"]) <= set(errs["method"])
    speed = read_table(d / "results" / "tables" / "speed.csv")
    assert set(speed["method"]) == set(cfg["methods"]) | set(cfg["peers"])
    assert all(float(v) > 0 for v in speed["frames_per_s"])


def test_peer_costs_use_the_configured_gom_weights(model, trials):
    """A peer's cost is Eq. (3) with the weights of the GOM options it is given (per_frame here), so that
    peer_agreement.csv holds the peers to GOM's own objective, whatever the config's weighting."""
    pytest.importorskip("biorbd", reason="the peers extra is not installed")
    from bonepose.methods import gom
    from bonepose.peers import reconstruct_peer

    m = trials[0].markers[:10]
    t = np.arange(len(m)) / 50.0
    per_frame = gom.GomOptions(weighting="per_frame")
    rec = reconstruct_peer("biorbd_lsq", model, m, t, per_frame)
    _, w, _ = gom.start(model, m, per_frame)
    q = model.coordinates(rec.poses, project=False)
    np.testing.assert_allclose(rec.cost, gom.Problem(model).objective(q, m, w), rtol=1e-12)
    np.testing.assert_allclose(rec.extra["weights"], w)
    _, w_mean, _ = gom.start(model, m, gom.GomOptions())
    assert not np.allclose(w, w_mean)  # the two weightings differ here, so the test can tell them apart
