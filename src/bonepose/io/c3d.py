"""C3D marker trials, read with ezc3d (the field's standard reader).

- **Units** from ``POINT:UNITS`` (mm, cm or m), converted to m.
- **Axes:** most C3D labs are Z-up. ``vertical="Z"`` (the default) maps a
  lab point (x, y, z) to bonepose's Y-up lab as (x, z, −y), a proper
  rotation; ``vertical="Y"`` keeps the axes. The mapping is recorded in
  ``MarkerTrial.meta``.
- **Gaps:** a point with a negative residual (C3D's "invalid"), or stored
  as exactly (0, 0, 0) — how Vicon writes a gap — becomes NaN.

Non-marker points (Plug-in Gait writes its angles, forces and segment
origins as points) are kept too; :func:`read_c3d_points` returns any of
them unconverted, e.g. ``RHipAngles`` in degrees.
"""

from __future__ import annotations

import math
import os
import struct
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bonepose._shared.atomic import atomic_path
from bonepose.exceptions import InputError
from bonepose.io.trc import UNIT_SCALE
from bonepose.io.trial import MarkerTrial
from bonepose.so3 import finite_points

__all__ = [
    "read_c3d",
    "read_c3d_points",
    "read_c3d_metadata",
    "c3d_labels",
    "trial_metadata",
    "C3DMetadata",
    "C3DEvent",
    "write_c3d",
    "validate_c3d",
    "Z_UP_TO_Y_UP",
    "SUBJECT_GROUPS",
]

#: Rotation from a Z-up lab (X forward, Y left) to bonepose's Y-up lab (X forward, Z right).
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


#: The parameter groups a subject's measurements are read from, in order: Nexus writes them into ``PROCESSING`` with the
#: ``.vsk``'s names; some writers keep them with the subject in ``SUBJECTS``.
SUBJECT_GROUPS = ("PROCESSING", "SUBJECTS")
#: The EVENT section's parameters kept, each event's in one list.
_EVENT_FIELDS = ("CONTEXTS", "LABELS", "DESCRIPTIONS", "SUBJECTS", "ICON_IDS", "GENERIC_FLAGS")


@dataclass(frozen=True)
class C3DEvent:
    """One event of a C3D's EVENT section: its context (``Left``, ``Right``, ``General``), label, time from the
    recording's start (s), and the description, subject, icon and flag it was stored with."""

    context: str
    label: str
    time_s: float
    description: str = ""
    subject: str = ""
    icon_id: int = 0
    generic_flag: int = 0


@dataclass(frozen=True)
class C3DMetadata:
    """What a C3D holds beside its points that bonepose keeps: the first frame (1-based, as the file counts), the
    numeric scalar parameters of :data:`SUBJECT_GROUPS` by group and name, and the EVENT section."""

    first_frame: int
    groups: dict[str, dict[str, float]]
    events: tuple[C3DEvent, ...]
    #: events of the section left out because their time is not a finite number
    untimed_events: int = 0


#: Processor types of the parameter section: Intel, DEC (VAX), MIPS (SGI).
_PROCESSORS = {84: "<", 85: "dec", 86: ">"}


def _float32(b: bytes, proc: str) -> float:
    if proc == "dec":  # DEC F-floating: the two 16-bit words swapped, and 4 times the IEEE value
        return struct.unpack("<f", b[2:4] + b[0:2])[0] / 4.0
    return struct.unpack(proc + "f", b)[0]


