"""One trial's gait outputs from its poses and markers: the direction of progression, the clinical angles, the events, the cycles and
the spatio-temporal parameters, as :func:`bonepose.lab.pipeline.reconstruct_files` writes them.

The events the cycles are cut from (``events="auto"``): the C3D's own EVENT
section when it has heel strikes on both sides, else the markers'
(:func:`.events.zeni_events`). Force-plate events (a C3D's platforms, or a
GRF ``.mot`` given) are written beside them, and how far the markers' heel
strikes and toe offs fall from them is in the summary.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError
from bonepose.gait.cycles import Cycle, cycle_tables, gait_cycles, spatiotemporal
from bonepose.gait.events import (
    GaitEvent,
    events_table,
    force_plate_events,
    read_c3d_events,
    read_c3d_plates,
    read_grf_mot,
    zeni_events,
)
from bonepose.gait.kinematics import COMPONENTS, JOINTS, clinical_angles
from bonepose.gait.progression import parse_direction, progression_direction
from bonepose.io.markermap import MarkerMap
from bonepose.io.trial import MarkerTrial
from bonepose.model import Model, Poses

Array = NDArray[np.float64]

__all__ = [
    "EVENT_SOURCES",
    "MAX_EVENT_DISAGREEMENT_S",
    "MIN_HEEL_EXCURSION_M",
    "NORMATIVE_COLUMNS",
    "AGREEMENT_COLUMNS",
    "event_agreement",
    "GaitMarkers",
    "GaitResult",
    "gait_markers",
    "gait_outputs",
    "read_normative",
]

#: The columns of :func:`event_agreement`.
AGREEMENT_COLUMNS = (
    "side",
    "event",
    "force_plate_frame",
    "force_plate_time_s",
    "markers_frame",
    "difference_frames",
    "difference_ms",
)
#: A normative band's columns (a CSV the user supplies): joint and component as in angles.csv, percent 0–100, mean and SD (deg).
NORMATIVE_COLUMNS = ("joint", "component", "percent", "mean_deg", "sd_deg")

#: Where the cycles' events come from.
EVENT_SOURCES = ("auto", "markers", "force_plate", "c3d")
#: A mean gap (s) between the markers' heel strikes and the plates' above which a run is warned: Zeni's heel strikes
#: fall within about 20 ms of the plates' in level walking, a forefoot landing (stairs) 100 ms or more from them.
MAX_EVENT_DISAGREEMENT_S = 0.05
#: A heel that moves less than this (m) fore and aft of the pelvis over the whole trial is not walking: standing
#: sways it by a few centimetres, a step moves it by a stride's half (0.3 m and more, a child's included).
MIN_HEEL_EXCURSION_M = 0.10


@dataclass
class GaitMarkers:
    """The markers the gait outputs need, (N, 3) m each, NaN where missing: each side's heel and toe, and a pelvis point (sacrum or mid-PSIS)."""

    heel: dict[str, Array] = field(default_factory=dict)
    toe: dict[str, Array] = field(default_factory=dict)
    pelvis: Array | None = None


@dataclass
class GaitResult:
    """What :func:`gait_outputs` found: the tables to write, the summary's part and the warnings."""

    forward: Array
    angles: dict[tuple[str, str], Array]
    events: list[GaitEvent]
    cycles: list[Cycle]
    tables: dict[str, Mapping[str, list | NDArray]]
    summary: dict
    warnings: list[str]


def gait_markers(trial: MarkerTrial, mmap: MarkerMap, sides: tuple[str, ...]) -> GaitMarkers:
    """The heel, toe and pelvis-point markers of ``trial`` (a :class:`~bonepose.io.trial.MarkerTrial`) named by the marker map."""
    out = GaitMarkers()

    def take(label: str) -> Array | None:
        return trial.select([label], absent="nan")[:, 0] if label in trial.labels else None

    for side in sides:
        foot = mmap.sides.get(side, {}).get("foot")
        if foot is None:
            continue
        heel, toe = take(foot.landmarks["heel"]), take(foot.landmarks["toe"])
        if heel is not None:
            out.heel[side] = heel
        if toe is not None:
            out.toe[side] = toe
    pl = mmap.pelvis.landmarks
    back = [take(pl[k]) for k in (("sacrum",) if "sacrum" in pl else ("psis_r", "psis_l")) if k in pl]
    placed = [b for b in back if b is not None]
    if back and len(placed) == len(back):
        out.pelvis = np.mean(placed, axis=0)
    return out


def _walking_sides(
    sides: list[str], heel: Mapping[str, Array], pelvis: Array, forward: Array, warnings: list[str]
) -> list[str]:
    """The sides whose heel (N, 3) m moves at least :data:`MIN_HEEL_EXCURSION_M` fore and aft of the pelvis (N, 3)
    along ``forward`` over the trial; a warning for each that does not (no marker events are found there)."""
    out = []
    for s in sides:
        rel = (heel[s] - pelvis) @ forward
        rel = rel[np.isfinite(rel)]
        excursion = float(np.ptp(rel)) if rel.size else 0.0
        if excursion >= MIN_HEEL_EXCURSION_M:
            out.append(s)
        else:
            warnings.append(
                f"the {s} heel moves {1e3 * excursion:.0f} mm fore and aft of the pelvis over the trial (a step moves it "
                f"{1e3 * MIN_HEEL_EXCURSION_M:.0f} mm or more): no walking there, so no marker events and no cycles"
            )
    return out


