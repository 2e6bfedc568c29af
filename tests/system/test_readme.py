"""The README: two screens, its headline numbers the regression baselines' (docs/readme_tables.py writes them), its example runs."""

import os
import re
import subprocess
import sys

import pandas as pd

from helpers import ROOT, readme_tables

README = (ROOT / "README.md").read_text(encoding="utf-8")
TABLES = ROOT / "tests" / "baselines" / "tables"


def test_readme_tables_are_the_baselines():
    mod = readme_tables()
    assert mod.render(README, TABLES, required=mod.README_TABLES) == README, (
        "README.md's tables differ from tests/baselines: run python docs/readme_tables.py"
    )


def test_the_headline_numbers_are_the_baselines_read_directly():
    """Independent of the renderer: GOM's row of the README's angle table is the baseline's mean ± SD, rounded."""
    df = pd.read_csv(TABLES / "joint_angle_errors.csv")
    gom = df[(df["method"] == "gom") & (df["side"] == "right")]
    row = next(
        line for line in README.splitlines() if line.startswith("| **GOM** |") and "±" in line and line.count("|") == 8
    )
    for _, r in gom.iterrows():
        assert f"**{r['mean_abs_deg']:.2f} ± {r['sd_deg']:.2f}**" in row, (r["joint"], r["component"], row)
    jc = pd.read_csv(TABLES / "joint_centre_errors.csv").query("method == 'gom' and side == 'right'")
    for _, r in jc.iterrows():
        assert f"**{r['mean_cm']:.2f} ± {r['sd_cm']:.2f}**" in README, r["joint_centre"]


def test_the_readme_is_two_screens_and_links_only_what_exists():
    assert len(README.splitlines()) <= 150
    for target in re.findall(r"\]\(([^)#]+)[^)]*\)", README):
        if not target.startswith("http"):
            assert (ROOT / target).exists(), target


def test_the_readme_library_example_runs():
    code = re.search(r"## The library\n\n```python\n(.*?)```", README, re.S).group(1)
    r = subprocess.run(
        [sys.executable, "-c", code],
        cwd=ROOT,
        capture_output=True,
        encoding="utf-8",
        env={**os.environ, "PYTHONIOENCODING": "utf-8"},
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert re.fullmatch(r"100% of frames converged; knee flexion \d+\.\d° at most\n", r.stdout), r.stdout