def validate_c3d(path: str | Path) -> dict:
    """Check a C3D file's header and parameter section against its size, before any C3D library reads it.

    Refuses (InputError) a file too short for its header, a parameter
    section that does not lie inside the file, a parameter chain whose
    offsets, dimensions or lengths leave the section, an unknown processor
    type, and a data section shorter than the header's frame, point and
    analog counts need (a truncated file). A corrupt file thus fails in
    milliseconds with one line, instead of crashing or exhausting memory in
    the reader. Returns the header's counts.
    """
    path = Path(path)
    size = path.stat().st_size
    with open(path, "rb") as f:
        head = f.read(512)
        if len(head) < 512:
            raise InputError(path, "header", f"the file has {len(head)} bytes; a C3D header alone is 512")
        if head[1] != 0x50:
            raise InputError(path, "header", f"byte 2 is {head[1]:#04x}, not C3D's key 0x50: not a C3D file")
        pblock = head[0]
        if pblock < 2 or (pblock - 1) * 512 + 4 > size:
            raise InputError(
                path, "header", f"the parameter section starts at block {pblock}, outside the file ({size} bytes)"
            )
        f.seek((pblock - 1) * 512)
        phead = f.read(4)
        nblocks, ptype = phead[2], phead[3]
        if ptype not in _PROCESSORS:
            raise InputError(
                path, "parameter section", f"unknown processor type {ptype} (expected 84 Intel, 85 DEC or 86 MIPS)"
            )
        proc = _PROCESSORS[ptype]
        end = (pblock - 1 + nblocks) * 512
        if nblocks < 1 or end > size + 511:
            raise InputError(
                path, "parameter section", f"{nblocks} blocks from block {pblock} do not fit in the file ({size} bytes)"
            )
        f.seek((pblock - 1) * 512)
        params = f.read(nblocks * 512)
    endian = ">" if proc == ">" else "<"
    w = struct.unpack(endian + "10H", head[2:22])
    points, analog, first, last, _gap = w[0], w[1], w[2], w[3], w[4]
    scale = _float32(head[12:16], proc)
    data_block = struct.unpack(endian + "H", head[16:18])[0]
    rate = _float32(head[20:24], proc)
    values = _walk_parameters(params, endian, path)
    if not (math.isfinite(rate) and rate > 0):
        raise InputError(path, "header", f"the point rate is {rate!r}; expected a positive number of Hz")
    if points and last < first:
        raise InputError(path, "header", f"the last frame ({last}) comes before the first ({first})")
    if data_block < 2 or (data_block - 1) * 512 > size:
        raise InputError(
            path, "header", f"the data section starts at block {data_block}, outside the file ({size} bytes)"
        )
    frames = last - first + 1 if (points or analog) else 0
    word = 4 if scale < 0 else 2
    need = (data_block - 1) * 512 + frames * (4 * points + analog) * word
    if last < 65535 and need > size:
        raise InputError(
            path,
            "data",
            f"the header's {frames} frames of {points} points and {analog} analog samples need {need} bytes; the file has {size} (truncated?)",
        )
    _check_counts(values, points, analog, frames, last, path)
    return {
        "points": points,
        "analog_per_frame": analog,
        "first_frame": first,
        "last_frame": last,
        "rate_hz": rate,
        "float": scale < 0,
    }


def _check_counts(values: dict, points: int, analog: int, frames: int, last: int, path: Path) -> None:
    """The counts a reader allocates from must agree with the header's."""

    def first_int(key: tuple[str, str]) -> Any:
        v = values.get(key)
        return None if v is None or len(v) == 0 else v[0]

    used = first_int(("POINT", "USED"))
    if used is not None and used != points:
        raise InputError(path, "POINT:USED", f"is {used}; the header has {points} points")
    a_used = first_int(("ANALOG", "USED"))
    if a_used is not None and (
        a_used < 0 or (a_used > 0 and (analog % a_used != 0 or a_used > analog)) or (a_used == 0 and analog)
    ):
        raise InputError(path, "ANALOG:USED", f"is {a_used}; the header has {analog} analog samples per frame")
    a_rate, p_rate = first_int(("ANALOG", "RATE")), first_int(("POINT", "RATE"))
    if analog and a_used and p_rate is not None and a_rate is not None and math.isfinite(p_rate) and p_rate > 0:
        per_frame = analog // a_used  # analog samples per channel in each point frame
        if not (math.isfinite(a_rate) and abs(a_rate - per_frame * p_rate) <= 1e-3 * per_frame * p_rate):
            raise InputError(
                path,
                "ANALOG:RATE",
                f"is {a_rate:g} Hz; the header's {per_frame} analog samples per frame at {p_rate:g} Hz make "
                f"{per_frame * p_rate:g} Hz (a reader would misread every frame after the first)",
            )
    p_frames = first_int(("POINT", "FRAMES"))
    if (
        p_frames is not None and last < 65535 and int(p_frames) & 0xFFFF != frames & 0xFFFF
    ):  # an int16: above 32767 it reads negative
        raise InputError(path, "POINT:FRAMES", f"is {p_frames}; the header has {frames} frames")


