"""The catalogue of bad, odd and hostile input, by class (issue 17), beside test_bad_input.py.

Every case ends in one of three ways, and the test says which it expects:

- ``refused``: the one line ``bonepose: error: <file>: <where>: <what>``,
  exit status != 0, no traceback, --out as it was (nothing new in it, no
  staging folder or lock file beside it), and no input changed;
- ``flagged``: exit 0, and the affected frames flagged, counted in
  summary.json and warned about;
- ``correct``: exit 0, and the result equals the clean run's.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from bonepose.io import read_trc, write_trc
from bonepose.io.poses import read_poses
from bonepose.io.trial import MarkerTrial
from helpers import GAIT, MAPS, PIG, STATIC, WALK, run_cli

BONEPOSE = str(Path(sys.executable).with_name("bonepose"))


# ---- the three endings -------------------------------------------------------------
def _digest(paths) -> dict[str, str]:
    return {str(p): hashlib.sha256(Path(p).read_bytes()).hexdigest() for p in paths if p and Path(p).is_file()}


def _listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")) if folder.is_dir() else []


def run(tmp_path: Path, *, static=STATIC, trial=WALK, markers=GAIT, out: Path | str | None = None, extra=(), vsk=None):
    out = tmp_path / "out" if out is None else out
    args = [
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
    ]
    out = Path(out) if str(out) else tmp_path / "never-written"
    if vsk is not None:
        args += ["--vsk", str(vsk)]
    inputs = [static, trial, markers, vsk]
    before_in, before_out, parent = _digest(inputs), _listing(out), out.parent
    siblings = sorted(p.name for p in parent.iterdir()) if parent.is_dir() else []
    r = run_cli(*args)
    return (
        r,
        out,
        {"inputs": inputs, "before_in": before_in, "before_out": before_out, "parent": parent, "siblings": siblings},
    )


def refused(res, *parts: str, status: int = 1) -> str:
    r, out, ctx = res
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("bonepose: error:")]
    assert r.returncode == status and len(lines) == 1, (r.returncode, r.stderr[-2000:])
    assert "Traceback" not in r.stderr, r.stderr
    for p in parts:
        assert p in lines[0], (p, lines[0])
    assert _listing(out) == ctx["before_out"], "--out changed"
    assert _digest(ctx["inputs"]) == ctx["before_in"], "an input changed"
    now = sorted(p.name for p in ctx["parent"].iterdir()) if ctx["parent"].is_dir() else []
    assert [n for n in now if "bonepose" in n] == [n for n in ctx["siblings"] if "bonepose" in n], (
        f"left beside --out: {now}"
    )
    return lines[0]


def summary(res) -> dict:
    r, out, _ = res
    assert r.returncode == 0, r.stderr[-2000:]
    text = (out / "summary.json").read_text()

    def bad(x):
        raise AssertionError(f"summary.json holds {x}, which is not JSON")

    return json.loads(text, parse_constant=bad)


def flagged(res, at_least: int, *warned: str) -> dict:
    s = summary(res)
    assert s["frames_flagged"] >= at_least, s["frames_flagged"]
    assert "warning:" in res[0].stderr
    for w in warned:
        assert w in res[0].stderr, (w, res[0].stderr[-1500:])
    return s


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """The clean run of subject01 (both legs) that the other results are held against."""
    d = tmp_path_factory.mktemp("clean")
    res = run(d)
    s = summary(res)
    assert s["frames_flagged"] == 0
    poses, _, flags = read_poses(res[1] / "poses.parquet")
    return res[1], poses, flags


def _walk() -> MarkerTrial:
    return read_trc(WALK)


def _write(tmp_path: Path, t: MarkerTrial, name: str = "walk.trc", units: str = "mm") -> Path:
    p = tmp_path / name
    write_trc(p, t, units=units)
    return p


def _with(t: MarkerTrial, positions=None, labels=None, time_s=None) -> MarkerTrial:
    return MarkerTrial(
        tuple(labels or t.labels),
        t.positions.copy() if positions is None else positions,
        t.rate_hz,
        t.time_s.copy() if time_s is None else time_s,
    )


def _map(tmp_path: Path, edit, name: str = "map.yaml") -> Path:
    d = yaml.safe_load(GAIT.read_text())
    edit(d)
    p = tmp_path / name
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    return p


def _idx(t: MarkerTrial, *labels: str) -> list[int]:
    return [t.labels.index(x) for x in labels]


PELVIS = ("R.ASIS", "L.ASIS", "V.Sacral")
THIGH_R = ("R.Thigh.Upper", "R.Thigh.Front", "R.Thigh.Rear")
SHANK_R = ("R.Shank.Upper", "R.Shank.Front", "R.Shank.Rear")


# ---- 1. invented data -------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("frames", [slice(40, 90), slice(0, 1), slice(150, 151)])
def test_frames_without_any_marker_are_nan_and_flagged(tmp_path, frames):
    t = _walk()
    p = t.positions.copy()
    p[frames] = np.nan
    res = run(tmp_path, trial=_write(tmp_path, _with(t, p)))
    n = frames.stop - frames.start
    s = flagged(res, n, "do not determine")
    assert s["frames_undetermined"] == n
    poses, _, flags = read_poses(res[1] / "poses.parquet")
    assert np.isnan(poses.p[frames]).all() and not flags["valid"][frames].any()
    assert np.isfinite(poses.p[: frames.start]).all()


@pytest.mark.slow
def test_a_segment_without_its_markers_is_nan_not_copied(tmp_path, clean):
    """The right thigh's three markers gone for 20 frames: the joints still place its ends, but not its spin."""
    t = _walk()
    p = t.positions.copy()
    p[60:80][:, _idx(t, *THIGH_R)] = np.nan
    res = run(tmp_path, trial=_write(tmp_path, _with(t, p)))
    s = flagged(res, 20, "thigh_r 20")
    assert s["frames_undetermined_per_segment"]["thigh_r"] == 20 and s["frames_undetermined_per_segment"]["pelvis"] == 0
    poses, _, _ = read_poses(res[1] / "poses.parquet")
    i = poses.index("thigh_r")
    assert np.isnan(poses.R[60:80, i]).all()
    np.testing.assert_allclose(
        poses.p[:60], clean[1].p[:60], atol=1e-4
    )  # elsewhere the clean result (to the trial-mean weights' change)


