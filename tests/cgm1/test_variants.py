"""Plug-in Gait's options, each from its definition: the marker diameter, foot flat, the KAD and KAD + Med calibrations (the
movement trial's chords put the centres where the static's devices did), the chord's rotation, continuous angles."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import yaml

from bonepose.cgm1.model import (
    angle_about,
    calibrate_cgm1,
    cgm1_angles,
    cgm1_segments,
    cgm1_static_segments,
    chord,
    continuous_cardan,
    davis_hjc,
    progression_frame,
)
from bonepose.cgm1.subject import Subject
from bonepose.exceptions import InputError
from bonepose.io.inputs import read_trial
from bonepose.io.markermap import load_markermap, markermap_from_dict
from bonepose.io.trial import MarkerTrial
from bonepose.so3 import exp_so3, normalize
from helpers import MAPS, PIG

VSK = PIG / "Test.vsk"


@pytest.fixture(scope="module")
def static():
    """The shipped static's first frame, 20 times: every frame's offsets are the mean's, so round trips are exact."""
    s = read_trial(PIG / "Static_trial.c3d")
    return MarkerTrial(s.labels, np.repeat(s.positions[:1], 20, axis=0), s.rate_hz, s.time_s[:20], "one frame", {})


@pytest.fixture(scope="module")
def subject():
    return Subject.from_vsk(VSK)


def _map(**sides) -> object:
    """Plug-in Gait's map with per side ``kad=True`` and/or ``med=True`` (labels RKAX ..., RMED)."""
    d = yaml.safe_load((MAPS / "plugin_gait.yaml").read_text(encoding="utf-8"))
    for side, what in sides.items():
        p = side[0].upper()
        if "kad" in what:
            d[side]["thigh"]["landmarks"].update({"kad_axis": p + "KAX", "kad_1": p + "KD1", "kad_2": p + "KD2"})
        if "med" in what:
            d[side]["shank"]["landmarks"]["malleolus_med"] = p + "MED"
    return markermap_from_dict(d, "test map")


def _with(trial: MarkerTrial, extra: dict[str, np.ndarray], drop: tuple[str, ...] = ()) -> MarkerTrial:
    keep = [lab for lab in trial.labels if lab not in drop]
    labels = [*keep, *extra]
    xyz = np.concatenate([trial.select(keep), np.stack(list(extra.values()), axis=1)], axis=1)
    return MarkerTrial(tuple(labels), xyz, trial.rate_hz, trial.time_s, "synthetic static", {})


def test_the_chord_with_a_rotation_is_its_three_conditions():
    """J at the offset from M, a right angle P-J-M, and the wand's angle about J→P from the lateral marker's equal to the
    rotation, on random geometry, for rotations of either sign; zero is the plain chord (J in the markers' plane)."""
    rng = np.random.default_rng(7)
    P = rng.normal(size=(200, 3)) * 0.02 + [0.0, 0.4, 0.0]
    M = rng.normal(size=(200, 3)) * 0.01
    W = M + rng.normal(size=(200, 3)) * 0.03 + [0.05, 0.1, 0.1]
    for rot in (0.0, 0.35, -0.6):
        J = chord(P, W, M, 0.06, rot)
        assert np.allclose(np.linalg.norm(J - M, axis=1), 0.06, atol=1e-14)
        assert np.abs(np.sum(normalize(J - M) * normalize(P - J), axis=1)).max() < 1e-13
        assert np.abs(angle_about(W - J, M - J, normalize(P - J)) - rot).max() < 1e-12
    J0 = chord(P, W, M, 0.06)
    assert np.abs(np.sum(np.cross(W - M, P - M) * (J0 - M), axis=1)).max() < 1e-15


def test_the_marker_diameter_moves_the_hip_centre_along_davis_direction(subject):
    """Davis's HJC adds the marker radius to the ASIS–trochanter distance: 2 mm more diameter moves it by 1 mm along
    (−cos β, 0, −sin β), β = 0.314 rad, in the pelvis frame."""
    a = davis_hjc(subject, "right", 0.25)
    b = davis_hjc(replace(subject, marker_diameter_m=subject.marker_diameter_m + 0.002), "right", 0.25)
    assert np.allclose(b - a, 1e-3 * np.array([-math.cos(0.314), 0.0, -math.sin(0.314)]), atol=1e-15)


