"""One trial pipeline: the options are checked once, the library and the command line share their defaults, and
one method name gives the same poses everywhere."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import bonepose.cli
from bonepose.calibration.hip_centre import DEFAULT_HIP_CENTRE, HipCentre
from bonepose.exceptions import InputError
from bonepose.lab.options import CGM1_OPTIONS, FLAGS, CalibrationOptions, OutputOptions, TrialInputs, TrialOptions
from helpers import MAPS, ROOT, run_cli

S01 = ROOT / "resources" / "opensim_subject01"
STATIC, WALK = S01 / "subject01_static.trc", S01 / "subject01_walk1.trc"


def _parser_defaults() -> dict:
    from bonepose.cli import build_parser

    a = build_parser().parse_args(["reconstruct", "--static", "s", "--trial", "t", "--markers", "m", "--out", "o"])
    return vars(a)


def test_the_command_lines_defaults_are_the_librarys():
    a = _parser_defaults()
    options, calibration = TrialOptions(), CalibrationOptions()
    for name in ("model", "method", "side", "vertical", "max_iter", "chunk_frames", "gom_sc_centres"):
        assert a[name] == getattr(options, name), name
    # --weighting is left unset by the parser, so that each model takes its own default: bonepose's GOM the
    # library's (trial_mean), an OpenSim model its setup's weights
    assert a["weighting"] is None
    assert TrialOptions(weighting=bonepose.cli.GOM_DEFAULT_WEIGHTING).weighting == options.weighting
    for name in ("progression", "events", "filter_hz", "fill_gaps"):
        assert a[name] == getattr(options, name), name
    assert a["feet"] == calibration.feet and a["functional_fallback"] == calibration.functional_fallback
    assert (a["knee_axis"], a["ankle_axis"]) == (calibration.knee, calibration.ankle)
    assert a["hip_centre"] == calibration.hip.method == HipCentre().method == DEFAULT_HIP_CENTRE
    assert (not a["no_report"], not a["no_recording"]) == (OutputOptions().report, OutputOptions().record)


def test_the_librarys_calibrate_places_the_hips_as_the_command_line_does():
    from bonepose.calibration.static import calibrate
    from bonepose.io import load_markermap, read_trc

    static, mmap = read_trc(STATIC), load_markermap("opensim_gait2354")
    assert (
        calibrate(static, mmap).meta["hip_joint_centre"]
        == calibrate(static, mmap, hip=HipCentre(DEFAULT_HIP_CENTRE)).meta["hip_joint_centre"]
    )


@pytest.mark.parametrize(
    "make, flag",
    [
        (lambda: TrialOptions(method="nope"), "--method"),
        (lambda: TrialOptions(method="pig"), "--method"),
        (lambda: TrialOptions(weighting="heavy"), "--weighting"),  # type: ignore[arg-type]
        (lambda: TrialOptions(side="middle"), "--side"),
        (lambda: TrialOptions(vertical="X"), "--vertical"),
        (lambda: TrialOptions(max_iter=0), "--max-iter"),
        (lambda: TrialOptions(max_iter=True), "--max-iter"),
        (lambda: TrialOptions(chunk_frames=10**9), "--chunk-frames"),
        (lambda: TrialOptions(fill_gaps=0), "--fill-gaps"),
        (lambda: TrialOptions(events="stairs"), "--events"),
        (lambda: TrialOptions(progression="up"), "--progression"),
        (lambda: TrialOptions(gom_sc_centres=("hip",)), "--gom-sc-centres"),
        (lambda: CalibrationOptions(feet="toes"), "--feet"),  # type: ignore[arg-type]
        (lambda: CalibrationOptions(knee="hinge"), "--knee-axis"),
        (lambda: CalibrationOptions(ankle="sara"), "--ankle-axis"),
        (lambda: CalibrationOptions(functional_fallback="given"), "--functional-fallback"),
        (lambda: TrialInputs(trial=WALK, markers="plugin_gait"), "--static"),
        (lambda: TrialInputs(trial=WALK, markers="plugin_gait", static=STATIC, calibrated=STATIC), "--static"),
        (lambda: TrialOptions(model="cgm1", method="som"), "--method"),
        (lambda: TrialOptions(model="cgm1", filter_hz=6.0), "--filter-hz"),
        (lambda: TrialOptions(model="cgm1", calibration=CalibrationOptions(feet="ball")), "--feet"),
        (lambda: TrialOptions(model="pig"), "--model"),
    ],
)
def test_a_bad_option_is_refused_when_made_naming_its_flag(make, flag):
    with pytest.raises(InputError) as e:
        make()
    assert flag in str(e.value) and "\n" not in str(e.value)


def test_every_option_cgm1_does_not_use_is_refused_with_it():
    """Derived from the options' own defaults, not from a list kept by hand: a new option is refused with CGM1 too."""
    changed = {
        "side": "right",
        "weighting": "equal",
        "chunk_frames": 7,
        "xtol": 1e-9,
        "progression": "+x",
        "events": "markers",
        "filter_hz": 6.0,
        "fill_gaps": 3,
    }
    names = {f.name for f in dataclasses.fields(TrialOptions)} - set(CGM1_OPTIONS) - {"calibration", "gom_sc_centres"}
    assert names == set(changed)
    for name, value in changed.items():
        with pytest.raises(InputError, match=FLAGS[name]):
            TrialOptions(model="cgm1", **{name: value})
    TrialOptions(model="cgm1", method="pig", vertical="Y", max_iter=7)  # what CGM1 does use


def test_gom_by_name_gives_the_same_poses_in_the_library_and_the_command_line(tmp_path: Path):
    """With an outlying marker: the method's policy (drop it, solve again) is the registry's, not the caller's."""
    from bonepose.calibration.static import calibrate
    from bonepose.io import load_markermap, read_trc
    from bonepose.io.poses import read_poses
    from bonepose.io.trc import write_trc
    from bonepose.methods import reconstruct

    walk = read_trc(WALK)
    k = walk.labels.index("R.Knee.Lat") if "R.Knee.Lat" in walk.labels else 10
    walk.positions[60:64, k] += [0.0, 0.15, 0.0]  # a ghost marker, 15 cm off for 4 frames
    write_trc(tmp_path / "walk.trc", walk)
    out = tmp_path / "out"
    r = run_cli(
        "reconstruct", "--static", str(STATIC), "--trial", str(tmp_path / "walk.trc"), "--markers",
        str(MAPS / "opensim_gait2354.yaml"), "--out", str(out), "--no-report", "--no-recording", "--method", "gom",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    cli, _, _ = read_poses(out / "poses.parquet")
    model = calibrate(read_trc(STATIC), load_markermap("opensim_gait2354"), ("right", "left"))
    lib = reconstruct("gom", model, read_trc(tmp_path / "walk.trc").select(list(model.marker_labels)))
    assert lib.extra["outliers"].any()
    np.testing.assert_allclose(lib.poses.R, cli.R, atol=1e-12)
    np.testing.assert_allclose(lib.poses.p, cli.p, atol=1e-12)
    kept = reconstruct("gom", model, read_trc(tmp_path / "walk.trc").select(list(model.marker_labels)), outliers="keep")
    assert np.abs(kept.poses.p - cli.p).max() > 1e-4  # the policy is what made them agree
