import numpy as np
import pytest

from bonepose.calibration.static import BELL_HJC, calibrate, static_positions
from bonepose.exceptions import InputError
from bonepose.io import load_markermap, read_trc
from bonepose.io.trial import MarkerTrial
from bonepose.methods.checks import PLANE_SPREAD_M, undetermined_segments
from conftest import RESOURCES
from helpers import MAPS

STATIC = RESOURCES / "opensim_subject01" / "subject01_static.trc"
GAIT2354 = MAPS / "opensim_gait2354.yaml"


@pytest.fixture(scope="module")
def static():
    return read_trc(STATIC)


def test_paper_model_shape(model):
    assert model.names == ("pelvis", "thigh_r", "shank_r")
    assert [s.joint.kind for s in model.segments] == ["free", "ball", "ball"]
    assert model.n_dof == 12
    assert "AJC_r" in model.points


def test_bell_hip_centre_and_isb_frames(static):
    from bonepose.calibration.hip_centre import HipCentre

    model = calibrate(static, load_markermap(GAIT2354), ("right", "left"), hip=HipCentre("bell"))
    width = model.meta["inter_asis_width_m"]
    assert 0.2 < width < 0.3
    np.testing.assert_allclose(model.segment("thigh_r").joint_centre, BELL_HJC * width, atol=1e-12)
    np.testing.assert_allclose(model.segment("thigh_l").joint_centre, BELL_HJC * [1, 1, -1] * width, atol=1e-12)
    # ASIS markers lie on the pelvis Z axis, at +-width/2; the sacrum is posterior
    pel = dict(zip(model.segment("pelvis").markers, model.segment("pelvis").marker_local, strict=True))
    np.testing.assert_allclose(pel["R.ASIS"], [0, 0, width / 2], atol=1e-12)
    assert pel["V.Sacral"][0] < -0.1
    # knee centre straight below the hip on the thigh's Y axis, at a plausible length
    for side in "rl":
        kjc = model.segment(f"shank_{side}").joint_centre
        np.testing.assert_allclose(kjc[[0, 2]], 0.0, atol=1e-12)
        assert -0.55 < kjc[1] < -0.35
    # lateral markers are lateral: +Z on the right, -Z on the left
    assert (
        dict(zip(model.segment("thigh_r").markers, model.segment("thigh_r").marker_local, strict=True))[
            "R.Thigh.Upper"
        ][2]
        > 0
    )
    assert (
        dict(zip(model.segment("thigh_l").markers, model.segment("thigh_l").marker_local, strict=True))[
            "L.Thigh.Upper"
        ][2]
        < 0
    )


def test_static_calibration_reproduces_the_static_markers(static):
    """SOM on the static trial itself gives residuals near zero (the subject stood still)."""
    from bonepose.methods import som

    model = calibrate(static, load_markermap(GAIT2354))
    markers = static.select(list(model.marker_labels))
    rec = som.reconstruct(model, markers)
    rms = np.sqrt(rec.extra["som_residual"] / 3).mean(axis=0)
    assert np.all(rms < 0.002), rms


def test_missing_landmark_is_named(static):
    labels = tuple(lab if lab != "R.Knee.Med" else "R.Knee.Gone" for lab in static.labels)
    broken = MarkerTrial(labels, static.positions, static.rate_hz, static.time_s, source="static.trc")
    with pytest.raises(InputError, match=r"static.trc: static-trial marker R.Knee.Med: not in the file"):
        calibrate(broken, load_markermap(GAIT2354))


def test_all_nan_landmark_is_named(static):
    pos = static.positions.copy()
    pos[:, static.labels.index("R.ASIS")] = np.nan
    broken = MarkerTrial(static.labels, pos, static.rate_hz, static.time_s, source="static.trc")
    with pytest.raises(InputError, match=r"marker R.ASIS: missing in every frame"):
        calibrate(broken, load_markermap(GAIT2354))


def test_static_positions_are_the_same_whether_or_not_a_frame_has_a_gap():
    """A static trial where every marker is seen in every frame takes the per-marker rule for all markers at once:
    the same means and the same rejected counts, bit for bit, as the per-marker path, which a gap forces (subject01's
    static, whose head markers have outlying frames)."""
    st = read_trc(RESOURCES / "opensim_subject01" / "subject01_static.trc")
    gap = MarkerTrial(
        labels=st.labels,
        positions=np.concatenate([st.positions, np.full((1, *st.positions.shape[1:]), np.nan)]),
        rate_hz=st.rate_hz,
        time_s=np.append(st.time_s, st.time_s[-1] + 1.0 / st.rate_hz),
    )
    labels = list(st.labels)
    a, b = static_positions(st, labels, ra := {}), static_positions(gap, labels, rb := {})
    for lab in labels:
        np.testing.assert_array_equal(a[lab], b[lab])
    assert ra == rb and sum(ra.values()) > 0