def test_a_maps_marker_diameter_is_used_and_the_measurements_win(tmp_path):
    """The map's ``marker_diameter_m`` reaches every offset (it was ignored); a MarkerDiameter measurement wins over it."""
    from bonepose.cgm1.pipeline import run_cgm1

    raw = yaml.safe_load((MAPS / "plugin_gait.yaml").read_text(encoding="utf-8"))
    raw["marker_diameter_m"] = 0.025
    big = markermap_from_dict(raw, "25 mm map")
    args = {"static": PIG / "Static_trial.c3d", "trial": PIG / "Movement_trial.c3d", "vsk": VSK}
    a, b = run_cgm1(markers=MAPS / "plugin_gait.yaml", **args), run_cgm1(markers=big, **args)
    assert b.summary["subject_measurements"]["MarkerDiameter"] == {"value": 25.0, "unit": "mm", "from": "marker map"}
    assert np.abs(a.angles["RHipAngles"] - b.angles["RHipAngles"]).max() > 0.1


def test_foot_flat_levels_the_static_heel_whatever_its_height(static, subject):
    """With foot flat the static offsets do not depend on the heel's height (it is taken at the toe's, plus the sole delta);
    without it, raising the heel by 1 cm changes the plantarflexion offset; a sole delta is a heel raised by it."""
    mmap = load_markermap(MAPS / "plugin_gait.yaml")
    raised = static.positions.copy()
    for lab in ("RHEE", "LHEE"):
        raised[:, static.labels.index(lab), 1] += 0.01
    high = MarkerTrial(static.labels, raised, static.rate_hz, static.time_s, "raised heels", {})
    flat, flat_high = (calibrate_cgm1(t, mmap, subject, foot_flat=True) for t in (static, high))
    plain, plain_high = (calibrate_cgm1(t, mmap, subject) for t in (static, high))
    for s in ("right", "left"):
        assert flat.static_plantarflexion_rad[s] == pytest.approx(flat_high.static_plantarflexion_rad[s], abs=1e-12)
        assert abs(plain.static_plantarflexion_rad[s] - plain_high.static_plantarflexion_rad[s]) > 0.01
    assert flat.foot_flat == {"right": True, "left": True}
    soled = replace(subject, sole_delta_m={"right": 0.01, "left": 0.0})
    sole = calibrate_cgm1(static, mmap, soled, foot_flat={"right": True, "left": False})
    toe, hee = static.select(["RTOE"])[:, 0], static.select(["RHEE"])[:, 0]
    level = calibrate_cgm1(
        _with(static, {"RHEE": np.c_[hee[:, 0], toe[:, 1] + 0.01, hee[:, 2]]}, drop=("RHEE",)), mmap, subject
    )
    assert sole.static_plantarflexion_rad["right"] == pytest.approx(level.static_plantarflexion_rad["right"], abs=1e-12)
    assert sole.static_plantarflexion_rad["left"] == plain.static_plantarflexion_rad["left"]


def _kad_static(static, subject, side, thigh_rad, torsion_rad=None, abduction_rad=0.0, arm=0.09):
    """A static with a KAD on ``side`` (no KNE): its vertex on KNE, its axis through the KJC of the chord turned by
    ``thigh_rad``; with ``torsion_rad``, a MED marker placing the AJC so that the ankle's axis is the knee's turned by the
    torsion (+ external) about the tibia and tilted by ``abduction_rad`` in its frontal plane."""
    wand = calibrate_cgm1(static, load_markermap(MAPS / "plugin_gait.yaml"), subject)
    segs = cgm1_static_segments(static, wand)
    p, sfx, r = side[0].upper(), "_r" if side == "right" else "_l", 0.007
    kne, thi, ank = (static.select([p + m])[:, 0] for m in ("KNE", "THI", "ANK"))
    hjc = segs.centres["HJC" + sfx]
    kjc = chord(hjc, thi, kne, 0.5 * subject.knee_width_m[side] + r, thigh_rad)
    axis = normalize(kne - kjc)
    e1 = normalize(np.cross(axis, normalize(hjc - kne)))
    extra = {p + "KAX": kne + arm * axis, p + "KD1": kne + arm * e1, p + "KD2": kne + arm * np.cross(axis, e1)}
    if torsion_rad is not None:
        da = 0.5 * subject.ankle_width_m[side] + r
        u = normalize(kjc - ank)
        knee_axis = normalize(kjc - kne)  # lateral to medial
        sign = -1.0 if side == "right" else 1.0
        e = np.einsum("nij,nj->ni", exp_so3(u * sign * torsion_rad), knee_axis - np.sum(knee_axis * u, 1)[:, None] * u)
        e = normalize(e)
        # the AJC at da from ANK with the angle KJC-AJC-ANK = 90° + abduction (law of sines in that triangle)
        gamma = 0.5 * math.pi + abduction_rad
        at_kjc = np.arcsin(da * math.sin(gamma) / np.linalg.norm(kjc - ank, axis=1))
        at_ank = (math.pi - gamma - at_kjc)[:, None]
        extra[p + "MED"] = ank + 2.2 * da * (np.cos(at_ank) * u + np.sin(at_ank) * e)  # ANK → MED: the ankle's axis
    return _with(static, extra, drop=(p + "KNE",))


