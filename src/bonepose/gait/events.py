"""Gait events, heel strike and toe off per side, from three sources.

- **Markers** (:func:`zeni_events`), after Zeni et al. (2008), Gait Posture
  27:710–714: along the direction of progression, a foot's heel strikes
  where the heel is furthest ahead of the pelvis (a local maximum of
  ``(heel − pelvis) · forward``) and it leaves the ground where the toe is
  furthest behind (a local minimum of ``(toe − pelvis) · forward``). It
  needs no force plate and works over ground and on a treadmill. An extremum
  counts when it lies in the upper half of the signal's range
  (:data:`ZENI_HEIGHT`), stands out of it by at least
  :data:`ZENI_PROMINENCE` of the range, lies at least
  :data:`MIN_EVENT_GAP_S` from the last of its kind, with finite data for :data:`EDGE_FRAMES` frames
  on each side; an extremum on the trial's first or last frame is not one.
  The heel reaches its furthest point a little before it lands (the swing
  leg retracts), so each heel strike is then moved to the heel's lowest
  point within :data:`HEEL_LANDING_S` after it: where its vertical velocity
  turns from down to up, to the nearest frame. On subject01 this brings the
  marker heel strikes from 1.2–1.8 frames before the force plate's to
  within 0.6 of it; ``refine=False`` keeps Zeni's frames, as does a heel whose height is missing there.
- **Force plates** (:func:`force_plate_events`): a contact is a stretch
  where the plate's vertical force exceeds :data:`CONTACT_THRESHOLD_N`, or
  the plate's own noise floor when that is higher (the median of its
  unloaded samples, those under 10% of its peak, plus
  :data:`NOISE_SIGMAS` robust SDs: a plate whose unloaded signal wanders by
  tens of newtons), after gaps shorter than :data:`MIN_GAP_S` are closed and
  stretches shorter than :data:`MIN_CONTACT_S` dropped (unless the recording
  cuts them). Its first sample is
  a heel strike and its last a toe off, each only when the plate was
  unloaded for :data:`MIN_GAP_S` on that side of it within the recording (a
  contact under way when the recording starts has no heel strike in it). The foot is the one
  whose heel and toe are nearest the centre of pressure in the middle of the
  contact, within :data:`MAX_COP_DISTANCE_M`. Plates come from an OpenSim
  GRF ``.mot`` (:func:`read_grf_mot`) or a C3D's force platforms
  (:func:`read_c3d_plates`).
- **A C3D's EVENT section** (:func:`read_c3d_events`): Vicon's ``Foot Strike``
  and ``Foot Off`` with their ``Right``/``Left`` contexts, the time of an
  event being ``(frame − 1) / rate`` in the file's own frame numbers.

Every event is a :class:`GaitEvent`: side, event (``heel_strike`` or
``toe_off``), the marker frame (0-based, the nearest), its time (s, the
marker trial's clock) and its source (``markers``, ``force_plate``, ``c3d``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError
from bonepose.gait.peaks import find_peaks
from bonepose.io.mot import read_mot
from bonepose.signal import true_runs

Array = NDArray[np.float64]

__all__ = [
    "GaitEvent",
    "Plate",
    "EVENT_KINDS",
    "EVENT_COLUMNS",
    "ZENI_HEIGHT",
    "ZENI_PROMINENCE",
    "MIN_EVENT_GAP_S",
    "EDGE_FRAMES",
    "HEEL_LANDING_S",
    "CONTACT_THRESHOLD_N",
    "NOISE_SIGMAS",
    "MIN_GAP_S",
    "MIN_CONTACT_S",
    "MAX_COP_DISTANCE_M",
    "zeni_events",
    "force_plate_events",
    "read_grf_mot",
    "read_c3d_plates",
    "read_c3d_events",
    "events_table",
]

EVENT_KINDS = ("heel_strike", "toe_off")
EVENT_COLUMNS = ("side", "event", "frame", "time_s", "source")
#: An extremum of Zeni's signals counts above this share of the signal's range (from its minimum) ...
ZENI_HEIGHT = 0.5
#: ... and with a prominence of at least this share of the range (a step is most of it; a wobble of the marker a few mm).
ZENI_PROMINENCE = 0.05
#: The least time (s) between two events of one kind on one side.
MIN_EVENT_GAP_S = 0.35
#: How long after Zeni's heel extremum (s) the heel's landing is looked for.
HEEL_LANDING_S = 0.1
#: The finite frames needed on each side of an extremum.
EDGE_FRAMES = 2
#: A plate is in contact where its vertical force exceeds this (N).
CONTACT_THRESHOLD_N = 20.0
#: ... or the plate's noise floor, its unloaded median plus this many robust SDs (1.4826 MAD), when that is higher.
NOISE_SIGMAS = 8.0
#: Gaps in a contact shorter than this (s) are closed; contacts shorter than this (s) are not a foot's.
MIN_GAP_S = 0.02
MIN_CONTACT_S = 0.1
#: A contact is given to a foot only when its heel or toe is this close (m, horizontally) to the centre of pressure.
MAX_COP_DISTANCE_M = 0.3


@dataclass(frozen=True)
class GaitEvent:
    """One event: ``side`` (right, left), ``event`` (heel_strike, toe_off), marker ``frame`` (0-based), ``time_s`` and ``source``."""

    side: str
    event: str
    frame: int
    time_s: float
    source: str


@dataclass(frozen=True)
class Plate:
    """One force plate's samples: times (K,) s on the marker trial's clock, vertical force (K,) N (up positive), centre of pressure (K, 3) m in bonepose's lab."""

    name: str
    time_s: Array
    vertical_n: Array
    cop_m: Array


