"""Vicon subject files (.vsk): the static parameters, e.g. knee and ankle widths."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from ..exceptions import InputError

__all__ = ["read_vsk", "joint_widths"]


def read_vsk(path: str | Path) -> dict[str, float]:
    """``{NAME: VALUE}`` of the file's ``StaticParameter`` elements that have a numeric value (Vicon's units: mm, kg)."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise InputError(path, None, "file not found") from None
    except ET.ParseError as e:
        raise InputError(path, None, f"not a VSK (XML) file: {e}") from None
    out = {}
    for el in root.iter("StaticParameter"):
        try:
            out[el.attrib["NAME"]] = float(el.attrib["VALUE"])
        except (KeyError, ValueError):
            continue
    return out


def joint_widths(path: str | Path) -> dict[tuple[str, str], float]:
    """Knee and ankle widths in m: ``{(side, "thigh"|"shank"): width}``."""
    p = read_vsk(path)
    out = {}
    for side, prefix in (("right", "Right"), ("left", "Left")):
        for seg, name in (("thigh", "KneeWidth"), ("shank", "AnkleWidth")):
            key = f"{prefix}{name}"
            if key not in p:
                raise InputError(path, key, "missing: the knee and ankle widths are needed without medial markers")
            out[(side, seg)] = p[key] / 1000.0
    return out
