"""The maps that ship as package data, found by name; a path still wins."""

from __future__ import annotations

from pathlib import Path

import pytest

from bonepose.exceptions import InputError
from bonepose.io import load_markermap
from bonepose.io.mot import load_mot_map
from bonepose.io.shipped import resolve_map, shipped_maps
from helpers import MAPS, ROOT, run_cli


def test_every_shipped_map_is_found_by_its_name_and_is_the_file_in_the_package():
    marker_maps = shipped_maps("marker map")
    assert set(marker_maps) == {p.stem for p in MAPS.glob("*.yaml")} != set()
    for name, path in marker_maps.items():
        assert resolve_map(name, "marker map").resolve() == path.resolve() == (MAPS / f"{name}.yaml").resolve()
        assert load_markermap(name) == load_markermap(path)
    assert load_mot_map("gait2354") == load_mot_map(ROOT / "src" / "bonepose" / "data" / "motmaps" / "gait2354.yaml")


def test_a_path_wins_over_a_shipped_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "plugin_gait").write_text("not a shipped map")
    assert resolve_map("plugin_gait", "marker map") == Path("plugin_gait")
    # anything with a folder or a suffix is a path, found or not: the file check names it
    for value in ("maps/plugin_gait", "plugin_gait.yaml", "./nothing"):
        assert resolve_map(value, "marker map") == Path(value)


def test_an_unknown_name_is_one_line_listing_the_shipped_maps():
    with pytest.raises(InputError) as e:
        resolve_map("plugin_gate", "marker map")
    text = str(e.value)
    assert text.startswith("plugin_gate: ") and "\n" not in text
    assert "plugin_gait" in text and "opensim_gait2354" in text


def test_the_command_line_takes_a_shipped_map_by_name(tmp_path: Path):
    s01 = ROOT / "resources" / "opensim_subject01"
    by_name, by_path = tmp_path / "name", tmp_path / "path"
    common = ("--no-report", "--no-recording", "--method", "gom")
    trials = ("--static", str(s01 / "subject01_static.trc"), "--trial", str(s01 / "subject01_walk1.trc"))
    a = run_cli("reconstruct", *trials, "--markers", "opensim_gait2354", "--out", str(by_name), *common)
    b = run_cli(
        "reconstruct", *trials, "--markers", str(MAPS / "opensim_gait2354.yaml"), "--out", str(by_path), *common
    )
    assert a.returncode == b.returncode == 0, (a.stderr, b.stderr)
    assert (by_name / "poses.parquet").read_bytes() == (by_path / "poses.parquet").read_bytes()
    bad = run_cli("reconstruct", *trials, "--markers", "no_such_map", "--out", str(tmp_path / "bad"), *common)
    assert bad.returncode == 1 and bad.stderr.count("\n") == 1 and "no_such_map" in bad.stderr
    assert not (tmp_path / "bad").exists()
