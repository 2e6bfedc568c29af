"""The README's tables of numbers are the regression baselines' (docs/readme_tables.py writes them)."""

import importlib.util

from helpers import ROOT


def test_readme_tables_are_the_baselines():
    spec = importlib.util.spec_from_file_location("readme_tables", ROOT / "docs" / "readme_tables.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert mod.render(readme, ROOT / "tests" / "baselines" / "tables") == readme, "README.md's tables differ from tests/baselines: run python docs/readme_tables.py"