def gait_outputs(
    model: Model,
    poses: Poses,
    time_s: Array,
    rate_hz: float,
    markers: GaitMarkers,
    *,
    posed: NDArray[np.bool_],
    trial_path: Path | None = None,
    trial_meta: dict | None = None,
    progression: str = "auto",
    grf: Path | None = None,
    events: str = "auto",
    flagged: NDArray[np.bool_] | None = None,
) -> GaitResult:
    """The gait outputs of one reconstructed trial; ``posed`` (N,) marks the frames with every segment's pose, ``flagged``
    (N,) the frames the outputs mark as doubtful (``cycles.csv``'s ``flagged_frames``)."""
    if events not in EVENT_SOURCES:
        raise InputError(None, "--events", f"expected one of {', '.join(EVENT_SOURCES)}, got {events!r}")
    warnings: list[str] = []
    if progression == "auto":
        forward = progression_direction(poses.p[:, 0], poses.R[:, 0, :, 0])
    else:
        forward = parse_direction(progression)
    toe_heel = {s: (markers.toe[s], markers.heel[s]) for s in markers.toe if s in markers.heel}
    angles = clinical_angles(model, poses, forward, toe_heel)
    sides = sorted({s for (_, s) in angles}, key=("right", "left").index)

    pelvis_point = markers.pelvis if markers.pelvis is not None else poses.p[:, 0]
    have = [s for s in sides if s in markers.heel and s in markers.toe]
    walking = _walking_sides(have, markers.heel, pelvis_point, forward, warnings)
    found: dict[str, list[GaitEvent]] = {
        "markers": zeni_events(
            {s: markers.heel[s] for s in walking},
            {s: markers.toe[s] for s in walking},
            pelvis_point,
            forward,
            time_s,
            rate_hz,
        )
    }
    if len(have) < len(sides):
        warnings.append(
            f"no heel and toe markers for the {', '.join(s for s in sides if s not in have)} side in the map or the trial: no marker events there"
        )
    is_c3d = trial_path is not None and trial_path.suffix.lower() == ".c3d"
    feet = {
        s: np.stack(
            [
                cast(Array, markers.heel.get(s, markers.toe.get(s))),
                cast(Array, markers.toe.get(s, markers.heel.get(s))),
            ],
            axis=1,
        )
        for s in sides
        if s in markers.heel or s in markers.toe
    }
    plates = []
    if grf is not None:
        plates = read_grf_mot(grf)
        t0, t1 = float(plates[0].time_s[0]), float(plates[0].time_s[-1])
        if t1 < time_s[0] or t0 > time_s[-1]:
            raise InputError(
                grf,
                "time",
                f"{t0:g}–{t1:g} s does not overlap the trial's {time_s[0]:g}–{time_s[-1]:g} s: the plates and the "
                "markers must share one clock",
            )
    elif is_c3d and trial_path is not None:
        plates = read_c3d_plates(trial_path, np.asarray((trial_meta or {}).get("lab_to_bonepose", np.eye(3))))
    if plates and feet:
        found["force_plate"], w = force_plate_events(plates, feet, time_s, rate_hz)
        warnings += w
    if is_c3d and trial_path is not None:
        try:
            found["c3d"] = read_c3d_events(trial_path, rate_hz, len(time_s))
        except InputError as e:
            if events == "c3d":
                raise
            warnings.append(f"the C3D's own events are not used: {e}")
    if events == "auto":
        c3d = found.get("c3d", [])
        use = (
            "c3d"
            if all(any(e.side == s and e.event == "heel_strike" for e in c3d) for s in sides) and c3d
            else "markers"
        )
    else:
        use = events
        if use not in found:
            raise InputError(
                trial_path,
                "--events",
                f"{use} events asked for, but the trial has none ({'no force plates or --grf' if use == 'force_plate' else 'not a C3D'})",
            )
    cycles = gait_cycles(found[use], time_s, posed)
    for s in sides:
        if not any(c.side == s for c in cycles):
            warnings.append(
                f"no complete gait cycle on the {s} side (two heel strikes with a pose between them): cycles.csv and the report have none there"
            )
    per, mean = cycle_tables(angles, cycles, time_s, flagged)
    st = spatiotemporal(cycles, found[use], markers.heel, forward, time_s)
    all_events = sorted((e for v in found.values() for e in v), key=lambda e: (e.frame, e.side, e.event, e.source))
    agreement = _agreement(found["markers"], found["force_plate"]) if "force_plate" in found else None
    hs = (agreement or {}).get("heel_strike", {})
    if hs.get("mean_frames") is not None and hs["mean_frames"] / rate_hz > MAX_EVENT_DISAGREEMENT_S:
        warnings.append(
            f"the markers' heel strikes fall {1e3 * hs['mean_frames'] / rate_hz:.0f} ms ({hs['mean_frames']:.1f} frames) on average from the force plates' "
            f"(above {1e3 * MAX_EVENT_DISAGREEMENT_S:.0f} ms: a forefoot landing, as on stairs, is not Zeni's heel strike); the cycles use the {use} events "
            "(--events force_plate for the plates')"
        )
    summary = {
        "progression": {"rule": progression, "forward_lab_axis": [float(x) for x in forward]},
        "events": {
            "cycles_from": use,
            "counts": {
                src: {
                    s: {k: sum(1 for e in v if e.side == s and e.event == k) for k in ("heel_strike", "toe_off")}
                    for s in ("right", "left")
                }
                for src, v in found.items()
            },
            **({"markers_vs_force_plate_frames": agreement} if agreement is not None else {}),
        },
        "cycles": {s: sum(1 for c in cycles if c.side == s) for s in ("right", "left")},
        "spatiotemporal": {st["side"][k]: {c: st[c][k] for c in st if c != "side"} for k in range(len(st["side"]))},
    }
    tables: dict[str, Mapping[str, list | NDArray]] = {
        "events.csv": events_table(all_events),
        "cycles.csv": per,
        "cycles_mean.csv": mean,
        "spatiotemporal.csv": st,
    }
    return GaitResult(
        forward=forward,
        angles=angles,
        events=all_events,
        cycles=cycles,
        tables=tables,
        summary=summary,
        warnings=warnings,
    )


