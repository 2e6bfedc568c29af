"""A subject's measurements for CGM1: from the ``.vsk``, from the C3D's ``PROCESSING`` group, or both.

Vicon Nexus keeps the subject's measurements in the ``.vsk`` as ``StaticParameter`` elements
(``LeftLegLength``, ``RightKneeWidth`` ...) and writes the same values into every trial it
processes, in the C3D's ``PROCESSING`` parameter group under the short names (``LLegLength``,
``RKneeWidth`` ...). Either name is accepted in either place. Where a ``.vsk`` is given, its value
wins; a measurement it lacks is taken from the static trial's C3D (``PROCESSING``, else
``SUBJECTS``). Nexus's units: lengths in mm, mass in kg, angles in **radians**.

The tibial torsion is stored by Nexus in radians and with the sign opposite to bonepose's
(bonepose: positive is an external torsion, the ankle's axis turned outward from the knee's);
:attr:`Subject.tibial_torsion_rad` is bonepose's, ``−`` Nexus's value.

Every measurement used is recorded with the place it came from (:attr:`Subject.sources`), and
``summary.json`` lists them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from bonepose.exceptions import InputError
from bonepose.io.c3d import SUBJECT_GROUPS, read_c3d_metadata, trial_metadata
from bonepose.io.trial import MarkerTrial
from bonepose.io.vsk import read_vsk
from bonepose.model import LEGS

__all__ = [
    "Subject",
    "MEASUREMENTS",
    "MAX_TIBIAL_TORSION_RAD",
    "DEFAULT_MARKER_DIAMETER_M",
    "measurement_names",
]

#: The largest tibial torsion taken as a measurement (rad, as Nexus stores it): the torsions of adults and children
#: lie within ±60°; a larger value is a unit or an entry mistake (15 entered for 15° is 859° in radians).
MAX_TIBIAL_TORSION_RAD = math.pi / 2
#: Plug-in Gait's marker diameter where neither the measurements nor the marker map give one (m).
DEFAULT_MARKER_DIAMETER_M = 0.014


@dataclass(frozen=True)
class _Measurement:
    """One measurement: its ``.vsk`` name (``Left``/``Right`` + name for a side's), unit, plausible range, and whether
    CGM1 cannot run without it."""

    name: str
    unit: str
    low: float
    high: float
    sided: bool
    required: bool = False
    zero_is_absent: bool = False


#: The measurements CGM1 reads, with the plausible range of each in its unit.
MEASUREMENTS = (
    _Measurement("LegLength", "mm", 300.0, 1500.0, True, required=True),
    _Measurement("KneeWidth", "mm", 20.0, 300.0, True, required=True),
    _Measurement("AnkleWidth", "mm", 20.0, 300.0, True, required=True),
    _Measurement("AsisTrocanterDistance", "mm", 1.0, 300.0, True, zero_is_absent=True),
    _Measurement("TibialTorsion", "rad", -MAX_TIBIAL_TORSION_RAD, MAX_TIBIAL_TORSION_RAD, True),
    _Measurement("SoleDelta", "mm", -100.0, 100.0, True),
    _Measurement("InterAsisDistance", "mm", 100.0, 400.0, False, zero_is_absent=True),
    _Measurement("MarkerDiameter", "mm", 2.0, 50.0, False, zero_is_absent=True),
    _Measurement("Bodymass", "kg", 1.0, 500.0, False, zero_is_absent=True),
    _Measurement("Height", "mm", 300.0, 2800.0, False, zero_is_absent=True),
)

_LONG = {"right": "Right", "left": "Left"}
_SHORT = {"right": "R", "left": "L"}


def measurement_names(m: _Measurement, side: str | None) -> tuple[str, str]:
    """The ``.vsk`` name and the C3D ``PROCESSING`` name of measurement ``m`` (of ``side`` for a sided one)."""
    if side is None:
        return m.name, m.name
    return _LONG[side] + m.name, _SHORT[side] + m.name


@dataclass(frozen=True)
class Subject:
    """A subject's measurements for CGM1 (m, rad, kg), per side where they differ.

    ``asis_trochanter_m`` and ``inter_asis_m`` may be None: the first then comes from the leg length by
    Davis's regression (``0.1288 L − 48.56`` mm), the second is measured in the static trial.
    ``tibial_torsion_rad`` is bonepose's (+ external). ``sole_delta_m``: the heel's sole above the toe's,
    used with foot flat. ``sources``: each measurement's name → where it was read (``.vsk``, the C3D's group,
    the marker map, or Plug-in Gait's default).
    """

    leg_length_m: dict[str, float]
    knee_width_m: dict[str, float]
    ankle_width_m: dict[str, float]
    asis_trochanter_m: dict[str, float | None] = field(default_factory=lambda: {"right": None, "left": None})
    inter_asis_m: float | None = None
    tibial_torsion_rad: dict[str, float] = field(default_factory=lambda: {"right": 0.0, "left": 0.0})
    marker_diameter_m: float = DEFAULT_MARKER_DIAMETER_M
    sole_delta_m: dict[str, float] = field(default_factory=lambda: {"right": 0.0, "left": 0.0})
    body_mass_kg: float | None = None
    height_m: float | None = None
    sources: dict[str, str] = field(default_factory=dict)

    def asis_trochanter(self, side: str) -> float:
        d = self.asis_trochanter_m.get(side)
        return float(d) if d is not None else 1e-3 * (0.1288 * 1e3 * self.leg_length_m[side] - 48.56)

    @classmethod
    def from_vsk(cls, path: str | Path, marker_diameter_m: float | None = None) -> Subject:
        """The measurements of a Plug-in Gait ``.vsk``; a missing or implausible required one is an InputError naming it."""
        return cls.from_sources(vsk=Path(path), map_marker_diameter_m=marker_diameter_m)

    @classmethod
    def from_sources(
        cls,
        *,
        vsk: Path | None = None,
        c3d: Path | MarkerTrial | None = None,
        map_marker_diameter_m: float | None = None,
    ) -> Subject:
        """The measurements from a ``.vsk`` and the static trial's C3D (the ``.vsk`` wins where both hold one), the
        marker diameter else from the marker map, else Plug-in Gait's 14 mm. ``c3d`` is the file, or the trial read from
        it (its kept metadata: no second read). A required measurement found in neither
        is one InputError naming it and the places looked in; an implausible one names its value and range."""
        places: list[tuple[str, Path, dict[str, float]]] = []
        if vsk is not None:
            places.append((".vsk", vsk, read_vsk(vsk)))
        if isinstance(c3d, MarkerTrial):
            if c3d.meta.get("format") == "c3d":
                groups = trial_metadata(c3d).groups
                places += [(f"C3D {g}", Path(c3d.source), groups.get(g, {})) for g in SUBJECT_GROUPS]
        elif c3d is not None and Path(c3d).suffix.lower() == ".c3d":
            groups = read_c3d_metadata(c3d).groups
            places += [(f"C3D {g}", Path(c3d), groups.get(g, {})) for g in SUBJECT_GROUPS]
        values: dict[str, float] = {}
        sources: dict[str, str] = {}
        for m in MEASUREMENTS:
            for side in LEGS if m.sided else (None,):
                key = measurement_names(m, side)[0]
                found = _look_up(m, side, places)
                if found is None:
                    if m.required:
                        looked = " nor ".join(f"{p} ({where})" for where, p, _ in _distinct(places)) or "no file"
                        raise InputError(
                            places[0][1] if places else None,
                            key,
                            f"missing: not in {looked}; CGM1 needs each leg's length and knee and ankle widths (mm)",
                        )
                    continue
                where, path, value = found
                _check_range(m, key, value, path)
                values[key], sources[key] = value, where
        diameter = values.get("MarkerDiameter")
        if diameter is None:
            if map_marker_diameter_m is not None:
                diameter, sources["MarkerDiameter"] = 1e3 * map_marker_diameter_m, "marker map"
            else:
                diameter, sources["MarkerDiameter"] = 1e3 * DEFAULT_MARKER_DIAMETER_M, "Plug-in Gait's default"

        def per_side(name: str, scale: float = 1e-3, default: float | None = None) -> dict:
            return {s: (values[_LONG[s] + name] * scale if _LONG[s] + name in values else default) for s in LEGS}

        iad, mass, height = (values.get(k) for k in ("InterAsisDistance", "Bodymass", "Height"))
        return cls(
            leg_length_m=per_side("LegLength"),
            knee_width_m=per_side("KneeWidth"),
            ankle_width_m=per_side("AnkleWidth"),
            asis_trochanter_m=per_side("AsisTrocanterDistance"),
            inter_asis_m=None if iad is None else iad / 1e3,
            tibial_torsion_rad=per_side("TibialTorsion", -1.0, 0.0),  # Nexus's sign is the opposite of bonepose's
            marker_diameter_m=diameter / 1e3,
            sole_delta_m=per_side("SoleDelta", 1e-3, 0.0),
            body_mass_kg=mass,
            height_m=None if height is None else height / 1e3,
            sources=sources,
        )

    def measurements(self) -> dict[str, dict]:
        """Every measurement used, as summary.json lists it: ``{name: {"value", "unit", "from"}}`` in Nexus's units
        and signs (a tibial torsion as Nexus stores it, radians, − bonepose's)."""
        out: dict[str, dict] = {}
        per_side = {
            "LegLength": self.leg_length_m,
            "KneeWidth": self.knee_width_m,
            "AnkleWidth": self.ankle_width_m,
            "AsisTrocanterDistance": self.asis_trochanter_m,
            "SoleDelta": self.sole_delta_m,
        }
        for m in MEASUREMENTS:
            for s in LEGS if m.sided else (None,):
                key = measurement_names(m, s)[0]
                if key not in self.sources:
                    continue
                if m.name == "TibialTorsion":
                    value: float | None = -self.tibial_torsion_rad[s]  # type: ignore[index]
                elif m.name in per_side:
                    v = per_side[m.name][s]  # type: ignore[index]
                    value = None if v is None else 1e3 * v
                else:
                    value = {
                        "InterAsisDistance": None if self.inter_asis_m is None else 1e3 * self.inter_asis_m,
                        "MarkerDiameter": 1e3 * self.marker_diameter_m,
                        "Bodymass": self.body_mass_kg,
                        "Height": None if self.height_m is None else 1e3 * self.height_m,
                    }[m.name]
                out[key] = {"value": value, "unit": m.unit, "from": self.sources[key]}
        return out


def _look_up(m: _Measurement, side: str | None, places: list) -> tuple[str, Path, float] | None:
    """The first place that holds measurement ``m`` under either of its names, as (where, file, value)."""
    for where, path, params in places:
        for name in measurement_names(m, side):
            if name in params:
                value = params[name]
                if m.zero_is_absent and value == 0.0:
                    continue
                return where, path, value
    return None


def _distinct(places: list) -> list:
    """One entry per file and kind of place, for the message (a C3D's two groups are one place)."""
    seen, out = set(), []
    for where, path, params in places:
        key = (where.split()[0], path)
        if key not in seen:
            seen.add(key)
            out.append(((where if where == ".vsk" else "its PROCESSING and SUBJECTS groups"), path, params))
    return out


def _check_range(m: _Measurement, name: str, value: float, path: Path) -> None:
    if math.isfinite(value) and m.low <= value <= m.high:
        return
    if m.unit == "rad":
        hint = " (it looks like degrees: Nexus stores angles in radians)" if math.isfinite(value) else ""
        raise InputError(path, name, f"is {value:g}; expected radians within ±{m.high:.4g}{hint}")
    hint = " (in metres? Vicon writes mm)" if m.unit == "mm" and 0 < value < 1 else ""
    raise InputError(path, name, f"is {value:g}; expected {m.low:g} to {m.high:g} {m.unit}{hint}")
