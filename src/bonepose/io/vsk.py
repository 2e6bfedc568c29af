"""Vicon subject files (.vsk): the static parameters, e.g. knee and ankle widths."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

from bonepose.exceptions import InputError

__all__ = [
    "widths_of",
    "read_vsk",
    "joint_widths",
    "WIDTH_RANGE_MM",
]


def read_vsk(path: str | Path) -> dict[str, float]:
    """``{NAME: VALUE}`` of the file's ``StaticParameter`` elements that have a numeric value (Vicon's units: mm, kg);
    a name given twice with two values is an InputError naming it."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise InputError(path, None, "file not found") from None
    except ET.ParseError as e:
        raise InputError(path, None, f"not a VSK (XML) file: {e}") from None
    except IsADirectoryError:
        raise InputError(path, None, "is a folder; expected a .vsk file") from None
    out: dict[str, float] = {}
    for el in root.iter("StaticParameter"):
        try:
            name, value = el.attrib["NAME"], float(el.attrib["VALUE"])
        except (KeyError, ValueError):
            continue
        if name in out and out[name] != value:
            raise InputError(
                path,
                name,
                f"is given twice, as {out[name]:g} and {value:g}: keep the one the subject was measured with",
            )
        out[name] = value
    return out


#: Plausible knee and ankle widths (mm, as Vicon writes them): from a small child's ankle to a large adult's knee.
WIDTH_RANGE_MM = (20.0, 300.0)


def joint_widths(path: str | Path) -> dict[tuple[str, str], float]:
    """Knee and ankle widths in m: ``{(side, "thigh"|"shank"): width}``, each checked against :data:`WIDTH_RANGE_MM`."""
    return widths_of(read_vsk(path), path)


def widths_of(params: dict[str, float], path: str | Path) -> dict[tuple[str, str], float]:
    """The knee and ankle widths (m) of a subject's parameters in mm, by the ``.vsk``'s names (``RightKneeWidth``) or the
    C3D ``PROCESSING`` group's (``RKneeWidth``), each checked against :data:`WIDTH_RANGE_MM`."""
    out = {}
    lo, hi = WIDTH_RANGE_MM
    for side, prefix in (("right", "Right"), ("left", "Left")):
        for seg, name in (("thigh", "KneeWidth"), ("shank", "AnkleWidth")):
            key = f"{prefix}{name}"
            short = prefix[0] + name
            if key not in params and short in params:
                key = short
            if key not in params:
                raise InputError(path, key, "missing: the knee and ankle widths are needed without medial markers")
            v = params[key]
            if not math.isfinite(v) or v <= 0:
                raise InputError(path, key, f"is {v:g}; expected a width in mm between {lo:g} and {hi:g}")
            if v < 1.0:
                raise InputError(
                    path, key, f"is {v:g}: in metres? Vicon writes mm; expected a width in mm between {lo:g} and {hi:g}"
                )
            if not lo <= v <= hi:
                raise InputError(path, key, f"is {v:g} mm; expected a width in mm between {lo:g} and {hi:g}")
            out[(side, seg)] = v / 1000.0
    return out