def _horizontal(v: Array) -> Array:
    """``v`` (…, 3) with its vertical (bonepose's Y) component removed."""
    out = np.array(v, dtype=float)
    out[..., 1] = 0.0
    return out


def _extrema(x: Array, rate_hz: float) -> NDArray[np.int64]:
    """Frames of the local maxima of ``x`` (N,) that count (see the module), NaN-aware."""
    ok = np.isfinite(x)
    if ok.sum() < 2 * EDGE_FRAMES + 3:
        return np.zeros(0, dtype=np.int64)
    idx = np.arange(x.size)
    filled = np.interp(idx, idx[ok], x[ok])
    span = float(np.ptp(filled))
    if span <= 0:
        return np.zeros(0, dtype=np.int64)
    lo = float(filled.min())
    peaks = find_peaks(
        filled,
        height=lo + ZENI_HEIGHT * span,
        prominence=ZENI_PROMINENCE * span,
        distance=max(1, int(round(MIN_EVENT_GAP_S * rate_hz))),
    )
    keep = [
        p for p in peaks if EDGE_FRAMES <= p < x.size - EDGE_FRAMES and ok[p - EDGE_FRAMES : p + EDGE_FRAMES + 1].all()
    ]
    return np.asarray(keep, dtype=np.int64)


def _landing(height: Array, k: int, rate_hz: float) -> int:
    """The first frame at or after ``k`` where ``height`` (N,) stops falling, within :data:`HEEL_LANDING_S`; ``k`` if it does not."""
    last = min(height.size - 2, k + int(round(HEEL_LANDING_S * rate_hz)))
    for j in range(k, last + 1):
        down, up = height[j] - height[j - 1], height[j + 1] - height[j]
        if not (np.isfinite(down) and np.isfinite(up)):
            return k
        if down < 0 <= up:
            return j
    return k


def zeni_events(
    heel: dict[str, Array],
    toe: dict[str, Array],
    pelvis_m: Array,
    forward: Array,
    time_s: Array,
    rate_hz: float,
    *,
    refine: bool = True,
) -> list[GaitEvent]:
    """Zeni et al. (2008)'s events per side from the heel and toe markers ({side: (N, 3) m}) and a pelvis point (N, 3) m.

    ``forward`` (3,) is the direction of progression; NaN marks a missing
    sample; with ``refine`` each heel strike moves to the heel's landing
    (see the module). Events are sorted by frame.
    """
    f = np.asarray(forward, dtype=float)
    out = []
    for side in heel:
        for k in _extrema((heel[side] - pelvis_m) @ f, rate_hz):
            k = _landing(heel[side][:, 1], int(k), rate_hz) if refine else int(k)
            out.append(GaitEvent(side, "heel_strike", k, float(time_s[k]), "markers"))
        out += [
            GaitEvent(side, "toe_off", int(k), float(time_s[k]), "markers")
            for k in _extrema(-((toe[side] - pelvis_m) @ f), rate_hz)
        ]
    return sorted(out, key=lambda e: (e.frame, e.side, e.event))


