"""The catalogue of bad input: each case gives exit status 1 (or Snakemake's non-zero),
one message naming the file, field or marker and what was expected, no traceback,
and no output left behind."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from bonepose.cli import main
from bonepose.io import read_trc, write_trc
from bonepose.io.trial import MarkerTrial
from helpers import GAIT, MAPS, PIG, STATIC, WALK, run_cli, scratch_copy, snakemake, write_config


def reconstruct_cli(tmp_path, *, static=STATIC, trial=WALK, markers=GAIT, extra=()) -> tuple[int, str, Path]:
    """``bonepose reconstruct`` on the given inputs, into ``tmp_path/out``: (exit status, stderr, the out folder)."""
    out = tmp_path / "out"
    r = run_cli(
        "reconstruct",
        "--static",
        str(static),
        "--trial",
        str(trial),
        "--markers",
        str(markers),
        "--out",
        str(out),
        *extra,
    )
    return r.returncode, r.stderr, out


def assert_refused(rc: int, err: str, out: Path, *parts: str) -> None:
    assert rc == 1, err
    lines = [ln for ln in err.splitlines() if ln.startswith("bonepose: error:")]
    assert len(lines) == 1, err
    for p in parts:
        assert p in lines[0], (p, lines[0])
    assert "Traceback" not in err
    assert not out.exists() or not any(out.iterdir())


def _edit_trc(tmp_path: Path, src: Path, edit) -> Path:
    lines = src.read_text().splitlines()
    p = tmp_path / src.name
    p.write_text("\n".join(edit(lines)) + "\n")
    return p


# ---- TRC -------------------------------------------------------------------
TRC_CASES = {
    "truncated": (lambda L: L[:40], ["rows (truncated?)"]),
    "empty": (lambda L: [], ["expected 5 header lines"]),
    "wrong first line": (lambda L: ["XYZ"] + L[1:], ["line 1", "PathFileType"]),
    "missing header field": (
        lambda L: L[:1] + [L[1].replace("Units", "Unitz")] + L[2:],
        ["header field Units", "missing"],
    ),
    "unknown units": (lambda L: L[:2] + [L[2].replace("mm", "inch")] + L[3:], ["header field Units", "'inch'"]),
    "non-numeric cell": (lambda L: L[:9] + [L[9].replace("\t", "\tx1\t", 3)] + L[10:], ["line 10"]),
    "column count mismatch": (lambda L: L[:12] + ["\t".join(L[12].split("\t")[:-4])] + L[13:], ["line 13", "columns"]),
    "duplicated labels": (
        lambda L: L[:3] + [L[3].replace("L.ASIS", "R.ASIS")] + L[4:],
        ["duplicated marker labels: R.ASIS"],
    ),
    "NumMarkers mismatch": (
        lambda L: L[:2] + [L[2].replace("\t49\t", "\t48\t")] + L[3:],
        ["NumMarkers=48", "49 labels"],
    ),
    "zero rate": (lambda L: L[:2] + ["0.00" + L[2][5:]] + L[3:], ["DataRate", "positive"]),
}


@pytest.mark.parametrize("case", list(TRC_CASES))
def test_bad_static_trc(case, tmp_path):
    edit, parts = TRC_CASES[case]
    static = _edit_trc(tmp_path, STATIC, edit)
    rc, err, out = reconstruct_cli(tmp_path, static=static)
    assert_refused(rc, err, out, str(static), *parts)


def test_missing_file(tmp_path):
    rc, err, out = reconstruct_cli(tmp_path, trial=tmp_path / "gone.trc")
    assert_refused(rc, err, out, "gone.trc: file not found")


def test_unknown_trial_format(tmp_path):
    p = tmp_path / "walk.csv"
    p.write_text("a,b\n")
    rc, err, out = reconstruct_cli(tmp_path, trial=p)
    assert_refused(rc, err, out, "walk.csv", "expected .trc or .c3d")


def test_binary_file_as_trc(tmp_path):
    p = tmp_path / "bin.trc"
    p.write_bytes(bytes(range(256)) * 10)
    rc, err, out = reconstruct_cli(tmp_path, trial=p)
    assert_refused(rc, err, out, "bin.trc", "not a text TRC file")


# ---- C3D -------------------------------------------------------------------
def test_truncated_c3d(tmp_path):
    p = tmp_path / "cut.c3d"
    p.write_bytes((PIG / "Movement_trial.c3d").read_bytes()[:5000])
    rc, err, out = reconstruct_cli(
        tmp_path, static=PIG / "Static_trial.c3d", trial=p, markers=MAPS / "plugin_gait.yaml"
    )
    assert_refused(rc, err, out, "cut.c3d", "do not fit in the file")


def test_text_file_named_c3d(tmp_path):
    p = tmp_path / "fake.c3d"
    p.write_text("not a c3d\n" * 100)
    rc, err, out = reconstruct_cli(
        tmp_path, static=p, trial=PIG / "Movement_trial.c3d", markers=MAPS / "plugin_gait.yaml"
    )
    assert_refused(rc, err, out, "fake.c3d", "C3D")


def test_c3d_without_point_data(tmp_path):
    import ezc3d

    p = tmp_path / "empty.c3d"
    c = ezc3d.c3d()  # a valid C3D with analog data and no points
    c["parameters"]["POINT"]["RATE"]["value"] = [100.0]
    c["parameters"]["ANALOG"]["LABELS"]["value"] = ["a", "b"]
    c["parameters"]["ANALOG"]["RATE"]["value"] = [1000.0]
    c["data"]["analogs"] = np.zeros((1, 2, 10))
    c["data"]["points"] = np.zeros((4, 0, 1))
    c.write(str(p))
    rc, err, out = reconstruct_cli(
        tmp_path, static=PIG / "Static_trial.c3d", trial=p, markers=MAPS / "plugin_gait.yaml"
    )
    assert_refused(rc, err, out, "empty.c3d", "no point data")


# ---- marker maps -------------------------------------------------------------
MAP_CASES = {
    "not YAML": ("pelvis: [a, b\n", ["not a valid marker map", "line 2", "expected"]),
    "not a mapping": ("- a\n- b\n", ["expected a mapping at the top level"]),
    "unknown key": (None, ["colour", "unknown key"]),
    "missing pelvis landmark": (None, ["pelvis.landmarks.asis_l", "required landmark is missing"]),
    "width out of range": (None, ["right.thigh.width_m", "between 0.02 and 0.3"]),
    "duplicated cluster marker": (None, ["right.shank.cluster", "listed twice"]),
    "no side": (None, ["right/left", "at least one side"]),
}


def _map_text(case: str) -> str:
    text, _ = MAP_CASES[case]
    if text is not None:
        return text
    d = yaml.safe_load(GAIT.read_text())
    if case == "unknown key":
        d["colour"] = "red"
    elif case == "missing pelvis landmark":
        del d["pelvis"]["landmarks"]["asis_l"]
    elif case == "width out of range":
        d["right"]["thigh"]["width_m"] = 14.4
    elif case == "duplicated cluster marker":
        d["right"]["shank"]["cluster"].append(d["right"]["shank"]["cluster"][0])
    elif case == "no side":
        del d["right"], d["left"]
    return yaml.safe_dump(d)


@pytest.mark.parametrize("case", list(MAP_CASES))
def test_bad_marker_map(case, tmp_path):
    p = tmp_path / "map.yaml"
    p.write_text(_map_text(case))
    rc, err, out = reconstruct_cli(tmp_path, markers=p)
    assert_refused(rc, err, out, "map.yaml", *MAP_CASES[case][1])


def test_yaml_is_never_evaluated(tmp_path):
    p = tmp_path / "map.yaml"
    p.write_text("!!python/object/apply:os.system ['touch pwned']\n")
    rc, err, out = reconstruct_cli(tmp_path, markers=p)
    assert_refused(rc, err, out, "map.yaml", "not a valid marker map", "could not determine a constructor")
    assert not Path("pwned").exists()


# ---- geometry ----------------------------------------------------------------
def _trial_with(tmp_path: Path, src: Path, change) -> Path:
    t = read_trc(src)
    labels, pos = change(list(t.labels), t.positions.copy())
    p = tmp_path / src.name
    write_trc(p, MarkerTrial(tuple(labels), pos, t.rate_hz, t.time_s))
    return p


def test_static_missing_a_landmark(tmp_path):
    static = _trial_with(tmp_path, STATIC, lambda L, P: ([("X.Knee" if x == "R.Knee.Med" else x) for x in L], P))
    rc, err, out = reconstruct_cli(tmp_path, static=static)
    assert_refused(rc, err, out, "static-trial marker R.Knee.Med", "not in the file")


def test_static_with_an_all_nan_marker(tmp_path):
    def blank(L, P):
        P[:, L.index("R.ASIS")] = np.nan
        return L, P

    rc, err, out = reconstruct_cli(tmp_path, static=_trial_with(tmp_path, STATIC, blank))
    assert_refused(rc, err, out, "marker R.ASIS", "missing in every frame of the static trial")


def test_coincident_cluster_markers(tmp_path):
    def coincide(L, P):
        P[:, L.index("R.Thigh.Front")] = P[:, L.index("R.Thigh.Upper")]
        return L, P

    rc, err, out = reconstruct_cli(tmp_path, static=_trial_with(tmp_path, STATIC, coincide))
    assert_refused(rc, err, out, "markers R.Thigh.Upper and R.Thigh.Front", "coincide")


@pytest.mark.parametrize("method", ["som", "dm"])
def test_collinear_cluster_markers(method, tmp_path):
    def collinear(L, P):
        a, b = P[:, L.index("R.Shank.Upper")], P[:, L.index("R.Shank.Rear")]
        P[:, L.index("R.Shank.Front")] = 0.5 * (a + b)
        return L, P

    rc, err, out = reconstruct_cli(
        tmp_path, static=_trial_with(tmp_path, STATIC, collinear), extra=("--method", method)
    )
    assert_refused(rc, err, out, "segment shank_r", "collinear", f"{method.upper()} cannot define a frame")


def test_movement_trial_missing_a_cluster_marker(tmp_path):
    trial = _trial_with(tmp_path, WALK, lambda L, P: ([("Gone" if x == "L.Shank.Rear" else x) for x in L], P))
    rc, err, out = reconstruct_cli(tmp_path, trial=trial)
    assert_refused(rc, err, out, "movement-trial marker L.Shank.Rear", "not in the file")


def test_vsk_without_widths(tmp_path):
    p = tmp_path / "s.vsk"
    p.write_text(
        '<?xml version="1.0"?><KinematicModel><Parameters><StaticParameter NAME="Height" VALUE="1700"/></Parameters></KinematicModel>'
    )
    rc, err, out = reconstruct_cli(
        tmp_path,
        static=PIG / "Static_trial.c3d",
        trial=PIG / "Movement_trial.c3d",
        markers=MAPS / "plugin_gait.yaml",
        extra=("--vsk", str(p)),
    )
    assert_refused(rc, err, out, "s.vsk: RightKneeWidth", "missing")


def test_out_through_a_symlink_is_refused(tmp_path):
    target = tmp_path / "elsewhere"
    target.mkdir()
    link = tmp_path / "out"
    link.symlink_to(target)
    r = run_cli(
        "reconstruct", "--static", str(STATIC), "--trial", str(WALK), "--markers", str(GAIT), "--out", str(link)
    )
    rc, err = r.returncode, r.stderr
    assert rc == 1 and "is a symbolic link" in err and not any(target.iterdir())


def test_debug_shows_the_traceback(tmp_path):
    with pytest.raises(Exception, match="file not found"):
        main(
            [
                "--debug",
                "reconstruct",
                "--static",
                str(tmp_path / "gone.trc"),
                "--trial",
                str(WALK),
                "--markers",
                str(GAIT),
                "--out",
                str(tmp_path / "o"),
            ]
        )


# ---- config (through Snakemake) -----------------------------------------------
CONFIG_CASES = {
    "zero trials": (["--config", "trials=0"], "instance['trials']"),
    "wrong type": (["--config", "trials=twenty"], "'twenty' is not of type 'integer'"),
    "unknown key": (["--config", "colour=red"], "Additional properties are not allowed ('colour' was unexpected)"),
    "unknown method": (["--config", "methods=[dm,xyz]"], "instance['methods'][1]"),
    "negative seed": (["--config", "seed=-1"], "instance['seed']"),
    "too few frames": (lambda c: c["truth"].update(frames=2), "instance['truth']['frames']"),
    "no realdata block": (lambda c: c.pop("realdata"), "'realdata' is a required property"),
    "realdata without its trials": (lambda c: c["realdata"].pop("pig"), "'pig' is a required property"),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CONFIG_CASES))
def test_bad_config(case, tmp_path):
    d = scratch_copy(tmp_path / "w")
    args, key = CONFIG_CASES[case]
    if callable(args):
        write_config(d, args)
        args = []
    r = snakemake(d, "-n", *args)
    said = r.stdout + r.stderr  # a dry run reports on stdout
    assert r.returncode != 0 and key in said, said[-1500:]
    assert not (d / "results").exists()


@pytest.mark.slow
def test_marker_map_naming_labels_absent_from_the_data(tmp_path):
    d = scratch_copy(tmp_path / "w")
    mp = d / "src" / "bonepose" / "data" / "markermaps" / "paper_simulation.yaml"
    mp.write_text(mp.read_text().replace("R.Thigh.Rear", "R.Thigh.Back"))
    r = snakemake(d, "results/calibration/model.json")
    assert r.returncode != 0
    assert "static-trial marker R.Thigh.Back: not in the file" in r.stdout + r.stderr
    assert not (d / "results" / "calibration" / "model.json").exists()


@pytest.mark.slow
def test_walk_rate_differs_from_the_config(tmp_path):
    d = scratch_copy(tmp_path / "w")
    write_config(d, lambda c: c["data"].update(walk_rate_hz=100))
    r = snakemake(d, "results/truth/angles.csv")
    assert r.returncode != 0
    assert (
        "DataRate: the trial is sampled at 60 Hz; the experiment expects 100 Hz (walk_rate_hz)" in r.stdout + r.stderr
    )
    assert not (d / "results" / "truth").exists() or not any((d / "results" / "truth").iterdir())