@pytest.mark.parametrize("thigh_deg", [0.0, 12.0, -8.0])
def test_a_movement_trials_chords_put_the_centres_where_the_kad_did(static, subject, thigh_deg):
    """Round trip: the static with the KAD, then the same static as a movement trial (its KNE the KAD's vertex): the movement
    trial's chords, turned by the offsets, give the KAD's KJC and AJC (1e-9 m), both sides."""
    kad = _kad_static(static, subject, "right", math.radians(thigh_deg))
    cal = calibrate_cgm1(kad, _map(right={"kad"}), subject)
    assert cal.thigh_rotation_rad["right"] == pytest.approx(math.radians(thigh_deg), abs=1e-9)
    at = cgm1_static_segments(kad, cal)
    moving = _with(kad, {"RKNE": _vertex(kad, at)})
    dyn = cgm1_segments(moving, cal)
    for c in ("KJC_r", "AJC_r", "KJC_l", "AJC_l"):
        assert np.abs(dyn.centres[c] - at.centres[c]).max() < 1e-9, c


def _vertex(trial: MarkerTrial, segs) -> np.ndarray:
    from bonepose.cgm1.model import kad_vertex

    kax, kd1, kd2 = (trial.select([m])[:, 0] for m in ("RKAX", "RKD1", "RKD2"))
    return kad_vertex(kax, kd1, kd2, segs.R["pelvis"][..., 1])[0]


@pytest.mark.parametrize(("torsion_deg", "abduction_deg"), [(18.0, 9.0), (-5.0, 0.0), (0.0, 12.0)])
def test_kad_med_measures_the_torsion_and_the_ankle_offset_and_the_movement_trial_keeps_them(
    static, subject, torsion_deg, abduction_deg
):
    """KAD + Med: the static's AJC is on ANK→MED at the ankle's offset; the measured tibial torsion (+ external) and ankle
    ab/adduction offset are the ones built in (1e-9 rad), Nexus's own signs in ``nexus_offsets``; a movement trial's AJC,
    the chord turned by the offset, is the static's: exactly without a tilt, within 0.3 mm with one (as Nexus defines it,
    the shank's offset is measured about the static's tibia axis and the tilt turns the chord's AJC about its own)."""
    kad = _kad_static(static, subject, "right", 0.1, math.radians(torsion_deg), math.radians(abduction_deg))
    cal = calibrate_cgm1(kad, _map(right={"kad", "med"}), subject)
    assert cal.markers.variant("right") == "kad_med" and cal.markers.variant("left") == "wand"
    at = cgm1_static_segments(kad, cal)
    ank, med = kad.select(["RANK"])[:, 0], kad.select(["RMED"])[:, 0]
    da = 0.5 * subject.ankle_width_m["right"] + 0.007
    assert np.abs(at.centres["AJC_r"] - (ank + da * normalize(med - ank))).max() < 1e-12
    assert cal.ankle_abduction_rad["right"] == pytest.approx(math.radians(abduction_deg), abs=1e-9)
    kjc, ajc, vertex = at.centres["KJC_r"], at.centres["AJC_r"], _vertex(kad, at)
    turn = -angle_about(kjc - vertex, ajc - ank, normalize(kjc - ajc))  # right: an external torsion turns it outward
    assert cal.tibial_torsion_rad["right"] == pytest.approx(float(turn.mean()), abs=1e-12)
    assert math.degrees(cal.tibial_torsion_rad["right"]) == pytest.approx(torsion_deg, abs=1.0)
    assert cal.nexus_offsets()["RTibialTorsion"] == -cal.tibial_torsion_rad["right"]
    moving = _with(kad, {"RKNE": _vertex(kad, at)})
    dyn = cgm1_segments(moving, cal)
    assert np.abs(dyn.centres["AJC_r"] - at.centres["AJC_r"]).max() < (1e-9 if abduction_deg == 0 else 3e-4)