def _contacts(plate: Plate) -> list[tuple[int, int]]:
    """The plate's contacts as (first, last) sample indices (see the module)."""
    f = np.nan_to_num(plate.vertical_n, nan=0.0)
    if f.size < 2:
        return []
    rate = 1.0 / float(np.median(np.diff(plate.time_s)))
    low = f[f < 0.1 * float(f.max())]
    floor = float(np.median(low) + NOISE_SIGMAS * 1.4826 * np.median(np.abs(low - np.median(low)))) if low.size else 0.0
    on = f > max(CONTACT_THRESHOLD_N, floor)
    for a, b in true_runs(~on):  # close short gaps inside a contact
        if a > 0 and b < f.size - 1 and (b - a + 1) < MIN_GAP_S * rate:
            on[a : b + 1] = True
    gap = int(np.ceil(MIN_GAP_S * rate))
    out = []
    for a, b in true_runs(on):
        if (
            (b - a + 1) < MIN_CONTACT_S * rate and a > 0 and b < f.size - 1
        ):  # a blip; a contact the recording cuts may be short
            continue
        # -1 marks an end the recording cuts: no event there
        out.append((int(a) if a >= gap else -1, int(b) if b <= f.size - 1 - gap else -1))
    return out


def force_plate_events(
    plates: list[Plate], feet: dict[str, Array], time_s: Array, rate_hz: float
) -> tuple[list[GaitEvent], list[str]]:
    """Heel strikes and toe offs from the plates' contacts; ``feet`` maps each side to its heel and toe markers (N, 2, 3) m.

    Returns the events (sorted by frame) and a warning per contact that no foot could be given.
    """
    out, warnings = [], []
    t0, t1 = float(time_s[0]), float(time_s[-1])
    for plate in plates:
        for a, b in _contacts(plate):
            mid = (max(a, 0) + (b if b >= 0 else len(plate.vertical_n) - 1)) // 2
            tm = float(plate.time_s[mid])
            if not t0 <= tm <= t1 or not np.all(np.isfinite(plate.cop_m[mid])):
                continue
            frame = int(np.clip(round((tm - t0) * rate_hz), 0, len(time_s) - 1))
            dist = {
                s: float(np.nanmin(np.linalg.norm(_horizontal(xy[frame] - plate.cop_m[mid]), axis=-1)))
                for s, xy in feet.items()
            }
            dist = {s: d for s, d in dist.items() if np.isfinite(d)}
            side = min(dist, key=dist.__getitem__) if dist else None
            if side is None or dist[side] > MAX_COP_DISTANCE_M:
                warnings.append(
                    f"{plate.name}: the contact at {tm:.3f} s is more than {MAX_COP_DISTANCE_M} m from either foot; not used"
                )
                continue
            for kind, k, inside in (("heel_strike", a, a >= 0), ("toe_off", b, b >= 0)):
                t = float(plate.time_s[k])
                if inside and t0 <= t <= t1:
                    fr = int(np.clip(round((t - t0) * rate_hz), 0, len(time_s) - 1))
                    out.append(GaitEvent(side, kind, fr, t, "force_plate"))
    return sorted(out, key=lambda e: (e.frame, e.side, e.event)), warnings


def read_grf_mot(path: str | Path) -> list[Plate]:
    """The plates of an OpenSim GRF ``.mot`` (Y up, N and m): one per ``<prefix>vy`` column with its
    ``<prefix>px``/``py``/``pz``. The vertical force is taken as its magnitude, whichever body's force on the
    other the file holds (as a C3D's plates are); one that is not a number in some row, or a file of one row, is
    refused in one line."""

    t, cols = read_mot(path)
    if t.size < 2:
        raise InputError(path, "data", "one row: a plate's contacts need its force over time (two rows or more)")
    plates = []
    for name in cols:
        if not name.endswith("_vy"):
            continue
        prefix = name[: -len("vy")]
        pnames = [prefix + "p" + a for a in "xyz"]
        if not all(p in cols for p in pnames):
            raise InputError(
                path, name, f"a vertical force without its centre of pressure columns ({', '.join(pnames)})"
            )
        bad = ~np.isfinite(cols[name])
        if bad.any():
            raise InputError(
                path,
                name,
                f"{int(bad.sum())} values are not numbers (the first at {t[np.flatnonzero(bad)[0]]:g} s): a plate's "
                "force must be measured in every row",
            )
        plates.append(
            Plate(
                name=prefix.rstrip("_"),
                time_s=t,
                vertical_n=np.abs(cols[name]),
                cop_m=np.column_stack([cols[p] for p in pnames]),
            )
        )
    if not plates:
        raise InputError(path, "columns", "no vertical force column (ending in 'vy', as OpenSim's ground_force_vy)")
    return plates