@pytest.mark.parametrize(
    "markermap, sides", [("paper_simulation.yaml", ("right",)), ("opensim_gait2354.yaml", ("right", "left"))]
)
def test_clusters_that_span_a_plane_are_ones_the_rank_test_finds_determined(static, markermap, sides):
    """The calibration's shortcut (every cluster spans a plane: nothing to examine) agrees with the rank of the normal
    equations, on the real clusters and on clusters squashed flat to just over the spread it asks for."""
    import dataclasses

    from bonepose.model import Model

    model = calibrate(static, load_markermap(MAPS / markermap), sides)
    every = np.ones((1, len(model.marker_labels)), dtype=bool)
    assert not undetermined_segments(model, every).any()
    squashed = []
    for seg in model.segments:
        c = seg.marker_local.mean(axis=0)
        u, sv, vt = np.linalg.svd(seg.marker_local - c, full_matrices=False)
        sv = np.array([max(sv[0], 2 * PLANE_SPREAD_M), 1.01 * PLANE_SPREAD_M, 0.0])
        squashed.append(dataclasses.replace(seg, marker_local=c + (u * sv) @ vt))
        assert squashed[-1].cluster_spread()[1] > PLANE_SPREAD_M
    flat = Model(segments=tuple(squashed), points=model.points, meta=model.meta)
    assert not undetermined_segments(flat, every).any()


def test_undetermined_segments_of_many_frames_are_each_frames_own(static, rng):
    """Frames that share a pattern of present markers are examined once: each frame still gets its own pattern's answer."""
    model = calibrate(static, load_markermap(GAIT2354), ("right", "left"))
    present = rng.random((400, len(model.marker_labels))) < 0.7
    present[::3] = True
    together = undetermined_segments(model, present)
    assert together.shape == (400, model.n_segments) and together.any() and not together.all()
    alone = np.concatenate([undetermined_segments(model, present[k : k + 1]) for k in range(0, 400, 7)])
    np.testing.assert_array_equal(together[::7], alone)


def test_a_two_marker_foot_on_a_ball_ankle_is_refused_and_a_hinge_takes_it(tmp_path):
    """Plug-in Gait's feet have two markers (HEE, TOE): on a ball ankle nothing fixes the foot's rotation about their line (its
    inversion was 47–75° off in a quarter of a walk's frames, unflagged), so --feet ball is one line naming the cluster; on a
    hinge the ankle's axis fixes it, and the run goes on."""
    from helpers import PIG, run_cli

    args = [
        "reconstruct", "--static", str(PIG / "Static_trial.c3d"), "--trial", str(PIG / "Movement_trial.c3d"),
        "--markers", "plugin_gait", "--vsk", str(PIG / "Test.vsk"), "--no-report", "--no-recording",
    ]  # fmt: skip
    r = run_cli(*args, "--feet", "ball", "--out", str(tmp_path / "ball"))
    assert r.returncode == 1 and r.stderr.count("\n") == 1, r.stderr
    assert "right.foot.cluster: has 2 markers (RHEE, RTOE)" in r.stderr and "--feet hinge" in r.stderr
    assert not (tmp_path / "ball").exists()
    r = run_cli(*args, "--feet", "hinge", "--out", str(tmp_path / "hinge"))
    assert r.returncode == 0, r.stderr


def test_the_standing_check_raises_no_alarm_on_the_corpus_statics():
    """The standing ranges against the corpus's Nexus statics (the shipped sample alone without the corpus): no side of any
    static, on any of the three hip rules, is outside them (the earlier ranges alarmed on 3 of 14 sides with Harrington)."""
    from bonepose.calibration.hip_centre import HipCentre
    from bonepose.calibration.static import STANDING_RANGE_DEG, calibrate
    from bonepose.cgm1.conform import plugin_gait_map
    from bonepose.io.c3d import read_c3d_metadata
    from bonepose.io.inputs import read_trial
    from helpers import CORPUS, PIG

    statics = [PIG / "Static_trial.c3d"]
    if CORPUS.is_dir():
        statics += sorted((CORPUS / "nexus_openma").glob("PiG_Calibration*.c3d"))
        statics += sorted((CORPUS / "nexus_biomechzoo").glob("*/Static/*.c3d"))
    alarms, sides = 0, 0
    for st in statics:
        g = read_c3d_metadata(st).groups["PROCESSING"]
        widths = {
            (s, k): g[f"{s[0].upper()}{'Knee' if k == 'thigh' else 'Ankle'}Width"] / 1000
            for s in ("right", "left")
            for k in ("thigh", "shank")
        }
        mmap = plugin_gait_map(st).with_widths(widths)
        for rule in ("harrington", "bell", "hara"):
            check = calibrate(read_trial(st), mmap, ("right", "left"), hip=HipCentre(rule)).meta["static_check"]
            alarms += len(check["warnings"])
            sides += 2
    assert alarms == 0, (alarms, sides)
    assert STANDING_RANGE_DEG == {"knee": (-10.0, 15.0), "hip": (-20.0, 35.0)}
