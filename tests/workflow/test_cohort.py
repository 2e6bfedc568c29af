"""The cohort: a subject calibrated once gives the same trial outputs as calibrating per trial, a recording made later equals
the one made in the run, the summaries are the means they say, the example is the same bytes each time, and the workflow
writes every documented output, stops on a bad sheet before any job, and is deterministic."""

import json
from pathlib import Path

import numpy as np
import pytest

from bonepose._workflow.regression import recording_digest
from bonepose.cohort.example import write_example
from bonepose.cohort.summary import kinematic_summary, subject_cycles, subject_spatiotemporal
from bonepose.exceptions import InputError
from bonepose.io.tables import read_table, write_csv
from bonepose.lab.options import CalibrationOptions, OutputOptions, TrialInputs, TrialOptions
from bonepose.lab.pipeline import CALIBRATION_OUTPUTS, OUTPUTS, calibrate_files, reconstruct_files
from bonepose.lab.write import record_files
from helpers import MAPS, ROOT, cohort_run, same_tree, scratch_copy

S01 = ROOT / "resources" / "opensim_subject01"
MAP = MAPS / "opensim_gait2354.yaml"


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    out = tmp_path_factory.mktemp("subject")
    calibrate_files(
        static=S01 / "subject01_static.trc", markers=MAP, out=out, calibration=CalibrationOptions(feet="ball")
    )
    return out


def test_a_calibrated_model_gives_the_trial_outputs_of_calibrating_with_the_trial(calibrated, tmp_path):
    assert sorted(p.name for p in calibrated.iterdir()) == sorted(CALIBRATION_OUTPUTS)
    info = json.loads((calibrated / "calibration.json").read_text())
    assert info["segments"] == ["pelvis", "thigh_r", "shank_r", "foot_r", "thigh_l", "shank_l", "foot_l"]
    reconstruct_files(
        TrialInputs(static=S01 / "subject01_static.trc", trial=S01 / "subject01_walk1.trc", markers=MAP),
        TrialOptions(calibration=CalibrationOptions(feet="ball")),
        out=tmp_path / "a",
        outputs=OutputOptions(report=False),
    )
    reconstruct_files(
        TrialInputs(calibrated=calibrated / "model.json", trial=S01 / "subject01_walk1.trc", markers=MAP),
        out=tmp_path / "b",
        outputs=OutputOptions(report=False, record=False, keep_markers=True),
    )
    assert not (tmp_path / "b" / "recording.rrd").exists() and (tmp_path / "b" / "markers.parquet").is_file()
    for name in OUTPUTS:
        if name not in ("recording.rrd", "summary.json") and not name.startswith("kinematics."):
            assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    # the recording made later, from the outputs, holds what the run's own holds
    record_files(tmp_path / "b", tmp_path / "b" / "recording.rrd")
    assert recording_digest(tmp_path / "a" / "recording.rrd") == recording_digest(tmp_path / "b" / "recording.rrd")


@pytest.mark.parametrize(
    "kwargs, where",
    [
        ({"calibration": CalibrationOptions(feet="ball")}, "--feet"),
        ({"calibration": CalibrationOptions(knee="sara")}, "--knee-axis"),
        ({"static": S01 / "subject01_static.trc"}, "--static"),
        ({"side": "right"}, "--side"),
        ({"method": "gom_sc"}, "--method"),
    ],
)
def test_a_calibrated_model_refuses_calibration_options(calibrated, tmp_path, kwargs, where):
    files = {k: kwargs.pop(k) for k in ("static",) if k in kwargs}
    with pytest.raises(InputError, match=where):
        reconstruct_files(
            TrialInputs(calibrated=calibrated / "model.json", trial=S01 / "subject01_walk1.trc", markers=MAP, **files),
            TrialOptions(**kwargs),
            out=tmp_path / "o",
            outputs=OutputOptions(report=False),
        )
    assert not (tmp_path / "o").exists()


def test_a_model_file_that_is_not_one_is_named(tmp_path):
    (tmp_path / "model.json").write_text('{"segments": 3}')
    with pytest.raises(InputError, match="not a bonepose model.json"):
        reconstruct_files(
            TrialInputs(calibrated=tmp_path / "model.json", trial=S01 / "subject01_walk1.trc", markers=MAP),
            out=tmp_path / "o",
            outputs=OutputOptions(report=False),
        )