def _walk_parameters(params: bytes, endian: str, path: Path) -> dict[tuple[str, str], tuple]:
    """Follow the parameter chain; refuse any entry that points or reaches outside the section.

    Returns the integer and float parameters' values, ``{(GROUP, NAME): values}``.
    """
    pos = 4
    n = len(params)
    entries = 0
    groups: dict[int, str] = {}
    values: dict[tuple[str, str], tuple] = {}
    pending: list[tuple[int, str, tuple]] = []
    seen: set[tuple[int, str]] = set()
    while pos + 2 <= n:
        name_len = abs(struct.unpack("b", params[pos : pos + 1])[0])
        ident = struct.unpack("b", params[pos + 1 : pos + 2])[0]
        if name_len == 0 or ident == 0:
            break  # the end of the chain
        off_at = pos + 2 + name_len
        if off_at + 2 > n:
            raise InputError(path, "parameter section", f"entry {entries + 1} runs past the section's end")
        name = params[pos + 2 : off_at]
        if not all(32 <= c < 127 for c in name):
            raise InputError(
                path,
                "parameter section",
                f"entry {entries + 1} has a name that is not printable ASCII: the section is corrupt",
            )
        offset = struct.unpack(endian + "h", params[off_at : off_at + 2])[0]
        body = off_at + 2
        if ident > 0:  # a parameter: type, dimensions, data, description
            if body + 2 > n:
                raise InputError(path, "parameter section", f"parameter {name.decode()} runs past the section's end")
            ptype = struct.unpack("b", params[body : body + 1])[0]
            ndims = params[body + 1]
            if ptype not in (-1, 1, 2, 4) or ndims > 7:
                raise InputError(
                    path,
                    "parameter section",
                    f"parameter {name.decode()} has type {ptype} and {ndims} dimensions; expected type -1, 1, 2 or 4 and at most 7",
                )
            dims = params[body + 2 : body + 2 + ndims]
            length = abs(ptype) * math.prod(dims) if ndims else abs(ptype)
            stop = body + 2 + ndims + length
            if len(dims) < ndims or stop + 1 > n:
                raise InputError(
                    path,
                    "parameter section",
                    f"parameter {name.decode()}'s data ({length} bytes) run past the section's end",
                )
            raw = params[body + 2 + ndims : stop]
            seen.add((ident, name.decode().upper()))
            if ptype == 2 and length:
                pending.append((ident, name.decode().upper(), struct.unpack(f"{endian}{length // 2}h", raw)))
            elif ptype == 4 and length and endian:
                pending.append((ident, name.decode().upper(), struct.unpack(f"{endian}{length // 4}f", raw)))
        else:
            groups[-ident] = name.decode().upper()
        if offset == 0:
            break
        nxt = off_at + offset
        if offset < 0 or nxt <= pos or nxt > n:
            raise InputError(
                path,
                "parameter section",
                f"entry {name.decode(errors='replace')} points to byte {nxt}, outside the section ({n} bytes)",
            )
        pos = nxt
        entries += 1
        if entries > 100_000:
            raise InputError(path, "parameter section", "more than 100000 entries: the chain loops")
    for gid, pname, vals in pending:
        values[(groups.get(gid, "?"), pname)] = vals
    found = {(groups.get(gid, "?"), pname) for gid, pname in seen}
    for key in (("POINT", "USED"), ("POINT", "RATE")):
        if key not in found:
            raise InputError(
                path,
                "parameter section",
                f"the parameter chain ends after {entries + 1} entries without {key[0]}:{key[1]}: the section is corrupt or incomplete",
            )
    return values


#: The memory a C3D read may take beyond the process's own (bytes), and its time (s).
READ_MEMORY_BYTES = 2 * 1024**3
READ_TIMEOUT_S = 60.0


