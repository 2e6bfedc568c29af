"""Gait events: Zeni's markers on a synthetic gait with known events, against subject01's force plates, and the plates and a C3D's
EVENT section read right."""

import numpy as np
import pytest

from bonepose.gait.events import (
    Plate,
    force_plate_events,
    read_c3d_events,
    read_c3d_plates,
    read_grf_mot,
    zeni_events,
)
from bonepose.gait.progression import progression_direction
from bonepose.io.inputs import read_trial
from bonepose.io.trc import read_trc
from helpers import ROOT

S01 = ROOT / "resources" / "opensim_subject01"
PIG = ROOT / "resources" / "pycgm_vicon"
RATE = 100.0
PERIOD = 1.1


def _synthetic(n=400, speed=0.0):
    """Two feet over 4 s at 100 Hz: the heel leads the pelvis most at t = T/4 + kT (right; left half a cycle later) and lands 30 ms later;
    the toe trails it most at 0.62 T + kT. ``speed`` (m/s) walks the whole body forward (over ground; 0 is a treadmill)."""
    t = np.arange(n) / RATE
    pelvis = np.column_stack([speed * t, np.full(n, 0.95), np.zeros(n)])
    heel, toe, truth = {}, {}, {}
    for side, shift in (("right", 0.0), ("left", 0.5)):
        ph = 2 * np.pi * (t / PERIOD - shift)
        hx = 0.35 * np.sin(ph)
        land = 2 * np.pi * (t / PERIOD - shift - 0.25 - 0.03 / PERIOD)
        hy = 0.06 + 0.04 * (1 - np.cos(land)) ** 2  # lowest 30 ms after the furthest reach
        tx = 0.30 * np.sin(2 * np.pi * (t / PERIOD - shift - 0.62) + np.pi / 2)
        heel[side] = pelvis + np.column_stack([hx, hy - 0.95, np.full(n, 0.1)])
        toe[side] = pelvis + np.column_stack([tx + 0.1, np.full(n, -0.9), np.full(n, 0.1)])
        k = np.arange(-2, 6)
        truth[side] = {
            "heel_strike": [round(RATE * PERIOD * (j + shift + 0.25) + 3) for j in k],
            "toe_off": [round(RATE * PERIOD * (j + shift + 0.62 + 0.5)) for j in k],
        }
        truth[side] = {e: [f for f in v if 3 <= f < n - 3] for e, v in truth[side].items()}
    return t, pelvis, heel, toe, truth


@pytest.mark.parametrize("speed", [0.0, 1.3])
def test_zeni_finds_a_synthetic_gaits_events_on_a_treadmill_and_over_ground(speed):
    """Every heel strike at the heel's landing and every toe off at the toe's furthest trail, within a frame; the same over ground."""
    t, pelvis, heel, toe, truth = _synthetic(speed=speed)
    ev = zeni_events(heel, toe, pelvis, np.array([1.0, 0.0, 0.0]), t, RATE)
    for side in ("right", "left"):
        for kind in ("heel_strike", "toe_off"):
            got = [e.frame for e in ev if e.side == side and e.event == kind]
            assert len(got) == len(truth[side][kind]), (side, kind, got, truth[side][kind])
            assert np.abs(np.array(got) - truth[side][kind]).max() <= 1, (side, kind)
    raw = zeni_events(heel, toe, pelvis, np.array([1.0, 0.0, 0.0]), t, RATE, refine=False)
    hs = [e.frame for e in raw if e.event == "heel_strike" and e.side == "right"]
    assert np.allclose(
        np.array(hs) + 3, truth["right"]["heel_strike"], atol=1
    )  # Zeni's own reach, 30 ms before the landing


def test_a_gap_at_an_extremum_gives_no_event_there_and_one_at_the_landing_keeps_zenis_frame():
    t, pelvis, heel, toe, truth = _synthetic()
    k = truth["right"]["heel_strike"][1]
    reach = k - 3
    gapped = {s: v.copy() for s, v in heel.items()}
    gapped["right"][reach - 1 : reach + 2] = np.nan
    ev = zeni_events(gapped, toe, pelvis, np.array([1.0, 0.0, 0.0]), t, RATE)
    got = [e.frame for e in ev if e.side == "right" and e.event == "heel_strike"]
    assert len(got) == len(truth["right"]["heel_strike"]) - 1 and all(abs(g - k) > 5 for g in got)
    gapped = {s: v.copy() for s, v in heel.items()}
    gapped["right"][k - 1 : k + 2, 1] = np.nan  # the height only: the reach is there, the landing is not
    ev = zeni_events(gapped, toe, pelvis, np.array([1.0, 0.0, 0.0]), t, RATE)
    got = [e.frame for e in ev if e.side == "right" and e.event == "heel_strike"]
    assert len(got) == len(truth["right"]["heel_strike"]) and min(abs(g - reach) for g in got) <= 1


