"""mkdocs hooks: the pages' tables of numbers from the regression baselines, and the figures from the repository.

- Every ``<!-- table:NAME -->`` block of a page is filled at build time by ``docs/readme_tables.py`` from
  ``tests/baselines/tables``, so that no number on the site is copied by hand.
- The figures the pages show (``assets/NAME.png``) are ``docs/gallery``'s and the baselines' own files,
  added to the site as they are.
"""

from __future__ import annotations

import sys
from pathlib import Path

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs"))
import readme_tables  # noqa: E402

TABLES = ROOT / "tests" / "baselines" / "tables"
FIGURES = (ROOT / "docs" / "gallery", ROOT / "tests" / "baselines" / "figures")


def on_files(files: Files, config) -> Files:
    for folder in FIGURES:
        for path in sorted(folder.glob("*.png")):
            files.append(File.generated(config, f"assets/{path.name}", abs_src_path=str(path)))
    return files


def on_page_markdown(markdown: str, page, config, files) -> str:
    return readme_tables.render(markdown, TABLES, required=())