def _extract(path: Path) -> dict:
    """What bonepose needs of a C3D, read by ezc3d: point labels, units, rate, first frame, points, residuals."""
    import ezc3d  # ezc3d on first use: only C3D files need it

    c = ezc3d.c3d(str(path), extract_forceplat_data=False)
    point = c["parameters"].get("POINT", {})
    keys = ["LABELS", *[f"LABELS{k}" for k in range(2, 100) if f"LABELS{k}" in point]]
    out = {
        "points": np.asarray(c["data"]["points"], dtype=float),
        "first_frame": np.array([int(c["header"]["points"]["first_frame"])]),
        "has_labels": np.array([("LABELS" in point)]),
    }
    for k in keys:
        if k in point:
            out["label_" + k] = np.array([str(x) for x in point[k]["value"]], dtype=str)
    for k in ("UNITS", "RATE"):
        if k in point:
            out["param_" + k] = np.array([str(x) for x in point[k]["value"]], dtype=str)
    if "meta_points" in c["data"]:
        out["residuals"] = np.asarray(c["data"]["meta_points"]["residuals"], dtype=float)
    for group in SUBJECT_GROUPS:
        for name, entry in c["parameters"].get(group, {}).items():
            value = entry.get("value") if isinstance(entry, dict) else None
            if isinstance(value, np.ndarray) and value.dtype.kind in "fiu" and value.size == 1:
                out[f"group_{group}:{name}"] = np.asarray(value, dtype=float).reshape(1)
    event = c["parameters"].get("EVENT", {})
    for name in (*_EVENT_FIELDS, "TIMES"):
        if name in event:
            value = event[name]["value"]
            out["event_" + name] = (
                np.asarray(value, dtype=float)
                if name in ("TIMES", "ICON_IDS", "GENERIC_FLAGS")
                else np.array([str(x) for x in value], dtype=str)
            )
    return out


def _read_isolated(path: Path) -> dict:
    """:func:`_extract` in a forked child with a memory limit and a time limit, so that a reader crash, an
    exhausted memory or a hang on a corrupt file becomes an InputError, never a dead or stuck process."""
    import resource  # POSIX only, for the reader's guarded child
    import signal  # POSIX only, for the reader's guarded child

    with tempfile.TemporaryDirectory(prefix="bonepose-c3d-") as tmp:
        out = Path(tmp) / "data.npz"
        err = Path(tmp) / "error.txt"
        pid = os.fork()
        if pid == 0:  # the child: read, save, leave without running the parent's clean-up
            code = 0
            try:
                vm = _vm_bytes()
                resource.setrlimit(resource.RLIMIT_AS, (vm + READ_MEMORY_BYTES, vm + READ_MEMORY_BYTES))
                np.savez(out, **_extract(path))
            except BaseException as e:  # noqa: BLE001 - everything becomes a message for the parent
                err.write_text(f"{type(e).__name__}: {str(e)[:160]}")
                code = 3
            os._exit(code)
        deadline = time.monotonic() + READ_TIMEOUT_S
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                break
            if time.monotonic() > deadline:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                raise InputError(
                    path, None, f"not a readable C3D file (the reader took more than {READ_TIMEOUT_S:g} s)"
                )
            time.sleep(0.002)
        if os.WIFSIGNALED(status):
            raise InputError(
                path, None, f"not a readable C3D file (the reader crashed with signal {os.WTERMSIG(status)})"
            )
        if os.WEXITSTATUS(status) != 0 or not out.is_file():
            why = err.read_text() if err.is_file() else f"exit status {os.WEXITSTATUS(status)}"
            if "MemoryError" in why or "bad_alloc" in why:
                why = f"it asked for more than {READ_MEMORY_BYTES >> 30} GiB of memory"
            raise InputError(path, None, f"not a readable C3D file ({why})")
        with np.load(out, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}


def _vm_bytes() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


def _open(path: Path) -> dict:
    """The file's points and parameters as read by ezc3d, in ezc3d's layout, after :func:`validate_c3d`."""
    if not path.is_file():
        raise InputError(path, None, "file not found")
    validate_c3d(path)
    raw = _read_isolated(path) if hasattr(os, "fork") and Path("/proc/self/status").exists() else _extract(path)
    point: dict = {}
    for k, v in raw.items():
        if k.startswith(("label_", "param_")):  # LABELS, LABELS2, ..., UNITS, RATE
            point[k[6:]] = {"value": [str(x) for x in v]}
    data = {"points": raw["points"]}
    if "residuals" in raw:
        data["meta_points"] = {"residuals": raw["residuals"]}
    groups: dict[str, dict[str, float]] = {}
    for k, v in raw.items():
        if k.startswith("group_"):
            group, name = k[6:].split(":", 1)
            groups.setdefault(group, {})[name] = float(v[0])
    return {
        "parameters": {"POINT": point},
        "data": data,
        "header": {"points": {"first_frame": int(raw["first_frame"][0])}},
        "groups": groups,
        "event": {k[6:]: v for k, v in raw.items() if k.startswith("event_")},
    }


