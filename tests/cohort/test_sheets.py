"""The cohort's sample sheets: a good pair loads with its defaults and resolved paths; every bad sheet stops with one line naming
the sheet, the row and the column."""

import pytest

from bonepose.cohort.sheets import Subject, load_sheets
from bonepose.exceptions import InputError
from helpers import MAPS, ROOT

S01 = ROOT / "resources" / "opensim_subject01"
PIG = ROOT / "resources" / "pycgm_vicon"


def _write(tmp_path, subjects, trials):
    (tmp_path / "subjects.tsv").write_text("\n".join("\t".join(r) for r in subjects) + "\n", encoding="utf-8")
    (tmp_path / "trials.tsv").write_text("\n".join("\t".join(r) for r in trials) + "\n", encoding="utf-8")
    return tmp_path / "subjects.tsv", tmp_path / "trials.tsv"


def _good():
    subjects = [
        ["subject", "static", "marker_map", "vsk", "feet"],
        ["s01", str(S01 / "subject01_static.trc"), str(MAPS / "opensim_gait2354.yaml"), "", "ball"],
        ["vicon", str(PIG / "Static_trial.c3d"), str(MAPS / "plugin_gait.yaml"), str(PIG / "Test.vsk"), ""],
    ]
    trials = [
        ["subject", "trial", "file", "condition", "grf"],
        ["s01", "walk1", str(S01 / "subject01_walk1.trc"), "walk", str(S01 / "subject01_walk1_grf.mot")],
        ["vicon", "t1", str(PIG / "Movement_trial.c3d"), "stairs", ""],
    ]
    return subjects, trials


def test_a_good_pair_loads_with_defaults_and_relative_paths(tmp_path):
    subjects, trials = _good()
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "w.trc").write_bytes((S01 / "subject01_walk1.trc").read_bytes())
    trials.append(["s01", "walk2", "data/w.trc", "walk", ""])
    s, t = load_sheets(*_write(tmp_path, subjects, trials))
    assert (
        [x.subject for x in s] == ["s01", "vicon"]
        and s[0].feet == "ball"
        and s[1].feet == "none"
        and s[1].hip_centre == "harrington"
    )
    assert s[1].vsk == PIG / "Test.vsk" and s[0].vsk is None and isinstance(s[0], Subject)
    assert [(x.subject, x.trial, x.condition) for x in t] == [
        ("s01", "walk1", "walk"),
        ("vicon", "t1", "stairs"),
        ("s01", "walk2", "walk"),
    ]
    assert t[2].file == tmp_path / "data" / "w.trc" and t[0].grf is not None and t[1].grf is None


@pytest.mark.parametrize(
    ("edit", "where", "message"),
    [
        (
            lambda s, t: t[1].__setitem__(2, "/nope/walk.trc"),
            "trials.tsv: row 2, column file",
            "/nope/walk.trc: file not found",
        ),
        (
            lambda s, t: t.append(["s01", "walk1", t[1][2], "walk", ""]),
            "trials.tsv: row 4, column trial",
            "'walk1' is listed twice for subject 's01'",
        ),
        (
            lambda s, t: t.append(["s02", "walk1", t[1][2], "walk", ""]),
            "trials.tsv: row 4, column subject",
            "'s02' has no row in subjects.tsv, so no static trial",
        ),
        (
            lambda s, t: s[0].append("height_m") or [r.append("1.7") for r in s[1:]],
            "subjects.tsv: column 'height_m'",
            "unknown",
        ),
        (
            lambda s, t: s[1].__setitem__(4, "wheel"),
            "subjects.tsv: row 2, column feet",
            "'wheel'; expected one of none, ball, hinge",
        ),
        (lambda s, t: s[1].__setitem__(1, ""), "subjects.tsv: row 2, column static", "empty; a file is required"),
        (
            lambda s, t: s[2].__setitem__(1, str(PIG / "Test.vsk")),
            "subjects.tsv: row 3, column static",
            "expected a .trc or .c3d trial",
        ),
        (lambda s, t: s.append(list(s[1])), "subjects.tsv: row 4, column subject", "'s01' is listed twice"),
        (lambda s, t: [r.pop(3) for r in t], "trials.tsv: column 'condition'", "missing; it is required"),
        (lambda s, t: t[1].__setitem__(1, "walk 1"), "trials.tsv: row 2, column trial", "expected letters, digits"),
    ],
)
def test_a_bad_sheet_is_one_line_naming_its_row_and_column(tmp_path, edit, where, message):
    subjects, trials = _good()
    edit(subjects, trials)
    with pytest.raises(InputError) as e:
        load_sheets(*_write(tmp_path, subjects, trials))
    text = str(e.value)
    assert where in text and message in text and "\n" not in text, text


