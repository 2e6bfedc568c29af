"""Marker maps: which markers sit on which segment, in YAML.

A map names, for the pelvis and for each side's thigh and shank, the
*cluster* markers tracked during movement and the *landmarks* palpated in
the static trial. Format (see ``src/bonepose/data/markermaps/`` for complete ones)::

    name: OpenSim Gait2354 marker set
    pelvis:
      cluster: [R.ASIS, L.ASIS, V.Sacral]
      landmarks: {asis_r: R.ASIS, asis_l: L.ASIS, sacrum: V.Sacral}
    right:
      thigh:
        cluster: [R.Thigh.Upper, R.Thigh.Front, R.Thigh.Rear]
        landmarks: {epicondyle_lat: R.Knee.Lat, epicondyle_med: R.Knee.Med}
      shank:
        cluster: [R.Shank.Upper, R.Shank.Front, R.Shank.Rear]
        landmarks: {malleolus_lat: R.Ankle.Lat, malleolus_med: R.Ankle.Med}
    left: {...}

A side may also have a ``foot`` with landmarks ``heel`` and ``toe``; the
model then gets a foot segment when asked (``calibrate(..., feet=...)``).

A Plug-in Gait thigh may name a knee alignment device's static markers,
``kad_axis``, ``kad_1`` and ``kad_2`` (KAX, KD1, KD2): CGM1 then calibrates
that knee from the KAD (:mod:`bonepose.cgm1.model`); bonepose's own model reads
them from the static but does not use them.

The pelvis needs ``asis_r``, ``asis_l`` and either ``sacrum`` or both
``psis_r`` and ``psis_l``. The order of a cluster matters for DM, which builds
its frame from the first three markers. YAML is read with ``safe_load``.

**Marker sets without medial landmarks** (Plug-in Gait): give the thigh a
``width_m`` (the knee width) instead of ``epicondyle_med``, and the shank a
``width_m`` (the ankle width) instead of ``malleolus_med``, plus the map's
``marker_diameter_m``. Calibration then puts the joint centre
``width/2 + diameter/2`` medial of the lateral marker, along the pelvis's
medio-lateral axis. The widths can also come from a Vicon ``.vsk``
(:func:`bonepose.io.vsk.read_vsk`; the CLI's ``--vsk``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from bonepose.exceptions import InputError
from bonepose.io.shipped import resolve_map
from bonepose.model import LEGS

__all__ = [
    "SegmentMarkers",
    "MarkerMap",
    "load_markermap",
    "load_yaml",
    "markermap_from_dict",
    "LANDMARKS",
    "SIDES",
    "MAX_MAP_BYTES",
]

SIDES = LEGS  # the legs a map names
LANDMARKS = {
    "pelvis": (("asis_r", "asis_l"), ("sacrum", "psis_r", "psis_l")),
    "thigh": (("epicondyle_lat", "epicondyle_med"), ("kad_axis", "kad_1", "kad_2")),
    "shank": (("malleolus_lat", "malleolus_med"), ()),
    "foot": (("heel", "toe"), ()),
}


@dataclass(frozen=True)
class SegmentMarkers:
    cluster: tuple[str, ...]
    landmarks: dict[str, str]
    width_m: float | None = None


@dataclass(frozen=True)
class MarkerMap:
    name: str
    pelvis: SegmentMarkers
    sides: dict[str, dict[str, SegmentMarkers]]
    source: str = "<memory>"
    marker_diameter_m: float = 0.014

    def with_widths(self, widths: dict[tuple[str, str], float]) -> MarkerMap:
        """A copy with ``{(side, "thigh"|"shank"): width_m}`` set (e.g. from a .vsk)."""
        sides = {
            side: {k: SegmentMarkers(v.cluster, v.landmarks, widths.get((side, k), v.width_m)) for k, v in segs.items()}
            for side, segs in self.sides.items()
        }
        return MarkerMap(self.name, self.pelvis, sides, self.source, self.marker_diameter_m)

    def segment(self, kind: str, side: str | None = None) -> SegmentMarkers:
        if kind == "pelvis":
            return self.pelvis
        if side not in self.sides or kind not in self.sides[side]:
            raise InputError(self.source, f"{side}.{kind}", "not in the marker map")
        return self.sides[side][kind]


def _segment(raw: object, source: str, key: str, kind: str) -> SegmentMarkers:
    if not isinstance(raw, dict):
        raise InputError(source, key, "expected a mapping with 'cluster' and 'landmarks'")
    unknown = set(raw) - {"cluster", "landmarks", "width_m"}
    if unknown:
        raise InputError(
            source, f"{key}.{sorted(unknown)[0]}", "unknown key; expected 'cluster', 'landmarks' and 'width_m'"
        )
    width = raw.get("width_m")
    if width is not None and (not isinstance(width, (int, float)) or not 0.02 < float(width) < 0.3):
        raise InputError(source, f"{key}.width_m", f"expected a joint width in m between 0.02 and 0.3, found {width!r}")
    cluster = raw.get("cluster")
    if not isinstance(cluster, list) or not all(isinstance(c, str) for c in cluster) or not cluster:
        raise InputError(source, f"{key}.cluster", "expected a non-empty list of marker labels")
    if len(set(cluster)) != len(cluster):
        raise InputError(source, f"{key}.cluster", "a marker is listed twice")
    lm = raw.get("landmarks", {}) or {}
    if not isinstance(lm, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in lm.items()):
        raise InputError(source, f"{key}.landmarks", "expected a mapping of landmark name to marker label")
    required, alternatives = LANDMARKS[kind]
    for r in required:
        if r not in lm and not (r.endswith("_med") and width is not None):
            hint = " (or give the segment a width_m)" if r.endswith("_med") else ""
            raise InputError(source, f"{key}.landmarks.{r}", f"required landmark is missing{hint}")
    if kind == "pelvis" and "sacrum" not in lm and not {"psis_r", "psis_l"} <= set(lm):
        raise InputError(source, f"{key}.landmarks", "expected 'sacrum' or both 'psis_r' and 'psis_l'")
    allowed = set(required) | set(alternatives)
    extra = sorted(set(lm) - allowed)
    if extra:
        raise InputError(
            source, f"{key}.landmarks.{extra[0]}", f"unknown landmark; expected {', '.join(sorted(allowed))}"
        )
    return SegmentMarkers(cluster=tuple(cluster), landmarks=dict(lm), width_m=None if width is None else float(width))


#: The largest marker map read (bytes), and the deepest nesting accepted.
MAX_MAP_BYTES = 1 << 20
MAX_DEPTH = 8


class _StrictLoader(yaml.SafeLoader):
    """safe_load, refusing duplicate keys (the last copy would silently win) and aliases (a 'billion laughs' map)."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.constructor.ConstructorError(
                None, None, "an alias (*name) is not allowed in a marker map", event.start_mark
            )
        return super().compose_node(parent, index)

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {key!r} is given twice", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


