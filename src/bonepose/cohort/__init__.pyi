from __future__ import annotations

from bonepose.cohort.sheets import load_sheets as load_sheets

__all__ = ["load_sheets"]
