"""The documentation site: it builds offline with --strict (no broken link or reference), its API reference holds
every module, its tables are the regression baselines', and the docstrings' examples run."""

import doctest
import html as htmllib
import importlib
import os
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import bonepose
from helpers import ROOT, readme_tables

PAGES = ROOT / "docs" / "pages"


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    mkdocs = Path(sys.executable).with_name("mkdocs")
    r = subprocess.run(
        [str(mkdocs), "build", "-f", str(ROOT / "docs" / "mkdocs.yml"), "--strict", "-d", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"},
    )
    assert r.returncode == 0, r.stderr[-3000:]
    return out


def test_the_site_builds_strict_with_every_public_module(site):
    """One API page per layer; every public module is on one of them, the private packages on none."""
    api = "".join(p.read_text() for p in sorted((PAGES / "api").glob("*.md")))
    modules = sorted(m.name for m in pkgutil.walk_packages(bonepose.__path__, "bonepose."))
    public = [m for m in modules if not any(part.startswith("_") for part in m.split("."))]
    assert [m for m in public if f"::: {m}\n" not in api] == []
    assert [m for m in modules if m not in public and f"::: {m}\n" in api] == []
    html = "".join(p.read_text() for p in sorted((site / "api").rglob("index.html")))
    for name in (
        "reconstruct_files",
        "calibrate_files",
        "load_sheets",
        "fidelity_table",
        "reconstruct_parallel",
        "SideJob",
    ):
        assert name in html, name


def test_every_page_is_in_the_navigation():
    with open(ROOT / "docs" / "mkdocs.yml", encoding="utf-8") as f:
        cfg = yaml.load(f, Loader=yaml.SafeLoader)  # noqa: S506 - a plain mapping

    def pages(items):
        for item in items:
            value = next(iter(item.values()))
            yield from pages(value) if isinstance(value, list) else (value,)

    listed = set(pages(cfg["nav"]))
    assert {str(p.relative_to(PAGES)) for p in PAGES.rglob("*.md")} == listed


def test_the_sites_tables_are_the_baselines(site):
    """Every table block of every page is filled at build time, with the numbers docs/readme_tables.py makes from the baselines."""
    mod = readme_tables()
    tables = ROOT / "tests" / "baselines" / "tables"
    seen = set()
    for page in sorted(PAGES.glob("*.md")):
        names = re.findall(r"<!-- table:(\w+) -->", page.read_text())
        if not names:
            continue
        text = htmllib.unescape(re.sub(r"<[^>]+>", "", (site / page.stem / "index.html").read_text()))
        for name in names:
            seen.add(name)
            cells = [
                c.strip().strip("*") for line in mod.TABLES[name](tables).splitlines()[2:] for c in line.split("|")
            ]
            numbers = [c for c in cells if re.search(r"\d\.\d", c)] or [c for c in cells if re.search(r"\d", c)]
            assert numbers, name
            missing = [c for c in numbers if c not in text]
            assert not missing, (page.name, name, missing[:5])
    assert seen == set(mod.TABLES), set(mod.TABLES) - seen


#: The modules whose docstrings carry runnable Examples (numpydoc), run here as doctests from the project root.
EXAMPLES = (
    "bonepose.so3",
    "bonepose.angles",
    "bonepose.io.trc",
    "bonepose.io.markermap",
    "bonepose.calibration.static",
    "bonepose.methods.run",
    "bonepose.methods.gom.trials",
    "bonepose.lab.pipeline",
    "bonepose.calibration.hip_centre",
    "bonepose.io.poses",
    "bonepose._workflow.regression",
    "bonepose.lab.sidejob",
)


@pytest.mark.parametrize("name", EXAMPLES)
def test_the_docstring_examples_run(name, monkeypatch, tmp_path):
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("BONEPOSE_SIDE_JOBS", "0")
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    tests = [t for t in finder.find(module, globs={**vars(module), "tmp": str(tmp_path) + os.sep}) if t.examples]
    assert tests, f"{name} has no Examples"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for t in tests:
        runner.run(t)
    assert runner.failures == 0, f"{runner.failures} of {runner.tries} examples failed in {name}"