class _Refused(Exception):
    """The fast loader met what the strict loader refuses: the strict one then reads the map and says where."""


_CLoader = getattr(yaml, "CSafeLoader", None)


if _CLoader is not None:

    class _FastLoader(_CLoader):  # type: ignore[misc,valid-type]
        """libyaml's safe loader, giving up (:class:`_Refused`) on a duplicate key; aliases are found in its events first."""

        def construct_mapping(self, node: Any, deep: bool = False) -> Any:
            keys = [self.construct_object(k, deep=deep) for k, _ in node.value]
            try:
                if len(set(keys)) != len(keys):
                    raise _Refused()
            except TypeError:  # an unhashable key: the strict loader says so
                raise _Refused() from None
            return super().construct_mapping(node, deep=deep)


def load_yaml(text: str, *, fast: bool = True) -> object:
    """A map's YAML: by libyaml (C, 7x faster) where it is installed and the map is valid, else (or ``fast=False``) by the strict Python loader.

    The strict loader refuses duplicate keys and aliases. Only a valid map
    is read by the fast loader; anything it would refuse or fail on is read
    again by the strict loader, which raises the error (its messages and line
    numbers are the ones bonepose reports) or accepts.
    """
    if fast and _CLoader is not None:
        try:
            # an alias is written *name: a text without '*' has none, and needs no pass over its events
            if "*" not in text or not any(isinstance(e, yaml.AliasEvent) for e in yaml.parse(text, Loader=_CLoader)):
                return yaml.load(text, Loader=_FastLoader)  # noqa: S506 - a CSafeLoader subclass
        except (_Refused, yaml.YAMLError, RecursionError):
            pass
    return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass


def _depth(x: object, d: int = 0) -> int:
    if d > MAX_DEPTH:
        return d
    if isinstance(x, dict):
        return max([_depth(v, d + 1) for v in x.values()], default=d + 1)
    if isinstance(x, list):
        return max([_depth(v, d + 1) for v in x], default=d + 1)
    return d