def test_spaces_instead_of_tabs_are_named(tmp_path):
    subjects, trials = _good()
    sp, tp = _write(tmp_path, subjects, trials)
    tp.write_text(tp.read_text(encoding="utf-8").replace("\t", "    "), encoding="utf-8")
    with pytest.raises(InputError, match="column 'subject    trial"):
        load_sheets(sp, tp)


def test_a_subject_without_trials_is_warned_about_and_left_out(tmp_path, caplog):
    subjects, trials = _good()
    trials.pop(2)
    s, _ = load_sheets(*_write(tmp_path, subjects, trials))
    assert [x.subject for x in s] == ["s01"] and "vicon: no trial in trials.tsv; not run" in caplog.text


def _with_model(model: str, reference: str, foot_flat: str = ""):
    subjects, trials = _good()
    subjects[0] += ["model", "foot_flat"]
    subjects[1] += ["", ""]
    subjects[2] += [model, foot_flat]
    trials[0].append("reference")
    trials[1].append("")
    trials[2].append(reference)
    return subjects, trials


def test_a_cgm1_subject_with_a_reference_loads(tmp_path):
    s, t = load_sheets(*_write(tmp_path, *_with_model("cgm1", str(PIG / "Movement_trial.c3d"), "yes")))
    assert s[0].model == "bonepose" and s[1].model == "cgm1" and s[1].foot_flat == "yes"
    assert t[1].reference == PIG / "Movement_trial.c3d" and t[0].reference is None


@pytest.mark.parametrize(
    ("model", "reference", "foot_flat", "where", "message"),
    [
        ("bonepose", str(PIG / "Movement_trial.c3d"), "", "trials.tsv: row 3, column reference", "model cgm1"),
        ("cgm1", str(S01 / "subject01_walk1.trc"), "", "trials.tsv: row 3, column reference", "expected a .c3d"),
        ("bonepose", "", "yes", "subjects.tsv: row 3, column foot_flat", "the model must be cgm1"),
        ("opensim", "", "", "subjects.tsv: row 3, column model", "expected one of bonepose, cgm1"),
    ],
)
def test_a_reference_or_foot_flat_the_subjects_model_cannot_use_is_one_line(
    tmp_path, model, reference, foot_flat, where, message
):
    with pytest.raises(InputError) as e:
        load_sheets(*_write(tmp_path, *_with_model(model, reference, foot_flat)))
    assert where in str(e.value) and message in str(e.value) and "\n" not in str(e.value)


def _with_osim(osim: str, reference: str, setup: str):
    subjects, trials = _good()
    subjects[0] = [*subjects[0], "osim"]
    subjects[1] = [*subjects[1], osim]
    subjects[2] = [*subjects[2], ""]
    trials[0] = [*trials[0], "reference", "ik_setup"]
    trials[1] = [*trials[1], reference, setup]
    trials[2] = [*trials[2], "", ""]
    return subjects, trials


def test_a_subject_with_its_own_opensim_model_loads(tmp_path):
    s, t = load_sheets(*_write(tmp_path, *_with_osim(
        str(S01 / "subject01_simbody.osim"), str(S01 / "subject01_walk1_ik_reference.mot"),
        str(S01 / "subject01_Setup_IK.xml"))))  # fmt: skip
    assert s[0].osim == S01 / "subject01_simbody.osim" and s[1].osim is None
    assert t[0].reference.suffix == ".mot" and t[0].ik_setup == S01 / "subject01_Setup_IK.xml"


@pytest.mark.parametrize(
    ("osim", "reference", "setup", "where", "message"),
    [
        ("", str(S01 / "subject01_walk1_ik_reference.mot"), "", "row 2, column reference", "has no osim"),
        ("", "", str(S01 / "subject01_Setup_IK.xml"), "row 2, column ik_setup", "has none"),
        (str(S01 / "subject01_Setup_IK.xml"), "", "", "row 2, column osim", "expected an OpenSim model (.osim)"),
    ],
)
def test_an_opensim_reference_or_setup_without_the_model_is_one_line(tmp_path, osim, reference, setup, where, message):
    with pytest.raises(InputError) as e:
        load_sheets(*_write(tmp_path, *_with_osim(osim, reference, setup)))
    assert where in str(e.value) and message in str(e.value) and "\n" not in str(e.value)
