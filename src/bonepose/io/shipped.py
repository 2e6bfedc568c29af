"""The maps bonepose ships as package data, found by name: ``--markers plugin_gait`` is the shipped Plug-in Gait map.

``src/bonepose/data/markermaps/*.yaml`` (marker maps, :mod:`bonepose.io.markermap`) and
``src/bonepose/data/motmaps/*.yaml`` (``.mot`` column maps, :mod:`bonepose.io.mot`) are installed with the
package. A value that names an existing file is that file, whatever its name; a bare name (no folder, no
suffix) that is no file is the shipped map of that name; anything else is an :class:`InputError` that lists
the shipped names.

Examples
--------
>>> resolve_map("plugin_gait", "marker map").name
'plugin_gait.yaml'
>>> sorted(shipped_maps("marker map"))
['opensim_gait2354', 'paper_simulation', 'plugin_gait']
"""

from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path
from typing import Literal

from bonepose.exceptions import InputError

__all__ = ["MapKind", "resolve_map", "shipped_maps"]

MapKind = Literal["marker map", "mot map"]
_FOLDERS: dict[str, str] = {"marker map": "markermaps", "mot map": "motmaps"}


def shipped_maps(kind: MapKind) -> dict[str, Path]:
    """{name: path} of the maps of ``kind`` that ship with the package."""
    folder = Path(str(files("bonepose") / "data" / _FOLDERS[kind]))
    return {p.stem: p for p in sorted(folder.glob("*.yaml"))}


def resolve_map(value: str | Path, kind: MapKind) -> Path:
    """The file ``value`` names: the path itself, or, for a bare name that is no file, the shipped map of that name."""
    text = str(value)
    path = Path(text)
    if path.exists() or not text.strip() or path.suffix or "/" in text or os.sep in text:
        return path
    shipped = shipped_maps(kind)
    if text in shipped:
        return shipped[text]
    raise InputError(
        text, None, f"no such file, and no {kind} of that name ships with bonepose (shipped: {', '.join(shipped)})"
    )
