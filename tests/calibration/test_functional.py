"""SCoRE and SARA on motions whose centre and axis are known, and the functional calibration on subject01."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bonepose.calibration.functional import sara, score
from bonepose.calibration.hip_centre import HipCentre
from bonepose.exceptions import InputError
from bonepose.io.inputs import read_trial
from bonepose.io.markermap import load_markermap
from bonepose.lab.calibrate import calibrate_functional
from helpers import MAPS, STATIC, WALK

C_PARENT = np.array([-0.07, -0.09, 0.08])  # the joint in the parent's frame (m)
C_CHILD = np.array([0.01, 0.02, -0.01])  # and in the child's


def _motion(rng, rotvecs, noise_m=0.0):
    """Parent poses wandering in the lab, and child poses joined to them at the known point, turned by ``rotvecs`` (N, 3)."""
    n = len(rotvecs)
    R_p = Rotation.from_rotvec(0.2 * rng.standard_normal((n, 3))).as_matrix()
    t_p = rng.standard_normal((n, 3)) * 0.1 + [0.0, 1.0, 0.0]
    R_c = R_p @ Rotation.from_rotvec(rotvecs).as_matrix()
    t_c = np.einsum("nij,j->ni", R_p, C_PARENT) + t_p - np.einsum("nij,j->ni", R_c, C_CHILD)
    return R_p, t_p, R_c, t_c + noise_m * rng.standard_normal((n, 3))


def _star_arc(n=200, amplitude_deg=30.0):
    t = np.linspace(0, 4 * np.pi, n)
    a = np.deg2rad(amplitude_deg)
    return np.column_stack([a * np.sin(t), 0.3 * a * np.sin(0.5 * t), a * np.sin(1.5 * t + 0.4)])


def test_score_recovers_a_centre_exactly_and_under_noise(rng):
    f = score(*_motion(rng, _star_arc()))
    np.testing.assert_allclose(f.parent_m, C_PARENT, atol=1e-10)
    np.testing.assert_allclose(f.child_m, C_CHILD, atol=1e-10)
    assert f.residual_m < 1e-10 and f.determined
    g = score(*_motion(rng, _star_arc(), noise_m=0.002))
    assert np.linalg.norm(g.parent_m - C_PARENT) < 0.005 and g.determined
    assert 3e-3 < g.residual_m < 4e-3 and np.all(g.boot_sd_m > 0)  # 2 mm per axis: 2√3 mm per frame


def test_score_calls_a_hinge_motion_undetermined(rng):
    rv = np.zeros((200, 3))
    rv[:, 2] = np.deg2rad(40) * np.sin(np.linspace(0, 4 * np.pi, 200))  # flexion only: the centre slides along the axis
    f = score(*_motion(rng, rv, noise_m=0.002))
    assert not f.determined and f.sensitivity_m > 0.02


def test_sara_finds_the_axis_and_the_point_nearest_the_one_given(rng):
    axis = np.array([0.1, -0.05, 1.0])
    axis /= np.linalg.norm(axis)
    rv = np.deg2rad(60) * np.sin(np.linspace(0, 4 * np.pi, 300))[:, None] * axis
    near = C_PARENT + 0.03 * axis + np.array([0.004, 0.0, 0.0])  # 3 cm along the axis, 4 mm off it
    k = sara(*_motion(rng, rv), near_parent_m=near)
    assert abs(abs(float(k.parent_axis @ axis)) - 1.0) < 1e-10
    # the point of the axis nearest ``near``: the known point slid 3 cm along the axis (plus the off-axis part's projection)
    expect = C_PARENT + float(np.dot(near - C_PARENT, axis)) * axis
    np.testing.assert_allclose(k.parent_m, expect, atol=1e-9)
    assert k.residual_m < 1e-9 and k.axis_ratio > 1e3


def test_too_few_frames_are_refused(rng):
    with pytest.raises(InputError, match="at least 20 frames"):
        score(*_motion(rng, _star_arc(n=10)))


@pytest.fixture(scope="module")
def subject01():
    return read_trial(STATIC), read_trial(WALK), load_markermap(MAPS / "opensim_gait2354.yaml")


def test_walking_alone_does_not_determine_subject01s_hips(subject01):
    """Gait is mostly flexion: SCoRE's centre from it would sit 9 cm lateral; it is refused, or replaced with a warning."""
    st, walk, mm = subject01
    with pytest.raises(InputError, match="does not determine the right hip centre"):
        calibrate_functional(st, mm, ("right", "left"), walk)
    model, fits, warnings = calibrate_functional(st, mm, ("right", "left"), walk, fallback=HipCentre("harrington"))
    assert len(warnings) == 2 and all("Harrington" in w for w in warnings)
    assert fits.hips["right"].sensitivity_m > 0.05 and fits.hips["right"].parent_m[2] > 0.15
    np.testing.assert_allclose(model.meta["hip_joint_centres_m"]["right"], [-0.0576, -0.0896, 0.0939], atol=1e-4)


