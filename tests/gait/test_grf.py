"""An OpenSim GRF .mot that OpenSim reads is read; one that cannot be used is one line naming the file and the fault."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from bonepose.exceptions import InputError
from bonepose.gait.events import read_grf_mot
from helpers import MAPS, ROOT, run_cli

S01 = ROOT / "resources" / "opensim_subject01"
GRF = S01 / "subject01_walk1_grf.mot"


def _variant(tmp_path: Path, edit: Callable[[list[str]], list[str]], encoding: str = "utf-8") -> Path:
    lines = GRF.read_text(encoding="utf-8").splitlines()
    out = tmp_path / "grf.mot"
    out.write_bytes("\n".join(edit(lines)).encode(encoding) + b"\n")
    return out


def _split(lines: list[str]) -> tuple[list[str], str, list[str]]:
    end = next(k for k, ln in enumerate(lines) if ln.strip().lower() == "endheader")
    return lines[: end + 1], lines[end + 1], lines[end + 2 :]


def _same_plates(a, b) -> None:
    assert [p.name for p in a] == [p.name for p in b]
    for p, q in zip(a, b, strict=True):
        np.testing.assert_array_equal(p.time_s, q.time_s)
        np.testing.assert_array_equal(p.vertical_n, q.vertical_n)
        np.testing.assert_array_equal(p.cop_m, q.cop_m)


def _trailing_tabs(lines):
    head, names, rows = _split(lines)
    return head + [names + "\t\t"] + [r + "\t" for r in rows]


def _capital_time(lines):
    head, names, rows = _split(lines)
    return head + ["Time" + names[len("time") :]] + rows


def _latin1_header(lines):
    return ["subject01 marché à 1,2 m/s"] + lines[1:]


def _space_separated(lines):
    head, names, rows = _split(lines)
    return head + [names] + [" ".join(r.split("\t")) for r in rows]


def _reversed(lines):
    head, names, rows = _split(lines)
    k = names.split("\t").index("ground_force_vy")
    out = []
    for r in rows:
        f = r.split("\t")
        f[k] = repr(-float(f[k]))
        out.append("\t".join(f))
    return head + [names] + out


@pytest.mark.parametrize(
    "edit, encoding",
    [
        (_trailing_tabs, "utf-8"),
        (_capital_time, "utf-8"),
        (_latin1_header, "latin-1"),
        (_space_separated, "utf-8"),
    ],
    ids=["trailing_tabs", "Time", "latin1_header", "space_separated_rows"],
)
def test_a_file_opensim_reads_is_read_the_same(tmp_path, edit, encoding):
    _same_plates(read_grf_mot(_variant(tmp_path, edit, encoding)), read_grf_mot(GRF))


def test_the_plates_force_on_the_body_with_its_sign_reversed_gives_the_same_plates(tmp_path):
    _same_plates(read_grf_mot(_variant(tmp_path, _reversed)), read_grf_mot(GRF))


def _constant_time(lines):
    head, names, rows = _split(lines)
    return head + [names] + ["0\t" + r.split("\t", 1)[1] for r in rows]


def _nan_force(lines):
    head, names, rows = _split(lines)
    k = names.split("\t").index("ground_force_vy")
    f = rows[100].split("\t")
    f[k] = "nan"
    return head + [names] + rows[:100] + ["\t".join(f)] + rows[101:]


@pytest.mark.parametrize(
    "edit, where, what",
    [
        (lambda lines: _split(lines)[0], "header", "no column names"),
        (_constant_time, "time", "does not increase"),
        (_nan_force, "ground_force_vy", "not numbers"),
        (lambda lines: lines[: len(_split(lines)[0]) + 2], "data", "one row"),
        (lambda lines: [ln for ln in lines if ln.strip().lower() != "endheader"], "header", "endheader"),
        (lambda lines: _split(lines)[0] + [_split(lines)[1], "0.1\t2"], "line", "expected 19"),
    ],
    ids=["ends_at_endheader", "constant_time", "nan_force", "one_row", "no_endheader", "short_row"],
)
def test_a_file_that_cannot_be_used_is_one_line_naming_it(tmp_path, edit, where, what):
    with pytest.raises(InputError) as e:
        read_grf_mot(_variant(tmp_path, edit))
    text = str(e.value)
    assert text.startswith(str(tmp_path / "grf.mot")) and where in text and what in text and "\n" not in text


def _run(tmp_path, grf: Path, name: str):
    out = tmp_path / name
    r = run_cli(
        "reconstruct", "--static", str(S01 / "subject01_static.trc"), "--trial", str(S01 / "subject01_walk1.trc"),
        "--markers", str(MAPS / "opensim_gait2354.yaml"), "--feet", "ball", "--grf", str(grf), "--out", str(out),
        "--no-report", "--no-recording",
    )  # fmt: skip
    return r, out


def test_plates_whose_times_miss_the_trial_are_refused_naming_the_file(tmp_path):
    def shifted(lines):
        head, names, rows = _split(lines)
        return head + [names] + ["\t".join([repr(float(r.split("\t")[0]) + 100.0), *r.split("\t")[1:]]) for r in rows]

    r, out = _run(tmp_path, _variant(tmp_path, shifted), "out")
    assert r.returncode == 1 and r.stderr.count("\n") == 1, r.stderr
    assert "grf.mot: time:" in r.stderr and "does not overlap" in r.stderr
    assert not out.exists()


def test_a_reversed_plate_gives_the_same_events_through_the_command_line(tmp_path):
    a, out_a = _run(tmp_path, GRF, "a")
    b, out_b = _run(tmp_path, _variant(tmp_path, _reversed), "b")
    assert a.returncode == b.returncode == 0, (a.stderr, b.stderr)
    assert (out_a / "events.csv").read_text() == (out_b / "events.csv").read_text()
    counts = json.loads((out_b / "summary.json").read_text())["events"]["counts"]["force_plate"]
    assert counts["right"]["heel_strike"] > 0 and counts["left"]["heel_strike"] > 0