def _labels(c: Any, path: Path) -> list[str]:
    """The point labels, with a subject's prefix removed: Nexus writes ``Name:LASI`` when a trial holds its subject's
    name in the labels; where every prefixed label has the same prefix and removing it leaves the labels unique, the
    markers are read under their own names (``LASI``)."""
    point = c["parameters"].get("POINT", {})
    if "LABELS" not in point:
        raise InputError(path, "POINT:LABELS", "no point data in the file")
    labels = [str(s).strip() for s in point["LABELS"]["value"]]
    k = 2
    while f"LABELS{k}" in point:  # more than 255 points spill into LABELS2, ...
        labels += [str(s).strip() for s in point[f"LABELS{k}"]["value"]]
        k += 1
    prefixes = {lab.split(":", 1)[0] for lab in labels if ":" in lab}
    if len(prefixes) == 1:
        bare = [lab.split(":", 1)[1] if ":" in lab else lab for lab in labels]
        if len(set(bare)) == len(set(labels)):
            return bare
    return labels


def read_c3d(path: str | Path, *, vertical: str = "Z", labels: list[str] | None = None) -> MarkerTrial:
    """Read the marker points of a C3D file into a :class:`MarkerTrial` (m, Y-up)."""
    path = Path(path)
    c = _open(path)
    all_labels = _labels(c, path)
    pts = c["data"]["points"]  # (4, n_points, n_frames)
    if pts.shape[1] == 0 or pts.shape[2] == 0:
        raise InputError(path, "POINT", "no point data in the file")
    value = c["parameters"]["POINT"].get("UNITS", {}).get("value", [])
    if len(value) == 0:
        raise InputError(path, "POINT:UNITS", "missing or empty; expected mm, cm or m")
    units = str(value[0]).strip()
    if units not in UNIT_SCALE:
        raise InputError(path, "POINT:UNITS", f"expected one of {', '.join(UNIT_SCALE)}, found {units!r}")
    rate_value = c["parameters"]["POINT"].get("RATE", {}).get("value", [])
    if len(rate_value) == 0:
        raise InputError(path, "POINT:RATE", "missing or empty; expected the point rate in Hz")
    rate = float(rate_value[0])
    if not (math.isfinite(rate) and rate > 0):
        raise InputError(path, "POINT:RATE", f"expected a positive rate, found {rate}")
    if vertical not in ("Z", "Y"):
        raise InputError(path, "vertical", f"expected 'Z' or 'Y', found {vertical!r}")
    dup = sorted({lab for lab in all_labels if all_labels.count(lab) > 1})
    keep = (
        list(range(len(all_labels)))
        if labels is None
        else [all_labels.index(lab) for lab in labels if lab in all_labels]
    )
    keep = [k for k in keep if all_labels[k] not in dup] if labels is None else keep
    xyz = np.transpose(pts[:3, keep, :], (2, 1, 0)).astype(float) * UNIT_SCALE[units]
    resid = (
        np.transpose(c["data"]["meta_points"]["residuals"][0, keep, :], (1, 0))
        if "meta_points" in c["data"]
        else np.zeros(xyz.shape[:2])
    )
    infinite = np.any(np.isinf(xyz), axis=-1) & (resid >= 0)  # stored as a value, not marked a gap
    gap = (resid < 0) | np.all(xyz == 0.0, axis=-1) | ~finite_points(xyz)
    xyz[gap] = np.nan
    if vertical == "Z":
        xyz = xyz @ Z_UP_TO_Y_UP.T
    first = int(c["header"]["points"]["first_frame"])
    n = xyz.shape[0]
    return MarkerTrial(
        labels=tuple(all_labels[k] for k in keep),
        positions=xyz,
        rate_hz=rate,
        time_s=(first + np.arange(n)) / rate - first / rate,
        source=str(path),
        meta={
            "format": "c3d",
            "units": units,
            "vertical_axis": vertical,
            "lab_to_bonepose": (Z_UP_TO_Y_UP if vertical == "Z" else np.eye(3)).tolist(),
            "gaps": int(gap.sum()),
            "infinite_samples": int(infinite.sum()),
            **_kept_metadata(c, path),
        },
    )