def _agreement(markers: list[GaitEvent], plates: list[GaitEvent], window: int = 15) -> dict:
    """Per event kind, how many force-plate events have a marker event within ``window`` frames, and the mean and largest gap (frames)."""
    out = {}
    for kind in ("heel_strike", "toe_off"):
        gaps = []
        for p in (e for e in plates if e.event == kind):
            near = [
                abs(m.frame - p.frame)
                for m in markers
                if m.side == p.side and m.event == kind and abs(m.frame - p.frame) <= window
            ]
            if near:
                gaps.append(min(near))
        out[kind] = {
            "matched": len(gaps),
            "of": sum(1 for e in plates if e.event == kind),
            "mean_frames": float(np.mean(gaps)) if gaps else None,
            "max_frames": int(max(gaps)) if gaps else None,
        }
    return out


def read_normative(path: Path) -> dict[str, list]:
    """A normative band (:data:`NORMATIVE_COLUMNS`, CSV); a missing column or a bad cell is an InputError naming it."""

    try:
        with open(path, encoding="utf-8-sig", newline="") as f:  # a byte-order mark, as Excel writes one, is read past
            rows = list(csv.DictReader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise InputError(path, None, f"cannot be read as CSV ({e})") from None
    if not rows:
        raise InputError(path, None, f"no rows; expected the columns {', '.join(NORMATIVE_COLUMNS)}")
    missing = [c for c in NORMATIVE_COLUMNS if c not in rows[0]]
    if missing:
        raise InputError(path, "header", f"no column {missing[0]!r}; expected {', '.join(NORMATIVE_COLUMNS)}")
    out: dict[str, list] = {c: [] for c in NORMATIVE_COLUMNS}
    for k, row in enumerate(rows, start=2):
        if row["joint"] not in JOINTS or row["component"] not in COMPONENTS:
            raise InputError(
                path,
                f"line {k}",
                f"joint {row['joint']!r} and component {row['component']!r}; expected one of {', '.join(JOINTS)} and of {', '.join(COMPONENTS)}",
            )
        try:
            vals = [float(row[c]) for c in ("percent", "mean_deg", "sd_deg")]
        except ValueError:
            raise InputError(path, f"line {k}", "percent, mean_deg and sd_deg must be numbers") from None
        if not (0.0 <= vals[0] <= 100.0 and all(np.isfinite(vals)) and vals[2] >= 0):
            raise InputError(path, f"line {k}", "expected percent in 0–100, a finite mean and an SD of at least 0")
        out["joint"].append(row["joint"])
        out["component"].append(row["component"])
        for c, v in zip(("percent", "mean_deg", "sd_deg"), vals, strict=True):
            out[c].append(v)
    return out


def event_agreement(events: list[GaitEvent], rate_hz: float, window: int = 15) -> dict[str, list]:
    """Each force-plate event beside the nearest marker event of its side and kind within ``window`` frames (:data:`AGREEMENT_COLUMNS`;
    markers minus plate, empty where none is that near)."""
    out: dict[str, list] = {c: [] for c in AGREEMENT_COLUMNS}
    marks = [e for e in events if e.source == "markers"]
    for p in (e for e in events if e.source == "force_plate"):
        near = sorted(
            (abs(m.frame - p.frame), m.frame)
            for m in marks
            if m.side == p.side and m.event == p.event and abs(m.frame - p.frame) <= window
        )
        m = near[0][1] if near else None
        d = None if m is None else m - p.frame
        row = (p.side, p.event, p.frame, p.time_s, m, d, None if d is None else 1000.0 * d / rate_hz)
        for c, v in zip(AGREEMENT_COLUMNS, row, strict=True):
            out[c].append(float("nan") if v is None else v)
    return out