def test_a_functional_calibration_needs_its_trial(tmp_path):
    from bonepose.calibration.hip_centre import HipCentre

    with pytest.raises(InputError, match="--functional"):
        calibrate_files(
            static=S01 / "subject01_static.trc",
            markers=MAP,
            out=tmp_path / "o",
            calibration=CalibrationOptions(hip=HipCentre("functional")),
        )


def _cycles_csv(folder: Path, curves: dict[tuple[str, int, str], np.ndarray]) -> None:
    rows: dict[str, list] = {
        c: [] for c in ("side", "cycle", "percent", "joint", "sagittal_deg", "frontal_deg", "transverse_deg")
    }
    for (side, cycle, joint), v in curves.items():
        rows["side"] += [side] * 101
        rows["cycle"] += [cycle] * 101
        rows["percent"] += np.linspace(0, 100, 101).tolist()
        rows["joint"] += [joint] * 101
        for k, c in enumerate(("sagittal", "frontal", "transverse")):
            rows[f"{c}_deg"] += v[:, k].tolist()
    folder.mkdir(parents=True)
    write_csv(folder / "cycles.csv", rows)


def test_the_subject_averages_are_means_over_every_cycle_of_a_condition(tmp_path, rng):
    a, b, c = (rng.normal(size=(101, 3)) for _ in range(3))
    _cycles_csv(tmp_path / "t1", {("right", 1, "knee"): a, ("right", 2, "knee"): b})
    _cycles_csv(tmp_path / "t2", {("right", 1, "knee"): c})
    _cycles_csv(tmp_path / "t3", {("right", 1, "knee"): 10 + a})
    t = subject_cycles(
        [("t1", "walk", tmp_path / "t1"), ("t2", "walk", tmp_path / "t2"), ("t3", "fast", tmp_path / "t3")]
    )
    walk = [k for k, cond in enumerate(t["condition"]) if cond == "walk"]
    np.testing.assert_allclose(np.asarray(t["sagittal_mean_deg"])[walk], (a + b + c)[:, 0] / 3, atol=1e-12)
    np.testing.assert_allclose(
        np.asarray(t["frontal_sd_deg"])[walk], np.std([a[:, 1], b[:, 1], c[:, 1]], axis=0, ddof=1), atol=1e-12
    )
    assert {t["cycles"][k] for k in walk} == {3} and {t["trials"][k] for k in walk} == {2}
    fast = [k for k, cond in enumerate(t["condition"]) if cond == "fast"]
    assert np.isnan(np.asarray(t["sagittal_sd_deg"])[fast]).all()  # one cycle: no SD
    s = kinematic_summary("s1", t)
    row = next(k for k in range(len(s["joint"])) if s["condition"][k] == "fast" and s["component"][k] == "transverse")
    assert s["max_deg"][row] == pytest.approx(10 + a[:, 2].max()) and s["range_deg"][row] == pytest.approx(
        np.ptp(a[:, 2])
    )
    assert s["max_at_pct"][row] == pytest.approx(float(np.argmax(a[:, 2])))


def test_the_subject_spatiotemporal_weights_trials_by_their_cycles(tmp_path):
    from bonepose.gait.cycles import SPATIOTEMPORAL_COLUMNS

    for name, cycles, stride in (("t1", 3, 1.0), ("t2", 1, 2.0)):
        (tmp_path / name).mkdir()
        row = {c: [float("nan")] * 2 for c in SPATIOTEMPORAL_COLUMNS}
        row["side"], row["cycles"], row["stride_time_s"] = ["right", "left"], [cycles, 0], [stride, float("nan")]
        write_csv(tmp_path / name / "spatiotemporal.csv", row)
    t = subject_spatiotemporal("s1", [("t1", "walk", tmp_path / "t1"), ("t2", "walk", tmp_path / "t2")])
    assert t["side"] == ["right", "left"] and t["cycles"] == [4, 0] and t["trials"] == [2, 0]
    assert t["stride_time_s"][0] == pytest.approx(1.25) and np.isnan(t["stride_time_s"][1])


