"""The documentation site builds offline with --strict (no broken link or reference), and its API reference holds every module."""

import pkgutil
import subprocess
import sys
from pathlib import Path

import bonepose
from helpers import ROOT


def test_the_site_builds_strict_with_every_module(tmp_path):
    mkdocs = Path(sys.executable).with_name("mkdocs")
    r = subprocess.run([str(mkdocs), "build", "-f", str(ROOT / "docs" / "mkdocs.yml"), "--strict", "-d", str(tmp_path / "site")], capture_output=True, text=True, timeout=300, env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stderr[-3000:]
    api = (ROOT / "docs" / "pages" / "api" / "index.md").read_text()
    modules = sorted(m.name for m in pkgutil.walk_packages(bonepose.__path__, "bonepose."))
    assert [m for m in modules if f"::: {m}\n" not in api] == []
    html = (tmp_path / "site" / "api" / "index.html").read_text()
    for name in ("reconstruct_files", "calibrate_files", "load_sheets", "fidelity_table", "reconstruct_parallel"):
        assert name in html, name