def _kept_metadata(c: dict, path: Path) -> dict:
    """``{"c3d": C3DMetadata}`` for a trial's meta (read from the same opening), or nothing where its EVENT section is
    incomplete: :func:`trial_metadata` then reads it again and raises, where a caller needs it."""
    try:
        return {"c3d": _metadata(c, path)}
    except InputError:
        return {}


def read_c3d_metadata(path: str | Path) -> C3DMetadata:
    """The file's :class:`C3DMetadata`: first frame, the subject groups' numeric parameters, the EVENT section.

    Event times are the standard's minutes and seconds summed (s from the recording's start); EVENT:TIMES stored
    one-dimensional (2n values, or n seconds) is read too; an event whose time is not finite is left out and counted
    (``untimed_events``). Events that the section does not describe completely (a count that differs between its
    parameters) are an InputError naming EVENT.
    """
    path = Path(path)
    return _metadata(_open(path), path)


def trial_metadata(trial: MarkerTrial) -> C3DMetadata:
    """A C3D trial's :class:`C3DMetadata`: the one :func:`read_c3d` kept, or (where the file's EVENT section is not
    complete, or the trial was made otherwise) the file's, read again so that its error is raised."""
    kept = trial.meta.get("c3d")
    return kept if isinstance(kept, C3DMetadata) else read_c3d_metadata(trial.source)


def _metadata(c: dict, path: Path) -> C3DMetadata:
    """:func:`read_c3d_metadata` of an opened file (:func:`_open`)."""
    ev = c["event"]
    labels = [str(x).strip() for x in ev.get("LABELS", [])]
    n = len(labels)
    events: list[C3DEvent] = []
    untimed = 0
    if n:
        times = np.asarray(ev.get("TIMES", np.zeros((2, 0))), dtype=float)
        if times.ndim == 1 and times.size == 2 * n:
            times = times.reshape(n, 2).T
        elif times.ndim == 1 and times.size == n:
            times = np.vstack([np.zeros(n), times])
        contexts = [str(x).strip() for x in ev.get("CONTEXTS", [])]
        if times.shape != (2, n) or len(contexts) != n:
            raise InputError(
                path,
                "EVENT",
                f"{n} labels, {len(contexts)} contexts and times of shape {times.shape}: expected one of each per event",
            )

        def column(name: str, default: object) -> list:
            values = list(ev.get(name, []))
            return values if len(values) == n else [default] * n

        for k, (context, label, desc, subject, icon, flag) in enumerate(
            zip(
                contexts,
                labels,
                column("DESCRIPTIONS", ""),
                column("SUBJECTS", ""),
                column("ICON_IDS", 0),
                column("GENERIC_FLAGS", 0),
                strict=True,
            )
        ):
            if not np.all(np.isfinite(times[:, k])):
                untimed += 1
                continue
            events.append(
                C3DEvent(
                    context,
                    label,
                    60.0 * float(times[0, k]) + float(times[1, k]),
                    str(desc).strip(),
                    str(subject).strip(),
                    int(float(icon)),
                    int(float(flag)),
                )
            )
    return C3DMetadata(
        first_frame=c["header"]["points"]["first_frame"] + 1,
        groups=c["groups"],
        events=tuple(events),
        untimed_events=untimed,
    )


def read_c3d_points(
    path: str | Path, names: list[str], *, missing: str = "error", gaps: bool = False
) -> dict[str, NDArray]:
    """Raw (N, 3) values of named points (e.g. Plug-in Gait's ``RHipAngles``), no unit or axis change.

    A name not in the file is an InputError, or with ``missing="skip"`` left out of the result. With ``gaps``, a
    frame the file marks invalid (a negative residual, or the point stored as exactly (0, 0, 0), as Vicon writes a
    gap) is NaN.
    """
    path = Path(path)
    c = _open(path)
    labels = _labels(c, path)
    out = {}
    for name in names:
        if name not in labels:
            if missing == "skip":
                continue
            raise InputError(path, f"point {name}", f"not in the file; it has {len(labels)} points")
        k = labels.index(name)
        xyz = c["data"]["points"][:3, k, :].T.astype(float)
        if gaps:
            invalid = np.all(xyz == 0.0, axis=1)
            if "meta_points" in c["data"]:
                invalid |= c["data"]["meta_points"]["residuals"][0, k, :] < 0
            xyz[invalid] = np.nan
        out[name] = xyz
    return out