def test_a_functional_trial_with_hip_motion_in_two_planes_gives_its_centre(subject01):
    """subject01's own clusters moved through a star-arc about a known centre: SCoRE finds it, and calibration uses it."""
    from bonepose.calibration.static import calibrate
    from bonepose.io.trial import MarkerTrial

    st, _, mm = subject01
    truth = HipCentre("given", {"right": (-0.085, -0.105, 0.085), "left": (-0.085, -0.105, -0.085)})
    model = calibrate(st, mm, ("right", "left"), hip=truth)
    from bonepose.model import Coordinates

    n = 240
    arc = _star_arc(n)
    q = Coordinates(
        root_position=np.tile([0.0, 0.9, 0.0], (n, 1)), rotations=np.tile(np.eye(3), (n, model.n_segments, 1, 1))
    )
    for i, seg in enumerate(model.segments):
        if seg.kind == "thigh":
            q.rotations[:, i] = Rotation.from_rotvec(arc * [1, 1, 1 if seg.side == "right" else -1]).as_matrix()
    markers = model.markers(model.forward(q))
    trial = MarkerTrial(list(model.marker_labels), markers, 100.0, np.arange(n) / 100.0, source="star_arc")
    fitted, fits, warnings = calibrate_functional(st, mm, ("right", "left"), trial)
    assert not warnings and fitted.meta["hip_joint_centre"].startswith("SCoRE")
    for side in ("right", "left"):
        np.testing.assert_allclose(fitted.meta["hip_joint_centres_m"][side], truth.given_m[side], atol=1e-6)
        assert fits.hips[side].determined


def _ankle_trial(static, axis_lab, centre_lab, foot_labels, n=200, amplitude_deg=25.0):
    """The static's mean pose held still, the feet turned about ``axis_lab`` through ``centre_lab`` (per side) by a sine."""
    from bonepose.calibration.static import static_positions
    from bonepose.io.trial import MarkerTrial

    labels = list(static.labels)
    pos = static_positions(static, labels)
    theta = np.deg2rad(amplitude_deg) * np.sin(np.linspace(0, 4 * np.pi, n))
    xyz = np.repeat(np.array([[pos[m] for m in labels]]), n, axis=0)
    for side, names in foot_labels.items():
        R = Rotation.from_rotvec(theta[:, None] * axis_lab[side]).as_matrix()
        for m in names:
            k = labels.index(m)
            xyz[:, k] = np.einsum("nij,j->ni", R, pos[m] - centre_lab[side]) + centre_lab[side]
    return MarkerTrial(
        labels=tuple(labels), positions=xyz, rate_hz=100.0, time_s=np.arange(n) / 100.0, source="ankle-flexions"
    )


@pytest.mark.parametrize("feet", ["ball", "hinge"])
def test_a_sara_ankle_from_ankle_flexions_is_the_true_axis_and_subject01s_walk_does_not_determine_it(feet):
    """Feet turned about a known axis: SARA's ankle centre is the malleoli midpoint's projection on it, and a hinge ankle turns about it."""
    from bonepose.calibration.static import calibrate

    static, mmap = read_trial(STATIC), load_markermap(MAPS / "opensim_gait2354.yaml")
    plain = calibrate(static, mmap, ("right", "left"), feet=feet, hip=HipCentre("harrington"))
    axis, centre, feet_markers = {}, {}, {}
    for side, sfx in (("right", "_r"), ("left", "_l")):
        f = plain.meta["static_frames"]
        R_sh = np.array(f[f"shank{sfx}"]["R"])
        ajc = np.array(f[f"foot{sfx}"]["origin_m"])
        a = R_sh @ np.array([0.25, 0.1, 1.0])  # 15 deg from the malleoli's Z, as a talocrural axis is
        axis[side] = a / np.linalg.norm(a)
        centre[side] = ajc + np.array([0.01, 0.004, 0.0])  # the axis passes 1 cm from the malleoli midpoint
        feet_markers[side] = list(plain.segment(f"foot{sfx}").markers)
    moving = _ankle_trial(static, axis, centre, feet_markers)
    model, fits, warnings = calibrate_functional(
        static, mmap, ("right", "left"), moving, hip=HipCentre("harrington"), feet=feet, ankle="sara"
    )
    assert not warnings and model.meta["ankle_axis"] == "functional (SARA)"
    for side, sfx in (("right", "_r"), ("left", "_l")):
        assert fits.ankles[side].determined and fits.ankles[side].residual_m < 1e-9
        ajc_lab = np.array(model.meta["static_frames"][f"foot{sfx}"]["origin_m"])
        mid = np.array(plain.meta["static_frames"][f"foot{sfx}"]["origin_m"])
        expect = centre[side] + float(np.dot(mid - centre[side], axis[side])) * axis[side]
        np.testing.assert_allclose(ajc_lab, expect, atol=1e-9)
        if feet == "hinge":
            R_sh = np.array(model.meta["static_frames"][f"shank{sfx}"]["R"])
            hinge = np.array(model.segment(f"foot{sfx}").joint.axis)
            assert abs(abs(float((R_sh @ hinge) @ axis[side])) - 1.0) < 1e-9
            # moving a centre and rebuilding the frames keeps the hinge about the same axis in the lab
            from bonepose.calibration.static import recalibrate

            moved = recalibrate(
                model,
                {f"KJC{sfx}": np.array(model.meta["static_frames"][f"shank{sfx}"]["origin_m"]) + [0.01, 0.0, 0.0]},
            )
            R2 = np.array(moved.meta["static_frames"][f"shank{sfx}"]["R"])
            assert abs(abs(float((R2 @ np.array(moved.segment(f"foot{sfx}").joint.axis)) @ axis[side])) - 1.0) < 1e-9
            assert not np.allclose(R2, R_sh)
    walk = read_trial(WALK)
    with pytest.raises(InputError, match="does not determine the right ankle's axis"):
        calibrate_functional(
            static, mmap, ("right", "left"), walk, hip=HipCentre("harrington"), feet=feet, ankle="sara"
        )