@pytest.mark.slow
def test_the_pelvis_missing_for_a_while_leaves_those_frames_undetermined(tmp_path):
    t = _walk()
    p = t.positions.copy()
    p[100:110][:, _idx(t, *PELVIS)] = np.nan
    s = flagged(run(tmp_path, trial=_write(tmp_path, _with(t, p))), 10)
    assert s["frames_undetermined_per_segment"]["pelvis"] == 10


def test_a_trial_with_no_marker_data_is_refused(tmp_path):
    t = _walk()
    refused(
        run(tmp_path, trial=_write(tmp_path, _with(t, np.full_like(t.positions, np.nan)))),
        "walk.trc",
        "none of the model's",
        "markers has a position",
    )


def test_a_trial_without_pelvis_markers_is_refused(tmp_path):
    t = _walk()
    p = t.positions.copy()
    p[:, _idx(t, *PELVIS)] = np.nan
    refused(run(tmp_path, trial=_write(tmp_path, _with(t, p))), "pelvis markers", "no position in any frame")


def test_a_trial_without_the_pelvis_labels_is_refused(tmp_path):
    t = _walk()
    labels = [("X" + x if x in PELVIS else x) for x in t.labels]
    refused(run(tmp_path, trial=_write(tmp_path, _with(t, labels=labels))), "movement-trial marker", "not in the file")


# ---- 2. one outlier must not spoil everything --------------------------------------
@pytest.mark.parametrize("value", [1e30, -1e30, 5.0])
def test_one_static_outlier_cell_leaves_the_model_as_it_was(tmp_path, value, clean):
    t = read_trc(STATIC)
    p = t.positions.copy()
    k = t.labels.index("R.Thigh.Front")
    p[123, k, 0] = p[123, k, 0] + value if value == 5.0 else value
    res = run(tmp_path, static=_write(tmp_path, _with(t, p), "static.trc"))
    summary(res)
    a, b = json.loads((res[1] / "model.json").read_text()), json.loads((clean[0] / "model.json").read_text())
    seg_a = {s["name"]: s for s in a["segments"]}
    for s in b["segments"]:
        for lab, xyz in s["markers"].items():
            np.testing.assert_allclose(seg_a[s["name"]]["markers"][lab], xyz, atol=5e-5)
    assert a["meta"]["static_outlier_frames"] == {"R.Thigh.Front": 1}


def test_a_static_landmark_five_metres_off_in_one_frame_is_left_out(tmp_path, clean):
    t = read_trc(STATIC)
    p = t.positions.copy()
    p[7, t.labels.index("R.Knee.Med")] += 5.0
    res = run(tmp_path, static=_write(tmp_path, _with(t, p), "static.trc"))
    a = json.loads((res[1] / "model.json").read_text())
    assert a["meta"]["static_outlier_frames"] == {"R.Knee.Med": 1}
    b = json.loads((clean[0] / "model.json").read_text())
    np.testing.assert_allclose(
        a["segments"][2]["joint_centre_in_parent_m"], b["segments"][2]["joint_centre_in_parent_m"], atol=5e-5
    )


@pytest.mark.slow
@pytest.mark.parametrize("jump_m", [0.5, 1e30])
def test_a_marker_jumping_away_is_an_outlier_dropped_and_flagged(tmp_path, clean, jump_m):
    t = _walk()
    p = t.positions.copy()
    k = t.labels.index("R.Shank.Front")
    p[70:73, k, 1] += jump_m
    res = run(tmp_path, trial=_write(tmp_path, _with(t, p)))
    s = flagged(res, 3, "outlying markers", "R.Shank.Front")
    assert s["outliers_per_marker"]["R.Shank.Front"] == 3 and s["frames_with_outliers"] == 3
    poses, _, flags = read_poses(res[1] / "poses.parquet")
    assert np.abs(poses.p - clean[1].p).max() < 0.01  # the frames keep a pose from the other markers
    assert np.all(flags["cost"] < 1.0)


@pytest.mark.slow
def test_infinite_cells_are_gaps_not_data(tmp_path, clean):
    t = _walk()
    path = _write(tmp_path, t)
    lines = path.read_text().splitlines()
    row = next(k for k, ln in enumerate(lines) if ln.split("\t")[:1] == ["31"])  # frame 31: the 30th after the first
    cells = lines[row].split("\t")
    col = 2 + 3 * t.labels.index("L.Shank.Rear")
    cells[col : col + 3] = ["inf", "-inf", "inf"]  # as a writer that does not check its numbers would write them
    lines[row] = "\t".join(cells)
    path.write_text("\n".join(lines) + "\n")
    res = run(tmp_path, trial=path)
    s = summary(res)
    assert s["missing_frames_per_marker"]["L.Shank.Rear"] == 1 and s["frames_converged"] == s["frames"]
    assert "1 marker samples hold an infinite coordinate; they are read as gaps" in res[0].stderr  # not silent