def test_the_example_is_the_same_bytes_each_time(tmp_path):
    for d in ("a", "b"):
        write_example(tmp_path / d, subjects=2, trials=3, real=True, root=ROOT)
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*") if p.is_file())
    assert len(files) == 2 + 2 * 4
    for rel in files:
        assert (tmp_path / "a" / rel).read_bytes() == (tmp_path / "b" / rel).read_bytes(), rel
    trials = (tmp_path / "a" / "trials.tsv").read_text().splitlines()
    assert [r.split("\t")[3] for r in trials[1:]] == ["walk", "stairs", "walk", "walk", "fast", "walk", "walk", "fast"]


@pytest.mark.slow
def test_the_cohort_workflow_writes_every_output_once_and_the_same_bytes_on_one_core(tmp_path):
    a = scratch_copy(tmp_path / "a")
    r = cohort_run(a, "--cores", "2", "-q", subjects=1, trials=2, real=True)
    assert r.returncode == 0, r.stderr[-3000:]
    out = a / "results" / "cohort"
    for subject, trials, conditions in (
        ("subject01", ["walk1"], ["walk"]),
        ("vicon", ["stairs1"], ["stairs"]),
        ("synth001", ["walk1", "fast2"], ["walk", "fast"]),
    ):
        for t in trials:
            names = {p.name for p in (out / subject / t).iterdir()}
            cgm1 = {"cgm1", "conformance"} if subject == "vicon" else set()  # model cgm1, its own trial the reference
            cgm1 |= {"osim"} if subject == "subject01" else set()  # its own OpenSim model, OpenSim's IK the reference
            assert names == {f for f in OUTPUTS if not f.startswith("kinematics.")} | {"markers.parquet"} | cgm1, (
                subject,
                t,
                names,
            )
        for c in conditions:
            assert (out / subject / f"kinematics_{c}.png").stat().st_size > 10_000
    trials = read_table(out / "tables" / "trials.csv")
    assert len(trials["trial"]) == 4 and all(v == 0 for v in trials["frames_flagged"])
    conformance = read_table(out / "tables" / "conformance.csv")
    assert set(conformance["subject"]) == {"vicon"} and len(conformance["output"]) == 30
    assert max(conformance["max_abs_deg"]) < 1e-4 and (out / "figures" / "conformance.png").stat().st_size > 10_000
    osim = read_table(out / "tables" / "osim_conformance.csv")
    assert set(osim["subject"]) == {"subject01"} and "knee_angle_r" in osim["coordinate"]
    # against the shipped IK of an older OpenSim at its default accuracy (short of the optimum): within half a degree
    assert max(v for v, u in zip(osim["max_abs"], osim["unit"], strict=True) if u == "deg") < 0.5
    assert sorted(p.name for p in (out / "subject01" / "walk1" / "osim").iterdir()) == [
        "ik.mot", "marker_errors.csv", "osim_conformance.csv", "summary.json"]  # fmt: skip
    st = read_table(out / "tables" / "spatiotemporal.csv")
    speed = {
        (s, c): v
        for s, c, sd, v in zip(st["subject"], st["condition"], st["side"], st["walking_speed_m_per_s"], strict=True)
        if sd == "right"
    }
    assert (
        speed[("synth001", "fast")] > 1.1 * speed[("synth001", "walk")]
    )  # the fast trials were made 1.2-1.4 times as fast
    assert 0.9 < speed[("subject01", "walk")] < 1.3
    again = cohort_run(a, "--cores", "2", "-n", subjects=1, trials=2, real=True)
    assert "Nothing to be done" in again.stdout + again.stderr, again.stdout[-2000:]
    b = scratch_copy(tmp_path / "b")
    assert cohort_run(b, "--cores", "1", "-q", subjects=1, trials=2, real=True).returncode == 0
    same_tree(out, b / "results" / "cohort", at_least=50)


def _sheets(d: Path, subjects: list[list[str]], trials: list[list[str]]) -> None:
    folder = d / "results" / "cohort_example"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "subjects.tsv").write_text("".join("\t".join(r) + "\n" for r in subjects))
    (folder / "trials.tsv").write_text("".join("\t".join(r) + "\n" for r in trials))


