"""A missing optional dependency is one line naming the extra that installs it."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import pytest

from bonepose._shared.extras import EXTRAS, missing_extra_message, require_extra
from bonepose.exceptions import InputError
from helpers import ROOT

RUN_WITHOUT = """
import importlib.util, sys
real = importlib.util.find_spec
blocked = {blocked!r}
importlib.util.find_spec = lambda name, *a, **k: None if name.split(".")[0] in blocked else real(name, *a, **k)
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in blocked:
            raise ModuleNotFoundError(f"No module named {{name!r}}")
sys.meta_path.insert(0, Block())
from bonepose.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_every_extra_named_is_an_extra_of_the_package():
    text = (ROOT / "pyproject.toml").read_text()
    for extra in set(EXTRAS.values()):
        assert f"\n{extra} = [" in text


def test_require_extra_is_one_line_naming_the_purpose_and_the_extra(monkeypatch: pytest.MonkeyPatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "rerun" else real(name, *a))
    with pytest.raises(InputError) as e:
        require_extra("rerun", "the recording")
    assert str(e.value) == "the recording: " + missing_extra_message("rerun")
    assert "pip install 'bonepose[viz]'" in str(e.value)
    require_extra("numpy" if "numpy" in EXTRAS else "matplotlib", "anything")  # installed: nothing raised


@pytest.mark.parametrize("blocked", [("matplotlib",), ("rerun",)])
def test_the_default_outputs_without_the_viz_extra_refuse_in_one_line_before_writing(tmp_path, blocked):
    s01 = ROOT / "resources" / "opensim_subject01"
    out = tmp_path / "out"
    static, walk = str(s01 / "subject01_static.trc"), str(s01 / "subject01_walk1.trc")
    args = ["reconstruct", "--static", static, "--trial", walk, "--markers", "opensim_gait2354", "--out", str(out)]
    run = subprocess.run(
        [sys.executable, "-c", RUN_WITHOUT.format(blocked=set(blocked)), *args], capture_output=True, text=True
    )
    assert run.returncode == 1, run.stderr
    assert run.stderr.startswith("bonepose: error: ") and run.stderr.count("\n") == 1, run.stderr
    assert "bonepose[viz]" in run.stderr and "--no-re" in run.stderr
    assert not out.exists()
    tables_only = subprocess.run(
        [sys.executable, "-c", RUN_WITHOUT.format(blocked=set(blocked)), *args, "--no-report", "--no-recording"],
        capture_output=True,
        text=True,
    )
    assert tables_only.returncode == 0, tables_only.stderr
    assert (out / "poses.parquet").exists()