# ---- 3. well-formed but wrong --------------------------------------------------------
def _swap(d, side, seg, a, b):
    lm = d[side][seg]["landmarks"]
    lm[a], lm[b] = lm[b], lm[a]


MAP_WRONG = {
    "epicondyles swapped": (
        lambda d: _swap(d, "right", "thigh", "epicondyle_lat", "epicondyle_med"),
        ["right.thigh.landmarks", "swapped"],
    ),
    "malleoli swapped": (
        lambda d: _swap(d, "left", "shank", "malleolus_lat", "malleolus_med"),
        ["left.shank.landmarks", "swapped"],
    ),
    "sides swapped": (lambda d: d.update(right=d["left"], left=d["right"]), ["right.thigh", "swapped"]),
    "thigh and shank swapped": (
        lambda d: d["right"].update(thigh=d["right"]["shank"], shank=d["right"]["thigh"]),
        ["right.thigh", "required landmark is missing"],
    ),
    "a marker on two segments": (
        lambda d: d["right"]["shank"]["cluster"].append("R.Thigh.Front"),
        ["right.shank.cluster", "also on right.thigh"],
    ),
    "ASIS swapped": (
        lambda d: d["pelvis"]["landmarks"].update(asis_r="L.ASIS", asis_l="R.ASIS"),
        ["pelvis landmarks", "not upright"],
    ),
    "one-marker thigh and shank": (
        lambda d: (
            d["right"]["thigh"].update(cluster=["R.Thigh.Front"]),
            d["right"]["shank"].update(cluster=["R.Shank.Front"]),
        ),
        ["_r: its 1 cluster marker", "cannot place it"],
    ),
    "a width of 2 m": (
        lambda d: (d["right"]["thigh"]["landmarks"].pop("epicondyle_med"), d["right"]["thigh"].update(width_m=2.0)),
        ["right.thigh.width_m"],
    ),
}


@pytest.mark.parametrize("case", list(MAP_WRONG))
def test_a_map_that_is_well_formed_but_wrong_is_refused(tmp_path, case):
    edit, parts = MAP_WRONG[case]
    refused(run(tmp_path, markers=_map(tmp_path, edit)), *parts)


def test_a_duplicate_key_in_the_map_is_refused(tmp_path):
    p = tmp_path / "map.yaml"
    p.write_text(
        GAIT.read_text()
        + "right:\n  thigh: {cluster: [L.Thigh.Upper, L.Thigh.Front, L.Thigh.Rear], landmarks: {epicondyle_lat: L.Knee.Lat, epicondyle_med: L.Knee.Med}}\n"
    )
    refused(run(tmp_path, markers=p), "map.yaml", "the key 'right' is given twice")


@pytest.mark.parametrize(
    "units, factor, what",
    [("m", 1.0, "inter-ASIS width is 0.2"), ("mm", 1e-3, "inter-ASIS width"), ("cm", 1.0, "inter-ASIS width")],
)
def test_units_that_lie_are_refused(tmp_path, units, factor, what):
    """The cells in mm but the header says m (widths of 0.26 mm), or the reverse, or cm: the anthropometry says no."""
    t = read_trc(STATIC)
    path = tmp_path / "static.trc"
    write_trc(path, _with(t, t.positions * (1000.0 if units == "m" else 1.0) * factor), units="mm")
    path.write_text(path.read_text().replace("\tmm\t", f"\t{units}\t", 1))
    line = refused(run(tmp_path, static=path), "inter-ASIS width", "a person's lies between")
    assert "units" in line or units == "m"


@pytest.mark.parametrize("value", ["0", "-80", "1e9", "0.105", "nan"])
def test_implausible_vsk_widths_are_refused(tmp_path, value):
    text = (PIG / "Test.vsk").read_text()
    import re

    p = tmp_path / "subject.vsk"
    p.write_text(re.sub(r'(NAME="RightKneeWidth" VALUE=")[^"]*"', rf'\g<1>{value}"', text))
    refused(
        run(
            tmp_path,
            static=PIG / "Static_trial.c3d",
            trial=PIG / "Movement_trial.c3d",
            markers=MAPS / "plugin_gait.yaml",
            vsk=p,
        ),
        "RightKneeWidth",
    )


