"""The clinical angles on poses built from known angles: the pelvis's sequence and signs per side, the ankle's JCS, the foot
progression, and cycles, normalisation and the spatio-temporal parameters of a synthetic gait."""

import numpy as np
import pytest

from bonepose.gait.cycles import POINTS, Cycle, cycle_tables, gait_cycles, normalise, spatiotemporal
from bonepose.gait.events import GaitEvent
from bonepose.gait.kinematics import ankle_angles, foot_progression, pelvis_angles, progression_axes
from bonepose.so3 import exp_so3

X, Y, Z = np.eye(3)


def _about(axis, deg):
    return exp_so3(np.radians(deg)[..., None] * axis)


@pytest.mark.parametrize("forward", [X, -X, Z, -Z])
def test_the_pelvis_angles_are_the_rotation_obliquity_tilt_that_built_it(forward):
    """R = P Ry(rot) Rx(obl) Rz(tilt) in the progression frame P, whichever way the walk goes: the right side reads (−tilt, −obl, rot), the left (−tilt, obl, −rot)."""
    rng = np.random.default_rng(1)
    rot, obl, tilt = (rng.uniform(-25, 25, 50) for _ in range(3))
    P = progression_axes(forward)
    R = P @ _about(Y, rot) @ _about(X, obl) @ _about(Z, tilt)
    right, left = pelvis_angles(R, forward, "right"), pelvis_angles(R, forward, "left")
    assert np.allclose(np.degrees(right), np.column_stack([-tilt, -obl, rot]), atol=1e-9)
    assert np.allclose(np.degrees(left), np.column_stack([-tilt, obl, -rot]), atol=1e-9)


def test_the_pelvis_signs_are_a_clinicians():
    """Front down: anterior tilt +; right side up: right obliquity +, left −; right side forward: right rotation +, left −."""
    P = progression_axes(X)
    front_down = P @ _about(Z, np.array([-10.0]))
    assert np.degrees(pelvis_angles(front_down, X, "right"))[0, 0] == pytest.approx(10.0)
    right_up = P @ _about(X, np.array([-5.0]))  # the right (Z) end rises
    assert right_up[0, 1, 2] > 0
    assert np.degrees(pelvis_angles(right_up, X, "right"))[0, 1] == pytest.approx(5.0)
    assert np.degrees(pelvis_angles(right_up, X, "left"))[0, 1] == pytest.approx(-5.0)
    right_forward = P @ _about(Y, np.array([8.0]))
    assert right_forward[0, 0, 2] > 0  # the right end moved along +X, forward
    assert np.degrees(pelvis_angles(right_forward, X, "right"))[0, 2] == pytest.approx(8.0)


@pytest.mark.parametrize("side", ["right", "left"])
def test_the_ankle_reads_the_rotations_that_built_it(side):
    """Foot = shank Rz(d) Rx(±i) Ry(±r): dorsiflexion d, inversion i, internal rotation r on either side (ISB Z points right on both)."""
    rng = np.random.default_rng(2)
    d, i, r = (rng.uniform(-20, 20, 30) for _ in range(3))
    s = 1.0 if side == "right" else -1.0
    shank = _about(rng.normal(size=3) / 2, np.full(30, 30.0))
    foot = shank @ _about(Z, d) @ _about(X, s * i) @ _about(Y, s * r)
    assert np.allclose(np.degrees(ankle_angles(shank, foot, side)), np.column_stack([d, i, r]), atol=1e-9)
    up = shank @ _about(Z, np.array([10.0]))
    assert up[0, 1, 0] > 0  # the toes (foot X) rose: dorsiflexion


def test_the_foot_progression_is_internal_when_the_toes_turn_in():
    axis = lambda deg: np.column_stack([np.cos(np.radians(deg)), np.zeros_like(deg), np.sin(np.radians(deg))])  # noqa: E731
    # walking along +X the right is +Z: a right foot turned 10 deg toward -Z (in) and a left foot 10 deg toward +Z (in)
    assert np.degrees(foot_progression(axis(np.array([-10.0])), X, "right"))[0] == pytest.approx(10.0)
    assert np.degrees(foot_progression(axis(np.array([10.0])), X, "left"))[0] == pytest.approx(10.0)
    assert np.degrees(foot_progression(axis(np.array([15.0])), X, "right"))[0] == pytest.approx(-15.0)