def test_subject01s_grf_gives_the_plates_events():
    """The plates' contacts (20 N) at the times the data's SOURCE note lists, to one 600 Hz sample."""
    walk = read_trc(S01 / "subject01_walk1.trc")
    sel = {s: walk.select([f"{s[0].upper()}.Heel", f"{s[0].upper()}.Toe.Tip"]) for s in ("right", "left")}
    ev, warnings = force_plate_events(read_grf_mot(S01 / "subject01_walk1_grf.mot"), sel, walk.time_s, walk.rate_hz)
    assert not warnings
    want = {
        ("right", "heel_strike"): [0.618, 1.853],
        ("right", "toe_off"): [0.163, 1.410],
        ("left", "toe_off"): [0.788, 2.018],
        ("left", "heel_strike"): [1.247, 2.460],
    }
    for (side, kind), times in want.items():
        got = [e.time_s for e in ev if e.side == side and e.event == kind]
        assert np.allclose(got, times, atol=1.5 / 600), (side, kind, got)


def test_subject01s_marker_events_hold_against_its_force_plates():
    """Every heel strike the plates see, Zeni's markers find within 2 frames (33 ms at 60 Hz); every toe off too."""
    walk = read_trc(S01 / "subject01_walk1.trc")
    sel = lambda lab: walk.select([lab])[:, 0]  # noqa: E731
    sacrum, mid = sel("V.Sacral"), 0.5 * (sel("R.ASIS") + sel("L.ASIS"))
    forward = progression_direction(mid, mid - sacrum)
    heel = {s: sel(f"{s[0].upper()}.Heel") for s in ("right", "left")}
    toe = {s: sel(f"{s[0].upper()}.Toe.Tip") for s in ("right", "left")}
    markers = zeni_events(heel, toe, sacrum, forward, walk.time_s, walk.rate_hz)
    plates, _ = force_plate_events(
        read_grf_mot(S01 / "subject01_walk1_grf.mot"),
        {s: np.stack([heel[s], toe[s]], 1) for s in heel},
        walk.time_s,
        walk.rate_hz,
    )
    matched = 0
    for p in plates:
        near = [m.frame for m in markers if m.side == p.side and m.event == p.event and abs(m.frame - p.frame) <= 10]
        if p.time_s < 0.3:  # the right toe off at 0.16 s: Zeni's needs the trail's turn, 10 frames into the trial
            continue
        assert near and abs(near[0] - p.time_s * walk.rate_hz) <= 2.0, (p, near)
        matched += 1
    assert matched >= 7


def _plate(force, rate=1000.0, cop=(0.0, 0.0, 0.0)):
    return Plate("p", np.arange(force.size) / rate, force, np.tile(cop, (force.size, 1)))


def test_a_noisy_plate_gives_its_contacts_and_not_its_noise():
    """±35 N of unloaded noise, a 50 ms blip and two 0.6 s contacts: two heel strikes and two toe offs; a contact under way at the start has no heel strike."""
    rng = np.random.default_rng(0)
    f = np.abs(rng.normal(0, 12, 4000))
    for a, b in ((500, 1100), (2200, 2800)):
        f[a:b] = 700 + 100 * np.sin(np.linspace(0, np.pi, b - a))
    f[1500:1550] = 300.0
    f[:150] = 600.0
    time = np.arange(400) / 100.0
    foot = {"right": np.zeros((400, 2, 3))}
    ev, _ = force_plate_events([_plate(f)], foot, time, 100.0)
    assert [(e.event, e.frame) for e in ev] == [
        ("toe_off", 15),
        ("heel_strike", 50),
        ("toe_off", 110),
        ("heel_strike", 220),
        ("toe_off", 280),
    ]


def test_a_contact_far_from_both_feet_is_warned_and_not_used():
    f = np.zeros(2000)
    f[500:1200] = 600.0
    ev, warnings = force_plate_events(
        [_plate(f, cop=(2.0, 0.0, 2.0))], {"right": np.zeros((200, 2, 3))}, np.arange(200) / 100.0, 100.0
    )
    assert not ev and len(warnings) == 1 and "from either foot" in warnings[0]


def test_a_c3d_event_section_is_read_in_its_own_frame_numbers(tmp_path):
    """An event at time (first − 1 + k) / rate of a file whose first frame is ``first`` is frame k of the trial."""
    import ezc3d

    c = ezc3d.c3d(str(PIG / "Movement_trial.c3d"))
    first = int(c["header"]["points"]["first_frame"]) + 1
    for k, context, label in (
        (26, "Right", "Foot Strike"),
        (90, "Left", "Foot Off"),
        (150, "General", "Foot Strike"),
        (5000, "Right", "Foot Off"),
    ):
        c.add_event(time=[0, (first - 1 + k) / 120.0], context=context, label=label)
    c.write(str(tmp_path / "ev.c3d"))
    ev = read_c3d_events(tmp_path / "ev.c3d", 120.0, 323)
    assert [(e.side, e.event, e.frame, e.source) for e in ev] == [
        ("right", "heel_strike", 26, "c3d"),
        ("left", "toe_off", 90, "c3d"),
    ]
    assert read_c3d_events(PIG / "Movement_trial.c3d", 120.0, 323) == []