def test_a_static_holding_a_kad_or_med_the_map_does_not_name_is_refused_with_the_keys_to_add(static, subject):
    kad = _kad_static(static, subject, "right", 0.1)
    with pytest.raises(InputError) as e:
        calibrate_cgm1(kad, load_markermap(MAPS / "plugin_gait.yaml"), subject)
    assert "RKAX, RKD1, RKD2" in str(e.value) and "right.thigh.landmarks kad_axis: RKAX" in str(e.value)
    med = _kad_static(static, subject, "right", 0.1, 0.2)
    with pytest.raises(InputError, match="right.shank.landmarks malleolus_med: RMED"):
        calibrate_cgm1(med, _map(right={"kad"}), subject)
    with pytest.raises(InputError, match="KAD \\+ Med variant"):
        _map(left={"med"})
        calibrate_cgm1(static, _map(left={"med"}), subject)


def test_a_mislabelled_kad_is_one_line_that_names_the_device(static, subject):
    kad = _kad_static(static, subject, "right", 0.1)
    swapped = kad.positions.copy()
    i, j = kad.labels.index("RKAX"), kad.labels.index("RTHI")
    swapped[:, [i, j]] = swapped[:, [j, i]]
    bad = MarkerTrial(kad.labels, swapped, kad.rate_hz, kad.time_s, "swapped", {})
    with pytest.raises(InputError, match="a marker mislabelled or the device loose"):
        calibrate_cgm1(bad, _map(right={"kad"}), subject)


def test_continuous_angles_take_the_nearest_of_the_equivalent_solutions():
    """A rotation about Y through 170° → 190° and a middle angle through 90°: the Cardan triples stay continuous (no 360° jump,
    no branch flip), and each frame is still the same rotation."""
    from bonepose.angles import cardan_yxz

    y = np.radians(np.linspace(150.0, 230.0, 81))
    x = np.radians(np.linspace(60.0, 120.0, 81))
    R = np.einsum("nij,njk->nik", exp_so3(np.c_[np.zeros(81), y, np.zeros(81)]), exp_so3(np.c_[x, 0 * x, 0 * x]))
    raw = np.degrees(cardan_yxz(R))
    smooth = continuous_cardan(raw)
    assert np.abs(np.diff(smooth, axis=0)).max() < 2.0
    assert np.allclose(smooth[:, 0], np.degrees(y), atol=1e-9) and np.allclose(smooth[:, 1], np.degrees(x), atol=1e-9)

    def rot(a):
        r = np.radians(a)
        return np.einsum(
            "nij,njk,nkl->nil",
            exp_so3(np.c_[0 * r[:, 0], r[:, 0], 0 * r[:, 0]]),
            exp_so3(np.c_[r[:, 1], 0 * r[:, 1], 0 * r[:, 1]]),
            exp_so3(np.c_[0 * r[:, 2], 0 * r[:, 2], r[:, 2]]),
        )

    assert np.allclose(rot(smooth), R, atol=1e-12)
    gapped = raw.copy()
    gapped[40] = np.nan
    assert np.isnan(continuous_cardan(gapped)[40]).all()


def test_the_sample_is_unchanged_by_continuity(static, subject):
    """The shipped walk never passes ±180°: its angles are the principal Cardan solutions, as before."""
    cal = calibrate_cgm1(static, load_markermap(MAPS / "plugin_gait.yaml"), subject)
    segs = cgm1_segments(read_trial(PIG / "Movement_trial.c3d"), cal)
    for name, a in cgm1_angles(segs, progression_frame(segs)).items():
        assert np.abs(a).max() < 180.0, name