def load_markermap(path: str | Path) -> MarkerMap:
    """Read and check a marker map YAML file (UTF-8, at most 1 MiB, no aliases, no duplicate keys).

    ``path`` may also be the name of a map bonepose ships (:mod:`bonepose.io.shipped`): ``plugin_gait``,
    ``opensim_gait2354``, ``paper_simulation``.

    Examples
    --------
    >>> m = load_markermap("opensim_gait2354")
    >>> m.pelvis.cluster
    ('R.ASIS', 'L.ASIS', 'V.Sacral')
    >>> m.pelvis.landmarks["sacrum"]
    'V.Sacral'
    """
    path = resolve_map(path, "marker map")
    src = str(path)
    try:
        if path.stat().st_size > MAX_MAP_BYTES:
            raise InputError(
                path, None, f"is {path.stat().st_size} bytes; a marker map is at most {MAX_MAP_BYTES} bytes"
            )
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(path, None, "marker map not found") from None
    except IsADirectoryError:
        raise InputError(path, None, "is a folder; expected a marker map (YAML)") from None
    except UnicodeDecodeError as e:
        raise InputError(path, None, f"not UTF-8 text ({e.reason} at byte {e.start}); save the map as UTF-8") from None
    try:
        raw = load_yaml(text)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f"line {mark.line + 1}" if mark is not None else None
        raise InputError(path, where, f"not a valid marker map: {e.problem or e.context}") from None
    except yaml.YAMLError as e:
        raise InputError(path, None, f"not valid YAML ({e.__class__.__name__})") from None
    except RecursionError:
        raise InputError(path, None, "nested too deeply to be a marker map") from None
    if _depth(raw) > MAX_DEPTH:
        raise InputError(path, None, f"nested more than {MAX_DEPTH} levels deep; a marker map is at most 4")
    return markermap_from_dict(raw, src)


def markermap_from_dict(raw: object, source: str = "<memory>") -> MarkerMap:
    if not isinstance(raw, dict):
        raise InputError(source, None, "expected a mapping at the top level")
    unknown = set(raw) - {"name", "pelvis", "marker_diameter_m", *SIDES}
    if unknown:
        raise InputError(
            source, sorted(unknown)[0], "unknown key; expected name, marker_diameter_m, pelvis, right, left"
        )
    diameter = raw.get("marker_diameter_m", 0.014)
    if not isinstance(diameter, (int, float)) or not 0 <= float(diameter) < 0.05:
        raise InputError(source, "marker_diameter_m", f"expected a marker diameter in m below 0.05, found {diameter!r}")
    if "pelvis" not in raw:
        raise InputError(source, "pelvis", "required")
    pelvis = _segment(raw["pelvis"], source, "pelvis", "pelvis")
    sides: dict[str, dict[str, SegmentMarkers]] = {}
    for side in SIDES:
        if side not in raw:
            continue
        s = raw[side]
        if not isinstance(s, dict):
            raise InputError(source, side, "expected a mapping with 'thigh' and 'shank'")
        bad = set(s) - {"thigh", "shank", "foot"}
        if bad:
            raise InputError(source, f"{side}.{sorted(bad)[0]}", "unknown segment; expected thigh, shank, foot")
        sides[side] = {k: _segment(s[k], source, f"{side}.{k}", k) for k in ("thigh", "shank", "foot") if k in s}
        for k in ("thigh", "shank"):
            if k not in sides[side]:
                raise InputError(source, f"{side}.{k}", "required")
    if not sides:
        raise InputError(source, "right/left", "the map needs at least one side")
    owner: dict[str, str] = {}
    for key, seg in [
        ("pelvis", pelvis),
        *((f"{side}.{k}", v) for side, segs in sides.items() for k, v in segs.items()),
    ]:
        for m in seg.cluster:
            if m in owner and owner[m] != key:
                raise InputError(
                    source, f"{key}.cluster", f"marker {m} is also on {owner[m]}; a marker moves with one segment only"
                )
            owner[m] = key
    if not isinstance(raw.get("name", ""), str):
        raise InputError(source, "name", "expected a text")
    return MarkerMap(
        name=str(raw.get("name", Path(source).stem)),
        pelvis=pelvis,
        sides=sides,
        source=source,
        marker_diameter_m=float(diameter),
    )