def test_the_vicon_samples_plates_are_read_and_each_contact_has_a_foot():
    """Four stair plates, each stepped on once: every contact goes to a foot, each within the trial."""
    trial = read_trial(PIG / "Movement_trial.c3d")
    plates = read_c3d_plates(PIG / "Movement_trial.c3d", np.asarray(trial.meta["lab_to_bonepose"]))
    assert len(plates) == 4 and all(p.vertical_n.max() > 1000 for p in plates)
    feet = {"right": trial.select(["RHEE", "RTOE"]), "left": trial.select(["LTOE", "LTOE"])}
    ev, warnings = force_plate_events(plates, feet, trial.time_s, trial.rate_hz)
    assert not warnings and {e.side for e in ev} == {"right", "left"}
    assert all(0 <= e.frame < trial.n_frames for e in ev)


@pytest.mark.parametrize("kind", ["walk", "plateaus"])
def test_find_peaks_selects_as_scipy_does(kind):
    """The peak selection behind Zeni's extrema picks exactly scipy.signal.find_peaks' peaks (height, prominence, distance), flat runs and ties included."""
    from scipy.signal import find_peaks as scipy_find_peaks

    from bonepose.gait.peaks import find_peaks

    rng = np.random.default_rng(7)
    for _ in range(400):
        n = int(rng.integers(3, 400))
        x = np.cumsum(rng.normal(size=n)) if kind == "walk" else rng.integers(0, 4, size=n).astype(float)
        span = float(np.ptp(x)) or 1.0
        height, prominence, distance = (
            x.min() + rng.uniform() * span,
            rng.uniform(0, 0.5) * span,
            int(rng.integers(1, 40)),
        )
        want, _ = scipy_find_peaks(x, height=height, prominence=prominence, distance=distance)
        np.testing.assert_array_equal(find_peaks(x, height=height, prominence=prominence, distance=distance), want)


def _one_event_file(tmp_path, times, name="ev1d.c3d"):
    """The Vicon sample with one right foot strike at frame 26, its EVENT:TIMES stored as ``times`` gives."""
    import ezc3d

    c = ezc3d.c3d(str(PIG / "Movement_trial.c3d"))
    first = int(c["header"]["points"]["first_frame"]) + 1
    c.add_event(time=[0, (first - 1 + 26) / 120.0], context="Right", label="Foot Strike")
    c.add_event(time=[0, (first - 1 + 90) / 120.0], context="Left", label="Foot Off")
    t = np.asarray(c["parameters"]["EVENT"]["TIMES"]["value"], dtype=float)
    c["parameters"]["EVENT"]["TIMES"]["value"] = times(t)
    c.write(str(tmp_path / name))
    return tmp_path / name


@pytest.mark.parametrize(
    "layout",
    [
        lambda t: t.T.ravel(),  # one dimension: each event's minutes then its seconds
        lambda t: t[1].copy(),  # one dimension: the seconds alone
    ],
    ids=["minutes_seconds_pairs", "seconds_only"],
)
def test_a_one_dimensional_event_times_is_read(tmp_path, layout):
    import ezc3d

    path = _one_event_file(tmp_path, layout)
    assert np.asarray(ezc3d.c3d(str(path))["parameters"]["EVENT"]["TIMES"]["value"]).ndim == 1
    ev = read_c3d_events(path, 120.0, 323)
    assert [(e.side, e.event, e.frame) for e in ev] == [("right", "heel_strike", 26), ("left", "toe_off", 90)]


def test_an_unreadable_event_section_stops_only_a_run_that_asks_for_the_c3ds_events(tmp_path):
    from bonepose.exceptions import InputError

    path = _one_event_file(tmp_path, lambda t: t[1, :1].copy())  # one time for two events
    with pytest.raises(InputError, match="EVENT"):
        read_c3d_events(path, 120.0, 323)
    from helpers import MAPS, run_cli

    args = ["reconstruct", "--static", str(PIG / "Static_trial.c3d"), "--trial", str(path)]
    args += [
        "--markers",
        str(MAPS / "plugin_gait.yaml"),
        "--vsk",
        str(PIG / "Test.vsk"),
        "--no-report",
        "--no-recording",
    ]
    ok = run_cli(*args, "--events", "markers", "--out", str(tmp_path / "markers"))
    assert ok.returncode == 0, ok.stderr
    assert "the C3D's own events are not used" in ok.stderr
    refused = run_cli(*args, "--events", "c3d", "--out", str(tmp_path / "c3d"))
    assert refused.returncode == 1 and refused.stderr.count("\n") == 1 and "EVENT" in refused.stderr
    assert not (tmp_path / "c3d").exists()