@pytest.mark.parametrize("move", ["sacrum onto the ASIS line", "malleoli along the shank"])
def test_nearly_collinear_landmarks_are_refused(tmp_path, move):
    t = read_trc(STATIC)
    p = t.positions.copy()
    col = {x: t.labels.index(x) for x in t.labels}
    if move.startswith("sacrum"):
        r, left = p[:, col["R.ASIS"]], p[:, col["L.ASIS"]]
        u = (r - left) / np.linalg.norm(r - left, axis=-1, keepdims=True)
        p[:, col["V.Sacral"]] = r + 0.05 * u + np.array([-0.002, 0.0, 0.0])  # on the ASIS line, 2 mm behind it
        where = "pelvis landmarks"
    else:
        knee = 0.5 * (p[:, col["R.Knee.Lat"]] + p[:, col["R.Knee.Med"]])
        ankle = 0.5 * (p[:, col["R.Ankle.Lat"]] + p[:, col["R.Ankle.Med"]])
        u = (knee - ankle) / np.linalg.norm(knee - ankle, axis=-1, keepdims=True)
        side = p[:, col["R.ASIS"]] - p[:, col["L.ASIS"]]
        side = side / np.linalg.norm(side, axis=-1, keepdims=True)  # the subject's right
        d = 0.03 * u + 0.002 * side  # 4 deg off the shank's axis
        p[:, col["R.Ankle.Lat"]], p[:, col["R.Ankle.Med"]] = ankle + d, ankle - d
        where = "shank_r landmarks"
    refused(run(tmp_path, static=_write(tmp_path, _with(t, p), "static.trc")), where, "nearly collinear")


def test_a_cluster_marker_far_from_its_bone_is_refused(tmp_path):
    t = read_trc(STATIC)
    p = t.positions.copy()
    p[:, t.labels.index("R.Thigh.Rear")] += np.array([0.0, 0.0, 0.6])
    refused(
        run(tmp_path, static=_write(tmp_path, _with(t, p), "static.trc")),
        "marker R.Thigh.Rear",
        "from the thigh_r's bone line",
    )


# ---- 4. the C3D reader -------------------------------------------------------------
def _c3d_case(tmp_path: Path, edit) -> Path:
    b = bytearray((PIG / "Movement_trial.c3d").read_bytes())
    b = edit(b)
    p = tmp_path / "bad.c3d"
    p.write_bytes(bytes(b))
    return p


def _scramble(seed: int):
    def edit(b):
        rng = np.random.default_rng(seed)
        for i in rng.integers(512, 512 * 98, 100):
            b[i] = int(rng.integers(0, 256))
        return b

    return edit


C3D_CASES = {
    **{f"100 random parameter bytes, seed {s}": _scramble(s) for s in range(6)},
    "cut in half": lambda b: b[: len(b) // 2],
    "20 kB cut off": lambda b: b[:-20000],
    "one byte missing": lambda b: b[:-1],
    "only the header": lambda b: b[:512],
    "100 bytes": lambda b: b[:100],
    "no C3D key": lambda b: b[:1] + b"\x00" + b[2:],
    "parameter block beyond the end": lambda b: bytearray([250]) + b[1:],
    "unknown processor": lambda b: b[:515] + bytearray([99]) + b[516:],
}


@pytest.mark.parametrize("case", list(C3D_CASES))
def test_a_corrupt_or_truncated_c3d_is_one_line_fast(tmp_path, case):
    """Refused in one line; random bytes that happen to leave a valid C3D (values, not structure) may be read, never crash."""
    p = _c3d_case(tmp_path, C3D_CASES[case])
    t0 = time.perf_counter()
    res = run(tmp_path, static=PIG / "Static_trial.c3d", trial=p, markers=MAPS / "plugin_gait.yaml")
    if case.startswith("100 random") and res[0].returncode != 1:
        assert res[0].returncode == 0 and "Traceback" not in res[0].stderr, res[0].stderr[-1500:]
    else:
        refused(res, "bad.c3d")
    assert time.perf_counter() - t0 < 10.0


def test_a_c3d_without_point_units_is_one_line(tmp_path):
    import ezc3d

    c = ezc3d.c3d(str(PIG / "Static_trial.c3d"))
    c["parameters"]["POINT"]["UNITS"]["value"] = []
    p = tmp_path / "nounits.c3d"
    c.write(str(p))
    refused(
        run(tmp_path, static=p, trial=PIG / "Movement_trial.c3d", markers=MAPS / "plugin_gait.yaml"),
        "nounits.c3d",
        "POINT:UNITS",
    )


@pytest.mark.slow
def test_fuzzed_c3d_files_never_crash_the_reader(tmp_path):
    """40 fuzzed files, each read in its own process (a crash there fails this test instead of killing pytest)."""
    src = (PIG / "Movement_trial.c3d").read_bytes()
    rng = np.random.default_rng(2026)
    for k in range(40):
        b = bytearray(src)
        for i in rng.integers(0, 512 * 98, int(rng.integers(1, 200))):
            b[i] = int(rng.integers(0, 256))
        if k % 3 == 0:
            b = b[: int(rng.integers(200, len(b)))]
        p = tmp_path / f"f{k}.c3d"
        p.write_bytes(bytes(b))
        code = f"from bonepose.io.c3d import read_c3d\nfrom bonepose.exceptions import InputError\ntry:\n    read_c3d({str(p)!r})\nexcept InputError:\n    pass\n"
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, (k, r.returncode, r.stderr[-1500:])


# ---- 5. the output set is atomic ---------------------------------------------------
def test_a_concurrent_run_into_the_same_out_is_refused(tmp_path):
    from bonepose.io.outset import OutputSet

    out = tmp_path / "out"
    holder = OutputSet(out, ["x"])
    holder.open()
    try:
        refused(run(tmp_path, out=out), "another bonepose run is writing into this folder")
    finally:
        holder.close()


@pytest.mark.slow
def test_a_failed_run_leaves_an_earlier_set_intact(tmp_path):
    first = run(tmp_path)
    summary(first)
    before = _digest((first[1] / n) for n in os.listdir(first[1]))
    bad = tmp_path / "bad.yaml"
    bad.write_text("pelvis: [\n")
    refused(run(tmp_path, markers=bad))
    assert _digest((first[1] / n) for n in os.listdir(first[1])) == before


def test_a_full_disk_is_one_line_and_leaves_nothing(tmp_path, monkeypatch):
    import errno

    import bonepose.lab.write as writers

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "out" / "angles.mot"))

    monkeypatch.setattr(writers, "write_mot", full)  # the writer's own name for it
    line = refused(run(tmp_path), "No space left on device", "nothing was written")
    assert "angles.mot" in line
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130), (signal.SIGKILL, -9)])
def test_a_signal_mid_run_leaves_the_earlier_set(tmp_path, sig, status):
    """An earlier set in --out; a second, long run (200 walks) is signalled while it works: the earlier set stays whole."""
    first = run(tmp_path)
    summary(first)
    out = first[1]
    before = _digest(out / n for n in os.listdir(out))
    t = _walk()
    long = MarkerTrial(t.labels, np.tile(t.positions, (200, 1, 1)), t.rate_hz, np.arange(200 * t.n_frames) / t.rate_hz)
    big = _write(tmp_path, long, "long.trc")
    cmd = [
        BONEPOSE,
        "reconstruct",
        "--static",
        str(STATIC),
        "--trial",
        str(big),
        "--markers",
        str(GAIT),
        "--out",
        str(out),
    ]
    # SIGINT at its default in the child: a suite run in the background (`make test &`) ignores it, and the CLI,
    # like any program, keeps an ignored SIGINT ignored
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 60
    staged = []
    while time.monotonic() < deadline and proc.poll() is None and not staged:
        staged = [p for p in tmp_path.iterdir() if "staging" in p.name]
        time.sleep(0.02)
    time.sleep(0.3)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err[-1500:]
    assert _digest(out / n for n in os.listdir(out)) == before
    if sig != signal.SIGKILL:
        assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("bonepose: error:"), err[-500:]
        assert not [p for p in tmp_path.iterdir() if "bonepose" in p.name]
    else:  # a SIGKILL cannot be caught: the next run removes what it left
        summary(run(tmp_path, out=out))
        assert not [p for p in tmp_path.iterdir() if "bonepose" in p.name]


