"""Rerun recordings, read back and checked against the numbers they show."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bonepose.angles import COMPONENTS, joint_angles
from bonepose.exceptions import InputError
from bonepose.experiment.metrics import dislocation
from bonepose.io.poses import read_markers, read_poses
from bonepose.io.tables import read_angle_table
from bonepose.methods import method_names, reconstruct
from bonepose.model import Model
from bonepose.viz.recording import MethodResult, Paths, read_recording, record_trial

RERUN = str(Path(sys.executable).with_name("rerun"))


def expected_entities(model, methods) -> set[str]:
    joints = [j for j, _a, _b in model.joints()]
    out = {Paths.TRUE_MARKERS, Paths.MEASURED_MARKERS, Paths.GOM_COST, Paths.GOM_ITERATIONS}
    for src in ["truth", *methods]:
        out |= {Paths.segment(src, s) for s in model.names}
        out |= {Paths.skeleton(src), Paths.joint_centres(src)}
        out |= {Paths.angle(j, c, src) for j in joints for c in COMPONENTS}
        if src != "truth":
            out |= {Paths.markers(src)} | {Paths.angle_error(j, c, src) for j in joints for c in COMPONENTS}
            out |= {Paths.dislocation(j, src) for j in joints}
        if src in ("dm", "som"):
            out.add(Paths.dislocation_lines(src))
    return out


@pytest.fixture(scope="module")
def recorded(tmp_path_factory, model, truth, trials):
    measured = trials[0].markers
    results = {}
    for m in method_names():
        rec = reconstruct(m, model, measured)
        results[m] = MethodResult(rec.poses, {"cost": rec.cost, "iterations": rec.iterations})
    path = tmp_path_factory.mktemp("rrd") / "trial01.rrd"
    kwargs = dict(
        recording_id="trial01",
        model=model,
        time_s=truth.time_s,
        truth=truth.poses,
        true_markers=truth.markers,
        measured_markers=measured,
        methods=results,
    )
    record_trial(path, **kwargs)
    return path, results, measured, kwargs


def test_every_entity_with_every_frame(recorded, model):
    path, results, _, _ = recorded
    data = read_recording(path)
    missing = expected_entities(model, list(results)) - set(data)
    assert not missing, sorted(missing)
    for entity, comps in data.items():
        if entity.startswith("/__") or entity == Paths.WORLD:  # properties; the static view coordinates
            continue
        temporal = [f for f, _v in comps.values() if f.size]
        assert temporal, f"{entity} has no per-frame data"
        for frames in temporal:
            np.testing.assert_array_equal(np.sort(frames), np.arange(47), err_msg=entity)


def test_values_equal_the_inputs(recorded, model, truth):
    path, results, measured, _ = recorded
    data = read_recording(path)
    f, v = data[Paths.MEASURED_MARKERS]["Points3D:positions"]
    np.testing.assert_allclose(np.asarray(v)[np.argsort(f)], measured, atol=1e-6)
    for m, res in results.items():
        for i, seg in enumerate(model.names):
            comps = data[Paths.segment(m, seg)]
            f, mats = comps["Transform3D:mat3x3"]
            R = np.asarray(mats).reshape(-1, 3, 3).transpose(0, 2, 1)  # stored column-major
            np.testing.assert_allclose(R[np.argsort(f)], res.poses.R[:, i], atol=1e-6)
            f, t = comps["Transform3D:translation"]
            np.testing.assert_allclose(np.asarray(t).reshape(-1, 3)[np.argsort(f)], res.poses.p[:, i], atol=1e-6)
        ang = joint_angles(model, res.poses)
        for j, a in ang.items():
            for k, c in enumerate(COMPONENTS):
                f, s = data[Paths.angle(j, c, m)]["Scalars:scalars"]
                np.testing.assert_allclose(np.asarray(s).ravel()[np.argsort(f)], np.degrees(a[:, k]), atol=1e-6)
        for j, d in dislocation(model, res.poses).items():
            f, s = data[Paths.dislocation(j, m)]["Scalars:scalars"]
            np.testing.assert_allclose(np.asarray(s).ravel()[np.argsort(f)], 100 * d, atol=1e-6)
    f, s = data[Paths.GOM_ITERATIONS]["Scalars:scalars"]
    np.testing.assert_array_equal(np.asarray(s).ravel()[np.argsort(f)], results["gom"].flags["iterations"])


def test_no_log_time_and_a_fixed_recording_id(recorded):
    import rerun as rr

    path = recorded[0]
    timelines = set()
    for chunk in rr.chunk.RrdReader(str(path)).stream():
        timelines |= set(chunk.timeline_names)
    assert timelines == {"frame", "time"}
    assert [r.recording_id for r in rr.chunk.RrdReader(str(path)).recordings()] == ["trial01"]


@pytest.mark.filterwarnings("ignore:RRD file has no footer")
def test_verify_passes_and_truncation_is_caught(recorded, tmp_path):
    path = recorded[0]
    assert subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True).returncode == 0
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(InputError, match="not a complete Rerun recording"):
        read_recording(cut)
    assert subprocess.run([RERUN, "rrd", "verify", str(cut)], capture_output=True).returncode != 0


def test_recording_again_compares_equal(recorded, tmp_path):
    path, _, _, kwargs = recorded
    again = tmp_path / "again.rrd"
    record_trial(again, **kwargs)
    r = subprocess.run([RERUN, "rrd", "compare", str(path), str(again)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]


def test_blueprint_is_saved_with_the_frame_timeline(recorded):
    """One blueprint, whose time panel is set to the ``frame`` timeline."""
    import rerun as rr

    reader = rr.chunk.RrdReader(str(recorded[0]))
    (bp,) = reader.blueprints()
    panels = [
        ch.to_record_batch().to_pydict() for ch in reader.stream(store=bp) if str(ch.entity_path) == "/time_panel"
    ]
    assert panels and all(p["TimePanelBlueprint:timeline"] == [["frame"]] for p in panels), panels


@pytest.mark.slow
def test_workflow_recordings_match_the_workflow_outputs(run_dir):
    r = run_dir / "results"
    model = Model.load(r / "calibration" / "model.json")
    methods = ["dm", "som", "ta", "ba", "gom"]
    rrds = sorted((r / "recordings").glob("trial*.rrd"))
    assert len(rrds) == 20
    for rrd in rrds:
        assert subprocess.run([RERUN, "rrd", "verify", str(rrd)], capture_output=True).returncode == 0, rrd
    for rrd in (rrds[0], rrds[-1]):
        trial = rrd.stem
        data = read_recording(rrd)
        assert not expected_entities(model, methods) - set(data)
        _, measured, _ = read_markers(r / "trials" / trial / "markers.parquet")
        f, v = data[Paths.MEASURED_MARKERS]["Points3D:positions"]
        np.testing.assert_allclose(np.asarray(v)[np.argsort(f)], measured, atol=1e-6)
        for m in methods:
            poses, _, _ = read_poses(r / "reconstructions" / m / f"{trial}.parquet")
            f, t = data[Paths.segment(m, "shank_r")]["Transform3D:translation"]
            np.testing.assert_allclose(np.asarray(t).reshape(-1, 3)[np.argsort(f)], poses.p[:, 2], atol=1e-6)
            csv = read_angle_table(r / "angles" / m / f"{trial}.csv", side="right")
            f, s = data[Paths.angle("knee_r", "flexion", m)]["Scalars:scalars"]
            np.testing.assert_allclose(np.asarray(s).ravel()[np.argsort(f)], csv["knee"][:, 0], atol=1e-6)


@pytest.mark.slow
def test_rerunning_the_record_rule_compares_equal(run_dir, tmp_path):
    from helpers import snakemake

    rrd = run_dir / "results" / "recordings" / "trial03.rrd"
    before = tmp_path / "before.rrd"
    before.write_bytes(rrd.read_bytes())
    res = snakemake(run_dir, "--forcerun", "record", "results/recordings/trial03.rrd")
    assert res.returncode == 0, res.stderr[-2000:]
    r = subprocess.run([RERUN, "rrd", "compare", str(before), str(rrd)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]


def _rerecorded(recorded, tmp_path, name: str, method_poses) -> Path:
    path, results, _, kwargs = recorded
    out = tmp_path / f"{name}.rrd"
    methods = dict(results)
    methods["gom"] = MethodResult(method_poses(results["gom"].poses), results["gom"].flags)
    record_trial(out, **(kwargs | {"methods": methods}))
    return out


def test_the_fingerprint_passes_a_last_digit_and_catches_a_real_change(recorded, tmp_path):
    """The regression check's recordings: a float64's last digit (as another processor gives it) passes, 1e-6 rad does not."""
    from bonepose._workflow.regression import fingerprint_differences, recording_digest, recording_fingerprint
    from bonepose.model import Poses

    path = recorded[0]
    base = recording_fingerprint(path)

    def nudged(scale: float):
        def f(p: Poses) -> Poses:
            R = p.R.copy()
            R[:, 1, 0, 1] = np.nextafter(R[:, 1, 0, 1], np.inf) if scale == 0 else R[:, 1, 0, 1] + scale
            return Poses(R, p.p.copy(), p.segments)

        return f

    ulp = _rerecorded(recorded, tmp_path, "ulp", nudged(0.0))
    assert recording_digest(ulp) != recording_digest(path)  # the exact hash sees a last digit
    assert fingerprint_differences("trial01", base, recording_fingerprint(ulp), 1e-9) == []
    real = _rerecorded(recorded, tmp_path, "real", nudged(1e-6))
    diffs = fingerprint_differences("trial01", base, recording_fingerprint(real), 1e-9)
    assert diffs and all(d.where.startswith("recording trial01.rrd /") for d in diffs)
    assert any("gom" in d.where and "thigh" in d.where for d in diffs), [d.where for d in diffs][:5]