def read_c3d_plates(path: str | Path, to_lab: Array) -> list[Plate]:
    """A C3D's force platforms (ezc3d): the vertical force's magnitude (N), the CoP in m in bonepose's lab.

    ``to_lab`` (3, 3) maps the file's axes to bonepose's Y-up lab (the
    trial's ``meta["lab_to_bonepose"]``); times are on the marker trial's
    clock (its first frame at 0, where the analog samples start).
    """
    import ezc3d  # ezc3d on first use: only C3D files need it

    try:
        c = ezc3d.c3d(str(path), extract_forceplat_data=True)
    except Exception as e:  # noqa: BLE001 - ezc3d raises bare RuntimeErrors
        raise InputError(path, "FORCE_PLATFORM", f"its force plates cannot be read ({e})") from None
    rate = float(c["parameters"]["ANALOG"]["RATE"]["value"][0])
    R = np.asarray(to_lab, dtype=float)
    plates = []
    for k, p in enumerate(c["data"].get("platform", [])):
        f = R @ np.asarray(p["force"], dtype=float)
        scale = 1e-3 if str(p.get("unit_position", "mm")).strip().lower() == "mm" else 1.0
        cop = (R @ (np.asarray(p["center_of_pressure"], dtype=float) * scale)).T
        plates.append(
            Plate(name=f"plate{k + 1}", time_s=np.arange(f.shape[1]) / rate, vertical_n=np.abs(f[1]), cop_m=cop)
        )
    return plates


def read_c3d_events(path: str | Path, rate_hz: float, n_frames: int) -> list[GaitEvent]:
    """A C3D's EVENT section as events: ``Foot Strike``/``Foot Off`` in context ``Right``/``Left`` (others, and events outside the
    trial's ``n_frames``, are left out)."""
    import ezc3d  # ezc3d on first use: only C3D files need it

    c = ezc3d.c3d(str(path))
    first_frame = int(c["header"]["points"]["first_frame"]) + 1  # ezc3d counts from 0, the file from 1
    p = c["parameters"].get("EVENT", {})
    labels = [str(x).strip().lower() for x in p.get("LABELS", {}).get("value", [])]
    contexts = [str(x).strip().lower() for x in p.get("CONTEXTS", {}).get("value", [])]
    times = np.asarray(p.get("TIMES", {}).get("value", []), dtype=float)
    if not labels:
        return []
    times = _two_rows(times, len(labels))
    if times.ndim != 2 or times.shape[1] != len(labels) or len(contexts) != len(labels):
        raise InputError(
            path,
            "EVENT",
            f"{len(labels)} labels, {len(contexts)} contexts and times of shape {times.shape}: expected one of each per event",
        )
    kinds = {"foot strike": "heel_strike", "foot off": "toe_off"}
    out = []
    for label, context, minutes, seconds in zip(labels, contexts, times[0], times[1], strict=True):
        if label not in kinds or context not in ("right", "left"):
            continue
        t_abs = 60.0 * minutes + seconds
        if not np.isfinite(t_abs):
            raise InputError(
                path, "EVENT:TIMES", f"the {context} {label} event's time is {t_abs}; expected a finite time (s)"
            )
        frame = int(round(t_abs * rate_hz)) + 1 - first_frame
        if 0 <= frame < n_frames:
            out.append(GaitEvent(context, kinds[label], frame, frame / rate_hz, "c3d"))
    return sorted(out, key=lambda e: (e.frame, e.side, e.event))


def _two_rows(times: Array, n: int) -> Array:
    """EVENT:TIMES as the standard's (2, n) minutes and seconds. Some writers store it one-dimensional: 2n values,
    each event's minutes then its seconds (the (2, n) array's column order), or n values of seconds alone."""
    if times.ndim == 1 and n:
        if times.size == 2 * n:
            return times.reshape(n, 2).T
        if times.size == n:
            return np.vstack([np.zeros(n), times])
    return times


def events_table(events: list[GaitEvent]) -> dict[str, list]:
    """The events as ``events.csv``'s columns (:data:`EVENT_COLUMNS`)."""
    return {c: [getattr(e, c) for e in events] for c in EVENT_COLUMNS}