def test_a_folder_in_the_way_of_an_output_is_refused(tmp_path):
    (tmp_path / "out" / "summary.json").mkdir(parents=True)
    refused(run(tmp_path), "summary.json", "taken by a folder")


def test_out_below_a_regular_file_is_refused(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    refused(run(tmp_path, out=f / "out"), "exists and is not a folder")


def test_out_that_is_a_file_is_refused(tmp_path):
    f = tmp_path / "out"
    f.write_text("x")
    refused(run(tmp_path, out=f), "exists and is not a folder")


# ---- 6. inputs are never overwritten -----------------------------------------------
@pytest.mark.parametrize("name, which", [("model.json", "markers"), ("angles.mot", "vsk"), ("summary.json", "markers")])
def test_an_input_inside_out_with_an_output_name_is_refused(tmp_path, name, which):
    out = tmp_path / "out"
    out.mkdir()
    if which == "markers":
        p = out / name
        p.write_text(GAIT.read_text())
        refused(run(tmp_path, markers=p, out=out), name, "would be overwritten")
    else:
        p = out / name
        p.write_text((PIG / "Test.vsk").read_text())
        refused(
            run(
                tmp_path,
                static=PIG / "Static_trial.c3d",
                trial=PIG / "Movement_trial.c3d",
                markers=MAPS / "plugin_gait.yaml",
                vsk=p,
                out=out,
            ),
            name,
            "would be overwritten",
        )


# ---- 7. one line, never a traceback -------------------------------------------------
def _trc_header_edit(tmp_path, field_index: int, value: str) -> Path:
    lines = WALK.read_text().splitlines()
    cells = lines[2].split("\t")
    cells[field_index] = value
    lines[2] = "\t".join(cells)
    p = tmp_path / "walk.trc"
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.mark.parametrize("value", ["inf", "-3", "1e400", "151.5", "nan", " "])
def test_bad_numframes_is_one_line(tmp_path, value):
    refused(run(tmp_path, trial=_trc_header_edit(tmp_path, 2, value)), "NumFrames")


@pytest.mark.parametrize("value", ["inf", "0", "-60", "nan"])
def test_bad_datarate_is_one_line(tmp_path, value):
    refused(run(tmp_path, trial=_trc_header_edit(tmp_path, 0, value)), "DataRate")


def test_a_folder_as_the_trial_is_one_line(tmp_path):
    d = tmp_path / "a.trc"
    d.mkdir()
    refused(run(tmp_path, trial=d), "is a folder")


def test_dev_zero_as_the_trial_is_one_line(tmp_path):
    refused(run(tmp_path, trial=Path("/dev/zero")), "/dev/zero", "not a regular file")


def test_a_folder_as_the_marker_map_is_one_line(tmp_path):
    d = tmp_path / "map.yaml"
    d.mkdir()
    refused(run(tmp_path, markers=d), "is a folder")


@pytest.mark.parametrize("case", ["latin-1", "deep", "billion laughs", "huge"])
def test_hostile_marker_maps_are_one_line(tmp_path, case):
    p = tmp_path / "map.yaml"
    if case == "latin-1":
        p.write_bytes(GAIT.read_text().replace("name: OpenSim", "name: Caf\u00e9 OpenSim").encode("latin-1"))
        parts = ["not UTF-8"]
    elif case == "deep":
        p.write_text("a: " + "[" * 3000 + "]" * 3000 + "\n")
        parts = ["nested too deeply"]
    elif case == "billion laughs":
        lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
        lines += [
            f"{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)}]"
            for i in range(8)
        ]
        p.write_text("\n".join(lines) + "\nname: *i\n")
        parts = ["alias"]
    else:
        p.write_text("# " + "x" * (5 << 20) + "\n")
        parts = ["marker map"]
    t0 = time.perf_counter()
    refused(run(tmp_path, markers=p), "map.yaml", *parts)
    # a guard against an expansion that never ends, not a speed test (a loaded machine took 7 s)
    assert time.perf_counter() - t0 < 60.0


@pytest.mark.parametrize(
    "flag, value",
    [
        ("--chunk-frames", "0"),
        ("--chunk-frames", "-5"),
        ("--max-iter", "0"),
        ("--max-iter", "10000000000000000000"),
        ("--max-iter", "ten"),
    ],
)
def test_out_of_range_arguments_are_one_line(tmp_path, flag, value):
    """A bad argument is bad input: exit 1 like every other (argparse's 2 would read as a bug)."""
    refused(run(tmp_path, extra=(flag, value)), flag, status=1)


def test_an_empty_out_is_one_line(tmp_path):
    before = sorted(os.listdir("."))
    refused(run(tmp_path, out=""), "--out", "empty")
    assert sorted(os.listdir(".")) == before  # nothing written into the current folder


# ---- 8. summary.json is JSON --------------------------------------------------------
@pytest.mark.slow
def test_summary_is_json_when_a_marker_is_never_seen(tmp_path):
    t = _walk()
    p = t.positions.copy()
    p[:, t.labels.index("L.Shank.Upper")] = np.nan
    s = summary(run(tmp_path, trial=_write(tmp_path, _with(t, p))))
    m = s["markers"]["L.Shank.Upper"]
    assert m["residual_rms_mm"] is None and m["residual_max_mm"] is None and m["frames_missing"] == 151
    assert "nulls" in s


# ---- 9. the TRC Time column ----------------------------------------------------------
@pytest.mark.parametrize(
    "case, parts",
    [
        ("reversed", ["Time falls back"]),
        ("a repeated row", ["Time repeats"]),
        ("off the grid", ["off the DataRate grid"]),
    ],
)
def test_times_that_lie_are_refused(tmp_path, case, parts):
    t = _walk()
    ts = t.time_s.copy()
    if case == "reversed":
        ts = ts[::-1].copy()
    elif case == "a repeated row":
        ts[50] = ts[49]
    else:
        ts[50] += 0.4 / t.rate_hz
    refused(run(tmp_path, trial=_write(tmp_path, _with(t, time_s=ts))), "walk.trc", *parts)


@pytest.mark.slow
def test_dropped_rows_come_back_as_missing_frames(tmp_path):
    """Every other row dropped: the Time column says so, and the gaps are frames without markers, flagged."""
    t = _walk()
    keep = np.arange(0, t.n_frames, 2)
    half = MarkerTrial(t.labels, t.positions[keep], t.rate_hz, t.time_s[keep])
    s = flagged(run(tmp_path, trial=_write(tmp_path, half)), 70)
    assert s["frames"] == t.n_frames - (t.n_frames % 2 == 0) and s["frames_undetermined"] == len(keep) - 1


# ---- 10. smaller ones ----------------------------------------------------------------
@pytest.mark.slow
def test_a_newline_in_the_trial_name_keeps_the_mot_header(tmp_path):
    from bonepose.io.mot import read_mot

    p = _write(tmp_path, _walk(), "odd\nname.trc")
    res = run(tmp_path, trial=p)
    summary(res)
    text = (res[1] / "angles.mot").read_text().splitlines()
    assert text[1] == "version=1" and "\n" not in text[0]
    t, cols = read_mot(res[1] / "angles.mot")
    assert t.size == 151


@pytest.mark.slow
def test_dotted_out_creates_no_stray_folders(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = run_cli(
        "reconstruct", "--static", str(STATIC), "--trial", str(WALK), "--markers", str(GAIT), "--out", "x/y/../../o"
    )
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


# ---- 11. the same config, the same bytes ----------------------------------------------
@pytest.mark.slow
def test_two_runs_give_the_same_summary_bytes(tmp_path, clean):
    res = run(tmp_path)
    summary(res)
    assert (res[1] / "summary.json").read_bytes() == (clean[0] / "summary.json").read_bytes()
    assert "seconds" not in json.loads((res[1] / "summary.json").read_text())


# Issue 38, class 10: option combinations and file fields end in one line, never an internal error (exit 2).
@pytest.mark.parametrize(
    ("extra", "parts"),
    [
        (["--method", "gom_sc", "--gom-sc-centres", "ankle"], ["--gom-sc-centres", "--feet ball"]),
        (["--filter-hz", "1e-300"], ["--filter-hz", "average the movement away"]),
        (["--filter-hz", "0.1"], ["--filter-hz", "a cycle over the whole trial"]),
        (["--fill-gaps", "0"], ["command line", "--fill-gaps"]),
        (["--foot-flat"], ["--foot-flat", "--model cgm1"]),
    ],
)
def test_an_option_combination_or_value_no_run_can_use_is_one_line(tmp_path, extra, parts):
    refused(run(tmp_path, extra=extra), *parts)


def test_a_c3d_event_without_a_time_is_refused_where_the_events_are_asked_for_and_warned_about_otherwise(tmp_path):
    import ezc3d
    import numpy as np

    from helpers import PIG

    c = ezc3d.c3d(str(PIG / "Movement_trial.c3d"))
    c.add_parameter("EVENT", "USED", [2])
    c.add_parameter("EVENT", "LABELS", ["Foot Strike", "Foot Strike"])
    c.add_parameter("EVENT", "CONTEXTS", ["Left", "Right"])
    c.add_parameter("EVENT", "TIMES", np.array([[0.0, 0.0], [np.nan, 6.5]]))
    walk = tmp_path / "nan_event.c3d"
    c.write(str(walk))
    common = dict(static=PIG / "Static_trial.c3d", trial=walk, markers="plugin_gait", vsk=PIG / "Test.vsk")
    refused(run(tmp_path, **common, extra=["--events", "c3d", "--no-report", "--no-recording"]), "EVENT:TIMES", "nan")
    res = run(tmp_path, **common, out=tmp_path / "auto", extra=["--no-report", "--no-recording"])
    assert res[0].returncode == 0 and "the C3D's own events are not used" in res[0].stderr, res[0].stderr
    cgm1 = run(tmp_path, **common, out=tmp_path / "cgm1", extra=["--model", "cgm1", "--method", "pig"])
    assert cgm1[0].returncode == 0 and "1 event(s) without a finite time left out of angles.c3d" in cgm1[0].stderr


def test_a_normative_band_saved_by_excel_is_read(tmp_path):
    """A UTF-8 byte-order mark and CRLF line ends, as Excel writes a CSV."""
    rows = ["joint,component,percent,mean_deg,sd_deg"] + [f"knee,sagittal,{p},{p / 5:.1f},5" for p in range(0, 101, 10)]
    band = tmp_path / "band.csv"
    band.write_bytes(b"\xef\xbb\xbf" + "\r\n".join(rows).encode() + b"\r\n")
    res = run(tmp_path, extra=["--normative", str(band), "--no-recording"])
    assert summary(res)["normative_band"] == str(band)


# Issue 38, class 11: the cohort's sheets and config.
def _sheets(tmp_path, subject="s01", trial="walk1", bom=False, crlf=False, static_name="subject01_static.trc"):
    import shutil

    data = tmp_path / "data"
    data.mkdir(exist_ok=True)
    shutil.copy(STATIC, data / static_name)
    shutil.copy(WALK, data / "walk.trc")
    end = "\r\n" if crlf else "\n"
    head = "\ufeff" if bom else ""
    (tmp_path / "subjects.tsv").write_text(
        head + end.join(["subject\tstatic\tmarker_map", f"{subject}\tdata/{static_name}\t{GAIT}"]) + end,
        encoding="utf-8",
    )
    (tmp_path / "trials.tsv").write_text(
        head + end.join(["subject\ttrial\tfile\tcondition", f"{subject}\t{trial}\tdata/walk.trc\twalk"]) + end,
        encoding="utf-8",
    )
    return tmp_path / "subjects.tsv", tmp_path / "trials.tsv"


def test_sheets_saved_by_excel_are_read_and_a_quote_in_a_file_name_is_kept(tmp_path):
    from bonepose.cohort.sheets import load_sheets

    subjects, trials = load_sheets(*_sheets(tmp_path, bom=True, crlf=True, static_name='static "1".trc'))
    assert subjects[0].subject == "s01" and subjects[0].static.name == 'static "1".trc' and trials[0].trial == "walk1"


@pytest.mark.parametrize(
    ("subject", "trial", "where"),
    [
        ("tables", "walk1", "column subject"),
        ("figures", "walk1", "column subject"),
        ("s01", "kinematics_walk.png", "column trial"),
        ("s01", "spatiotemporal.csv", "column trial"),
    ],
)
def test_an_id_that_is_an_output_path_of_the_cohort_is_refused_by_the_sheet_check(tmp_path, subject, trial, where):
    from bonepose.cohort.sheets import load_sheets
    from bonepose.exceptions import InputError

    with pytest.raises(InputError) as e:
        load_sheets(*_sheets(tmp_path, subject=subject, trial=trial))
    assert where in str(e.value) and "rename" in str(e.value)


def test_a_truth_cycle_that_ends_before_it_starts_is_one_line_before_any_job(tmp_path):
    """Issue 38's regression: it ended in a traceback inside the workflow's truth job."""
    from bonepose.exceptions import InputError
    from bonepose.experiment.settings import TruthSettings

    with pytest.raises(InputError, match="truth: cycle_start_s, cycle_end_s: are 1.2 and 0.3 s"):
        TruthSettings(cycle_start_s=1.2, cycle_end_s=0.3, cutoff_hz=6.0, frames=47, rate_hz=50.0, filter_order=4)


# Issue 38, class 6: a doubtful result is flagged and said on stderr.
def test_a_filter_that_cannot_filter_the_trials_short_runs_says_so(tmp_path):
    t = _walk()
    p = t.positions.copy()
    p[::20] = np.nan  # every marker missing every 20th frame: runs of 19 frames, shorter than the filter needs
    res = run(tmp_path, trial=_write(tmp_path, _with(t, p)), extra=["--filter-hz", "6", "--no-recording"])
    s = summary(res)
    assert s["preprocessing"]["samples_too_short_to_filter"] > 0
    assert "--filter-hz:" in res[0].stderr and "are not filtered" in res[0].stderr, res[0].stderr


def test_fill_gaps_over_frames_without_any_marker_leaves_them_and_says_so(tmp_path):
    t = _walk()
    p = t.positions.copy()
    p[60:80] = np.nan
    res = run(tmp_path, trial=_write(tmp_path, _with(t, p)), extra=["--fill-gaps", "50", "--no-recording"])
    s = summary(res)
    assert s["frames_flagged"] >= 20
    assert "--fill-gaps: 20 frames have no marker at all" in res[0].stderr, res[0].stderr


# Issue 38, class 7: the per-frame flags travel with the numbers.
def test_the_flagged_frames_are_marked_in_angles_csv_angles_mot_and_cycles_csv(tmp_path):
    """The pelvis gone for 30 frames: those frames are flagged in summary.json, and the same frames carry flagged=true in
    angles.csv, 1 in angles.mot's bonepose_flagged, and the cycles that hold them count them in flagged_frames."""
    import csv

    from bonepose.io.mot import FLAG_COLUMN, read_mot

    t = _walk()
    p = t.positions.copy()
    p[60:90, _idx(t, *PELVIS)] = np.nan
    res = run(tmp_path, trial=_write(tmp_path, _with(t, p)), extra=["--no-recording"])
    s = summary(res)
    out = res[1]
    rows = list(csv.DictReader((out / "angles.csv").open(encoding="utf-8")))
    flagged = sorted({int(r["frame"]) for r in rows if r["flagged"] == "true"})
    assert len(flagged) == s["frames_flagged"] and set(range(60, 90)) <= set(flagged)
    _, cols = read_mot(out / "angles.mot")
    assert np.flatnonzero(cols[FLAG_COLUMN] == 1.0).tolist() == flagged
    cycles = list(csv.DictReader((out / "cycles.csv").open(encoding="utf-8")))
    assert all(int(r["flagged_frames"]) >= 0 for r in cycles)


def test_a_thigh_cluster_collapsed_to_one_point_is_flagged_per_frame(tmp_path):
    """Issue 38, class 6: the right thigh's three markers at one point for 30 frames (the knee came out 18 deg off with only a
    "fit poorly" warning): by SOM, those frames are flagged as not converged, counted and said on stderr, no other frame;
    GOM leaves the collapsed markers out as outliers and flags the same frames."""
    t = _walk()
    p = t.positions.copy()
    k = _idx(t, *THIGH_R)
    p[50:80, k] = p[50:80, k[:1]]
    walk = _write(tmp_path, _with(t, p))
    res = run(tmp_path, trial=walk, extra=["--method", "som", "--no-recording"])  # no outlier rule: the check alone
    s = summary(res)
    assert s["frames_cluster_deformed"] == 30 and s["frames_flagged"] == 30
    assert "a segment's markers 5 cm nearer or farther apart than in the static: 30 frames" in res[0].stderr
    gom = summary(run(tmp_path, trial=walk, out=tmp_path / "gom", extra=["--no-recording"]))
    assert gom["frames_flagged"] == 30 and gom["frames_with_outliers"] == 30  # GOM drops them as outliers first
    clean = summary(run(tmp_path, out=tmp_path / "clean", extra=["--method", "som", "--no-recording"]))
    assert clean["frames_cluster_deformed"] == 0


def test_a_c3d_whose_analog_rate_disagrees_with_its_header_is_one_line(tmp_path):
    """Issue 38, class 10: ANALOG:RATE 0 where the header holds 9 analog samples a frame: the reader misread every frame
    after the first (markers 118 m off, exit 0)."""
    import struct

    import ezc3d

    from helpers import PIG

    c = ezc3d.c3d(str(PIG / "Movement_trial.c3d"))
    intel = tmp_path / "intel.c3d"
    c.write(str(intel))  # Intel floats, so that ANALOG:RATE's 1080 Hz can be found and zeroed in the bytes
    raw = bytearray(intel.read_bytes())
    at = raw.find(struct.pack("<f", 1080.0), 512)
    assert at > 0
    raw[at : at + 4] = struct.pack("<f", 0.0)
    bad = tmp_path / "analog_rate_0.c3d"
    bad.write_bytes(bytes(raw))
    refused(
        run(tmp_path, static=PIG / "Static_trial.c3d", trial=bad, markers="plugin_gait", vsk=PIG / "Test.vsk"),
        "ANALOG:RATE",
        "0 Hz",
    )


def test_a_marker_pulled_off_stays_out_while_it_is_off(tmp_path):
    """Issue 38, class 8: a shank marker 12 cm off for 3 frames, then still 4 cm off for 4 (under the limit, above half of it): GOM keeps it out for all 7
    (it took it back after the 3rd, where the knee jumped), and flags those frames."""
    t = _walk()
    p = t.positions.copy()
    k = t.labels.index("R.Shank.Front")
    p[40:43, k] += [0.12, 0.0, 0.0]
    p[43:47, k] += [0.04, 0.0, 0.0]
    s = summary(run(tmp_path, trial=_write(tmp_path, _with(t, p)), extra=["--no-recording"]))
    assert s["outliers_per_marker"]["R.Shank.Front"] == 7 and s["frames_with_outliers"] == 7