def test_a_kad_whose_axis_marker_is_swapped_with_an_arms_is_one_line(static, subject):
    """KAX and KD2 swapped: still a cube corner, but the device's axis then points 90 deg from the knee's flexion axis (the
    thigh offset came out −90° and the hips 88° off, exit 0). Here the KAD's axis is the sample's chord axis, 48° from the
    pelvis's left-right axis, its KD2 arm 86°."""
    kad = _kad_static(static, subject, "right", 0.1)
    calibrate_cgm1(kad, _map(right={"kad"}), subject)  # as labelled: accepted
    swapped = kad.positions.copy()
    i, j = kad.labels.index("RKAX"), kad.labels.index("RKD2")
    swapped[:, [i, j]] = swapped[:, [j, i]]
    bad = MarkerTrial(kad.labels, swapped, kad.rate_hz, kad.time_s, "swapped", {})
    with pytest.raises(InputError, match="are the markers mislabelled"):
        calibrate_cgm1(bad, _map(right={"kad"}), subject)


def test_a_ghost_asis_in_a_few_static_frames_is_left_out_and_a_static_in_the_wrong_unit_is_refused(tmp_path):
    """30 of 498 frames with LASI 50 cm off: left out (the angles within 0.01 deg of the clean static's, counted and warned
    about); a static whose file says cm but holds mm: one line about the units."""
    import ezc3d

    from bonepose.cgm1.pipeline import run_cgm1
    from helpers import run_cli

    c = ezc3d.c3d(str(PIG / "Static_trial.c3d"))
    k = c["parameters"]["POINT"]["LABELS"]["value"].index("LASI")
    c["data"]["points"][:3, k, 100:130] += np.array([[300.0], [400.0], [0.0]])
    c.write(str(tmp_path / "ghost.c3d"))
    args = {"trial": PIG / "Movement_trial.c3d", "markers": MAPS / "plugin_gait.yaml", "vsk": VSK}
    clean, ghost = run_cgm1(static=PIG / "Static_trial.c3d", **args), run_cgm1(static=tmp_path / "ghost.c3d", **args)
    assert ghost.summary["static_outlier_frames"] == {"LASI": 30} and clean.summary["static_outlier_frames"] == {}
    assert max(np.nanmax(np.abs(clean.angles[n] - ghost.angles[n])) for n in clean.angles) < 0.01
    c = ezc3d.c3d(str(PIG / "Static_trial.c3d"))
    c["parameters"]["POINT"]["UNITS"]["value"] = ["cm"]
    c.write(str(tmp_path / "cm.c3d"))
    r = run_cli(
        "reconstruct", "--model", "cgm1", "--method", "pig", "--static", str(tmp_path / "cm.c3d"),
        "--trial", str(PIG / "Movement_trial.c3d"), "--markers", "plugin_gait", "--out", str(tmp_path / "out"),
    )  # fmt: skip
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "are the file's units right?" in r.stderr, r.stderr


def test_pig_computes_the_side_that_has_its_markers_and_names_a_static_marker_missing_everywhere(tmp_path):
    import ezc3d

    from bonepose.cgm1.pipeline import run_cgm1

    def without(src, label, out):
        c = ezc3d.c3d(str(src))
        k = c["parameters"]["POINT"]["LABELS"]["value"].index(label)
        c["data"]["points"][:3, k, :] = 0.0
        c["data"]["meta_points"]["residuals"][0, k, :] = -1
        c.write(str(out))
        return out

    walk = without(PIG / "Movement_trial.c3d", "LTHI", tmp_path / "no_lthi.c3d")
    run = run_cgm1(static=PIG / "Static_trial.c3d", trial=walk, markers=MAPS / "plugin_gait.yaml", vsk=VSK)
    assert np.isfinite(run.angles["RKneeAngles"]).all() and np.isnan(run.angles["LKneeAngles"]).all()
    assert run.summary["marker_rms_mm"]["LTHI"] is None
    with pytest.raises(InputError, match="LTHI: missing in every frame: GOM solves the whole chain at once"):
        run_cgm1(static=PIG / "Static_trial.c3d", trial=walk, markers=MAPS / "plugin_gait.yaml", vsk=VSK, method="gom")
    static = without(PIG / "Static_trial.c3d", "RASI", tmp_path / "no_rasi.c3d")
    with pytest.raises(InputError, match="marker RASI: missing in every frame of the static trial"):
        run_cgm1(static=static, trial=PIG / "Movement_trial.c3d", markers=MAPS / "plugin_gait.yaml", vsk=VSK)