@pytest.mark.slow
@pytest.mark.parametrize(
    "case, message",
    [
        (
            "missing file",
            "trials.tsv: row 3, column file: ../../resources/opensim_subject01/nothere.trc: file not found",
        ),
        ("duplicate trial", "trials.tsv: row 3, column trial: 'walk1' is listed twice for subject 's1'"),
        (
            "no static",
            "trials.tsv: row 3, column subject: 's2' has no row in subjects.tsv, so no static trial to calibrate from",
        ),
        ("unknown column", "subjects.tsv: column 'height': unknown"),
    ],
)
def test_a_bad_sheet_stops_the_workflow_before_any_job(tmp_path, case, message):
    import subprocess

    from helpers import SNAKEMAKE

    d = scratch_copy(tmp_path / "w")
    rel = "../../resources/opensim_subject01/"
    subjects = [
        ["subject", "static", "marker_map"],
        ["s1", rel + "subject01_static.trc", "../../src/bonepose/data/markermaps/opensim_gait2354.yaml"],
    ]
    trials = [
        ["subject", "trial", "file", "condition"],
        ["s1", "walk1", rel + "subject01_walk1.trc", "walk"],
        ["s1", "walk2", rel + "subject01_walk1.trc", "walk"],
    ]
    if case == "missing file":
        trials[2][2] = rel + "nothere.trc"
    elif case == "duplicate trial":
        trials[2][1] = "walk1"
    elif case == "no static":
        trials[2][0] = "s2"
    else:
        subjects[0].append("height")
        subjects[1].append("1.8")
    _sheets(d, subjects, trials)
    r = subprocess.run(
        [str(SNAKEMAKE), "--configfile", "config/cohort.yaml", "--cores", "1"],
        cwd=d,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode != 0
    assert f"bonepose: error: results/cohort_example/{message}" in r.stderr, r.stderr[-2000:]
    assert "Traceback" not in r.stderr
    assert not (d / "results" / "cohort").exists()


def test_the_sheets_json_schemas_accept_the_example_and_refuse_what_load_sheets_refuses(tmp_path):
    import pandas as pd
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    sheets = write_example(tmp_path / "ex", subjects=1, trials=2, root=ROOT)
    schemas = ROOT / "workflow" / "schemas"
    for sheet, name in zip(sheets, ("subjects", "trials"), strict=True):
        validate(pd.read_csv(sheet, sep="\t", dtype=str, keep_default_na=False), str(schemas / f"{name}.schema.yaml"))
    bad = pd.read_csv(sheets[0], sep="\t", dtype=str, keep_default_na=False).assign(height="1.8")
    with pytest.raises(WorkflowError):
        validate(bad, str(schemas / "subjects.schema.yaml"))
    bad = pd.read_csv(sheets[1], sep="\t", dtype=str, keep_default_na=False)
    bad.loc[0, "trial"] = "walk 1"
    with pytest.raises(WorkflowError):
        validate(bad, str(schemas / "trials.schema.yaml"))


def test_the_cohort_configs_options_and_its_results_folder_are_checked_before_any_job(tmp_path):
    """A method the registry does not hold is one line at parse time; a results folder that holds another pair of sheets'
    run is refused (the two runs' outputs would stand side by side)."""
    a = scratch_copy(tmp_path / "a")
    cfg = a / "config" / "cohort.yaml"
    text = cfg.read_text(encoding="utf-8")
    cfg.write_text(text.replace("  method: gom", "  method: gomx"), encoding="utf-8")
    r = cohort_run(a, "-n", subjects=1, trials=1)
    lines = [ln for ln in (r.stdout + r.stderr).splitlines() if ln.startswith("bonepose: error:")]
    assert r.returncode != 0 and len(lines) == 1 and "the cohort config: --method" in lines[0], r.stderr[-2000:]
    cfg.write_text(text, encoding="utf-8")
    owner = a / "results" / "cohort" / ".cohort_sheets"
    owner.parent.mkdir(parents=True)
    owner.write_text("/elsewhere/subjects.tsv\n/elsewhere/trials.tsv\n", encoding="utf-8")
    r = cohort_run(a, "-n", subjects=1, trials=1)
    lines = [ln for ln in (r.stdout + r.stderr).splitlines() if ln.startswith("bonepose: error:")]
    assert r.returncode != 0 and len(lines) == 1 and "holds the run of other sheets" in lines[0], r.stderr[-2000:]