def _events(frames):
    return [GaitEvent(side, kind, f, f / 100.0, "markers") for side, kind, f in frames]


def test_cycles_are_heel_strike_to_heel_strike_with_their_toe_off():
    ev = _events(
        [
            ("right", "heel_strike", 10),
            ("right", "toe_off", 70),
            ("right", "heel_strike", 110),
            ("right", "heel_strike", 500),
            ("left", "heel_strike", 60),
            ("left", "toe_off", 120),
        ]
    )
    t = np.arange(600) / 100.0
    assert gait_cycles(ev, t) == [Cycle("right", 1, 10, 110, 70)]  # 110 → 500 is 3.9 s: a gap, not a stride
    posed = np.ones(600, dtype=bool)
    posed[50] = False
    assert gait_cycles(ev, t, posed) == []


def test_normalising_a_line_gives_the_line_and_the_tables_carry_it():
    """An angle linear in time is linear in % of the cycle; cycles.csv and cycles_mean.csv hold it, its SD zero over equal cycles."""
    t = np.arange(300) / 100.0
    ang = np.radians(np.column_stack([t * 10, -t, np.zeros_like(t)]))
    c = [Cycle("right", 1, 20, 120, 80), Cycle("right", 2, 120, 220, 180)]
    n = normalise(ang, c[0], t)
    assert n.shape == (POINTS, 3) and np.allclose(np.degrees(n[:, 0]), np.linspace(2.0, 12.0, POINTS))
    per, mean = cycle_tables({("knee", "right"): ang, ("hip", "right"): np.zeros_like(ang)}, c, t)
    assert len(per["side"]) == 2 * 2 * POINTS and set(per["joint"]) == {"hip", "knee"}
    knee = [k for k, j in enumerate(mean["joint"]) if j == "knee"]
    assert np.allclose(np.array(mean["sagittal_mean_deg"])[knee], np.linspace(7.0, 17.0, POINTS))
    assert np.allclose(
        np.array(mean["frontal_sd_deg"])[knee],
        np.std([[-(0.2 + 0.01 * p), -(1.2 + 0.01 * p)] for p in range(POINTS)], axis=1, ddof=1),
    )


def test_the_spatio_temporal_parameters_of_a_synthetic_walk():
    """Strides of 1.2 s, toe off at 60%, heels 0.7 m apart at each heel strike: cadence 100, stance 60%, step 0.7 m, stride 1.4 m, 1.17 m/s."""
    rate, stride = 100.0, 120
    t = np.arange(600) / rate
    ev = []
    for k in range(4):
        ev += [
            GaitEvent("right", "heel_strike", 20 + k * stride, 0, "m"),
            GaitEvent("right", "toe_off", 20 + k * stride + 72, 0, "m"),
        ]
        ev += [
            GaitEvent("left", "heel_strike", 80 + k * stride, 0, "m"),
            GaitEvent("left", "toe_off", 80 + k * stride + 72, 0, "m"),
        ]
    phase = 2 * np.pi * (t - 0.2) / 1.2
    heel = {"right": np.column_stack([0.35 * np.cos(phase), np.zeros_like(t), np.zeros_like(t)])}
    heel["left"] = -heel["right"]
    cycles = gait_cycles(ev, t)
    st = spatiotemporal(cycles, ev, heel, X, t)
    for k in range(len(st["side"])):
        assert st["cycles"][k] == 3
        assert st["stride_time_s"][k] == pytest.approx(1.2) and st["cadence_steps_per_min"][k] == pytest.approx(100.0)
        assert st["stance_pct"][k] == pytest.approx(60.0)
        assert st["step_length_m"][k] == pytest.approx(0.7) and st["stride_length_m"][k] == pytest.approx(1.4)
        assert st["walking_speed_m_per_s"][k] == pytest.approx(1.4 / 1.2)
    one = spatiotemporal(cycles, ev, {"right": heel["right"]}, X, t)
    assert (
        np.isnan(one["step_length_m"][0])
        and np.isnan(one["walking_speed_m_per_s"][0])
        and one["stance_pct"][0] == pytest.approx(60.0)
    )
