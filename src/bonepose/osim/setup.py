"""OpenSim inverse-kinematics setup files (``<InverseKinematicsTool>`` XML), read as OpenSim reads them.

What is read: ``model_file`` and ``marker_file`` (relative to the setup file's folder, either slash), ``time_range``,
``accuracy``, ``output_motion_file``, ``constraint_weight`` and the ``IKTaskSet``: each ``IKMarkerTask`` (``apply``,
``weight``) and ``IKCoordinateTask`` (``apply``, ``weight``, ``value_type`` ``default_value`` or ``manual_value`` with
its ``value``, in the model's units: rad or m). A task that is not applied, or of weight 0, is not used. A coordinate
task whose value comes from a file (``from_file``) is refused in one line, and so is a finite constraint weight on a
model with couplers (:meth:`IKSetup.check_model`): bonepose enforces them exactly, as OpenSim does by default.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path, PureWindowsPath

from bonepose.exceptions import InputError
from bonepose.osim.ik import IKTasks
from bonepose.osim.model import OsimModel, parse_xml

__all__ = ["IKSetup", "read_ik_setup"]


@dataclass(frozen=True)
class IKSetup:
    """An IK setup: its files (None where it names none), time range (s; None: the whole trial), accuracy and tasks."""

    source: Path
    model_file: Path | None
    marker_file: Path | None
    output_motion_file: str | None
    time_range: tuple[float, float] | None
    accuracy: float
    constraint_weight: float
    tasks: IKTasks

    def check_model(self, model: OsimModel) -> None:
        """A finite constraint weight on a model with couplers is refused: bonepose enforces them exactly."""
        if model.couplers and math.isfinite(self.constraint_weight):
            raise InputError(
                self.source,
                "<constraint_weight>",
                f"{self.constraint_weight:g} on a model with coordinate couplers ({model.couplers[0].name} ...): "
                "bonepose enforces them exactly, as OpenSim does with Inf; set it to Inf",
            )


def _path(base: Path, text: str | None) -> Path | None:
    if not text or not text.strip() or text.strip() == "Unassigned":
        return None
    raw = text.strip()
    p = Path(*PureWindowsPath(raw).parts) if "\\" in raw else Path(raw)
    return p if p.is_absolute() else base / p


def _flag(source: Path, el: ET.Element, where: str) -> bool:
    raw = (el.findtext("apply") or "true").strip().lower()
    if raw not in ("true", "false", "1", "0"):
        raise InputError(source, f"{where} <apply>", f"{raw!r}: expected true or false")
    return raw in ("true", "1")


def _number(source: Path, el: ET.Element, tag: str, where: str, default: float) -> float:
    raw = el.findtext(tag)
    if raw is None or not raw.strip():
        return default
    try:
        v = float(raw)
    except ValueError:
        raise InputError(source, f"{where} <{tag}>", f"{raw.strip()[:40]!r}: expected a number") from None
    if not math.isfinite(v) and tag != "constraint_weight":
        raise InputError(source, f"{where} <{tag}>", f"{raw.strip()}: expected a finite number")
    return v


def read_ik_setup(path: str | Path) -> IKSetup:
    """The IK setup in ``path`` (see the module)."""
    path = Path(path)
    root = parse_xml(path, "an OpenSim IK setup (.xml)")
    tool = root if root.tag == "InverseKinematicsTool" else root.find("InverseKinematicsTool")
    if tool is None:
        raise InputError(path, f"<{root.tag}>", "no <InverseKinematicsTool>: expected an OpenSim IK setup file")
    base = path.parent
    markers: dict[str, float] = {}
    coords: dict[str, tuple[float, float | None]] = {}
    for t in tool.iterfind("IKTaskSet/objects/*"):
        name = t.attrib.get("name", "")
        where = f"{t.tag} {name}"
        weight = _number(path, t, "weight", where, 1.0)
        if weight < 0:
            raise InputError(path, f"{where} <weight>", f"{weight:g}: expected a weight of 0 or more")
        if not _flag(path, t, where):
            weight = 0.0
        if t.tag == "IKMarkerTask":
            markers[name] = weight
        elif t.tag == "IKCoordinateTask":
            kind = (t.findtext("value_type") or "default_value").strip()
            if weight == 0:
                continue
            if kind == "default_value":
                coords[name] = (weight, None)
            elif kind == "manual_value":
                coords[name] = (weight, _number(path, t, "value", where, 0.0))
            else:
                raise InputError(
                    path, f"{where} <value_type>", f"{kind!r}: default_value and manual_value are read, not a file's"
                )
        else:
            raise InputError(path, where, "expected IKMarkerTask or IKCoordinateTask")
    cw = _number(path, tool, "constraint_weight", "InverseKinematicsTool", math.inf)
    tr_text = (tool.findtext("time_range") or "").split()
    time_range = None
    if tr_text:
        try:
            t0, t1 = (float(v) for v in tr_text)
        except ValueError:
            raise InputError(path, "<time_range>", f"{' '.join(tr_text)[:40]!r}: expected two times (s)") from None
        if not t0 <= t1:
            raise InputError(path, "<time_range>", f"{t0:g} to {t1:g}: expected a start before the end")
        if math.isfinite(t0) or math.isfinite(t1):
            time_range = (t0, t1)
    accuracy = _number(path, tool, "accuracy", "InverseKinematicsTool", 1e-5)
    return IKSetup(
        source=path,
        model_file=_path(base, tool.findtext("model_file")),
        marker_file=_path(base, tool.findtext("marker_file")),
        output_motion_file=(tool.findtext("output_motion_file") or "").strip() or None,
        time_range=time_range,
        accuracy=accuracy,
        constraint_weight=cw,
        tasks=IKTasks(marker_weights=markers, coordinates=coords),
    )