def c3d_labels(path: str | Path) -> list[str]:
    """Every point label of a C3D file (``POINT:LABELS``, ``LABELS2`` ...), in the file's order."""
    path = Path(path)
    return _labels(_open(path), path)


def write_c3d(
    path: str | Path,
    trial: MarkerTrial,
    *,
    vertical: str = "Z",
    angles: dict[str, NDArray] | None = None,
    first_frame: int = 1,
    events: tuple[C3DEvent, ...] | list[C3DEvent] = (),
    note: dict[str, list[str]] | None = None,
) -> None:
    """Write a trial as C3D in mm (NaN becomes a gap: residual −1); for tests and export.

    ``angles`` (name → (N, 3) deg) are written after the markers as points
    holding degrees, the way Plug-in Gait stores its angle outputs, with no
    unit or axis change, and are listed in ``POINT:ANGLES``. ``first_frame``
    (1-based) and ``events`` (the EVENT section, times from the recording's
    start) keep a trial's own; ``note`` is written as the ``BONEPOSE`` group's
    string parameters. A label given twice is refused (a reader would take the
    first).
    """
    import ezc3d  # ezc3d on first use: only C3D files need it

    c = ezc3d.c3d()
    xyz = trial.positions @ Z_UP_TO_Y_UP if vertical == "Z" else trial.positions  # inverse of the read mapping
    xyz = np.where(np.isfinite(xyz), xyz * 1000.0, np.nan)
    labels = list(trial.labels)
    if angles:
        xyz = np.concatenate([xyz, np.stack([np.asarray(a, dtype=float) for a in angles.values()], axis=1)], axis=1)
        labels += list(angles)
    twice = sorted({lab for lab in labels if labels.count(lab) > 1})
    if twice:
        raise ValueError(f"write_c3d: labels given twice: {', '.join(twice)}")
    gap = ~finite_points(xyz)
    data = np.zeros((4, len(labels), trial.n_frames))
    data[:3] = np.transpose(np.where(gap[..., None], 0.0, xyz), (2, 1, 0))
    data[3] = 1.0
    c["parameters"]["POINT"]["RATE"]["value"] = [trial.rate_hz]
    c["parameters"]["POINT"]["LABELS"]["value"] = labels
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    if angles:
        c.add_parameter("POINT", "ANGLES", list(angles))
        c.add_parameter("POINT", "ANGLE_UNITS", ["deg"])
    c["header"]["points"]["first_frame"] = first_frame - 1  # ezc3d counts from 0
    c["header"]["points"]["last_frame"] = first_frame - 2 + trial.n_frames
    if events:
        minutes = np.floor(np.array([e.time_s for e in events]) / 60.0)
        seconds = np.array([e.time_s for e in events]) - 60.0 * minutes
        c.add_parameter("EVENT", "USED", [len(events)])
        c.add_parameter("EVENT", "CONTEXTS", [e.context for e in events])
        c.add_parameter("EVENT", "LABELS", [e.label for e in events])
        c.add_parameter("EVENT", "DESCRIPTIONS", [e.description for e in events])
        c.add_parameter("EVENT", "SUBJECTS", [e.subject for e in events])
        c.add_parameter("EVENT", "TIMES", np.vstack([minutes, seconds]))
    for name, values in (note or {}).items():
        c.add_parameter("BONEPOSE", name, list(values) or [""])
    c["data"]["points"] = data
    resid = np.where(gap.T, -1.0, 0.0)[None, :, :]
    c["data"]["meta_points"] = {
        "residuals": resid,
        "camera_masks": np.zeros((7, len(labels), trial.n_frames), dtype=bool),
    }
    with atomic_path(path) as tmp:
        c.write(str(tmp.with_suffix(".c3d")))
        tmp.with_suffix(".c3d").replace(tmp)
