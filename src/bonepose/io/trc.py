"""OpenSim's TRC marker format (tab-separated, five header lines).

Layout::

    PathFileType  4  (X/Y/Z)  name.trc
    DataRate CameraRate NumFrames NumMarkers Units OrigDataRate ...
    60.00    60.00      300       49         mm    60.00 ...
    Frame#   Time   LABEL1 <tab> <tab> LABEL2 ...
                    X1 Y1 Z1 X2 Y2 Z2 ...
    <optional blank line>
    1        0.000  x y z x y z ...

Empty cells are missing markers (NaN). Positions are converted to metres.
OpenSim's labs are Y-up, which is bonepose's convention, so no axes change.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..exceptions import InputError
from .atomic import atomic_path
from .trial import MarkerTrial

__all__ = ["read_trc", "write_trc", "UNIT_SCALE"]

UNIT_SCALE = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


def _float(cell: str, path: Path, where: str) -> float:
    cell = cell.strip()
    if cell == "":
        return math.nan
    try:
        return float(cell)
    except ValueError:
        raise InputError(path, where, f"expected a number, found {cell!r}") from None


def read_trc(path: str | Path) -> MarkerTrial:
    """Read a TRC file into a :class:`MarkerTrial` (positions in m)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except FileNotFoundError:
        raise InputError(path, None, "file not found") from None
    except UnicodeDecodeError as e:
        raise InputError(path, None, f"not a text TRC file ({e.reason} at byte {e.start})") from None
    lines = text.splitlines()
    if len(lines) < 5:
        raise InputError(path, "header", f"expected 5 header lines, the file has {len(lines)} lines")
    if not lines[0].startswith("PathFileType"):
        raise InputError(path, "line 1", f"expected 'PathFileType ...', found {lines[0][:40]!r}")
    keys = lines[1].split("\t")
    vals = lines[2].split("\t")
    header = {k.strip(): v.strip() for k, v in zip(keys, vals, strict=True)}
    for k in ("DataRate", "NumFrames", "NumMarkers", "Units"):
        if k not in header:
            raise InputError(path, f"header field {k}", f"missing from line 2; found {', '.join(h for h in header if h)}")
    rate = _float(header["DataRate"], path, "header field DataRate")
    if not (rate > 0):
        raise InputError(path, "header field DataRate", f"expected a positive rate in Hz, found {header['DataRate']!r}")
    units = header["Units"]
    if units not in UNIT_SCALE:
        raise InputError(path, "header field Units", f"expected one of {', '.join(UNIT_SCALE)}, found {units!r}")
    try:
        n_markers = int(header["NumMarkers"])
        n_frames_header = int(float(header["NumFrames"]))
    except ValueError:
        raise InputError(path, "header fields NumFrames/NumMarkers", "expected whole numbers") from None

    names = lines[3].split("\t")
    if len(names) < 2 or names[0].strip() != "Frame#" or names[1].strip() != "Time":
        raise InputError(path, "line 4", "expected 'Frame#<tab>Time<tab>labels...'")
    labels = [c.strip() for c in names[2:] if c.strip()]
    if len(labels) != n_markers:
        raise InputError(path, "line 4", f"header says NumMarkers={n_markers} but line 4 has {len(labels)} labels")
    dup = sorted({lab for lab in labels if labels.count(lab) > 1})
    if dup:
        raise InputError(path, "line 4", f"duplicated marker labels: {', '.join(dup)}")

    rows = []
    first = 5
    for lineno, line in enumerate(lines[first:], start=first + 1):
        if not line.strip():
            continue
        cells = line.split("\t")
        # some writers leave a trailing tab; missing trailing markers are empty cells
        if len(cells) > 2 + 3 * n_markers and all(not c.strip() for c in cells[2 + 3 * n_markers :]):
            cells = cells[: 2 + 3 * n_markers]
        if len(cells) != 2 + 3 * n_markers:
            raise InputError(
                path, f"line {lineno}", f"expected {2 + 3 * n_markers} columns (frame, time, 3 x {n_markers} markers), found {len(cells)}"
            )
        rows.append([_float(c, path, f"line {lineno}") for c in cells])
    if not rows:
        raise InputError(path, "data", "no data rows after the header")
    data = np.asarray(rows, dtype=float)
    if data.shape[0] != n_frames_header:
        raise InputError(path, "data", f"header says NumFrames={n_frames_header} but the file has {data.shape[0]} rows (truncated?)")
    pos = data[:, 2:].reshape(data.shape[0], n_markers, 3) * UNIT_SCALE[units]
    t0 = data[0, 1] if np.isfinite(data[0, 1]) else 0.0
    time_s = t0 + np.arange(data.shape[0]) / rate
    return MarkerTrial(
        labels=tuple(labels),
        positions=pos,
        rate_hz=float(rate),
        time_s=time_s,
        source=str(path),
        meta={"format": "trc", "units": units, "vertical_axis": "Y"},
    )


def write_trc(path: str | Path, trial: MarkerTrial, *, units: str = "mm") -> None:
    """Write a trial as TRC (atomically). NaN becomes an empty cell."""
    scale = 1.0 / UNIT_SCALE[units]
    n, m, _ = trial.positions.shape
    path = Path(path)
    out = [
        f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
        f"{trial.rate_hz:.2f}\t{trial.rate_hz:.2f}\t{n}\t{m}\t{units}\t{trial.rate_hz:.2f}\t1\t{n}",
        "Frame#\tTime\t" + "\t".join(f"{lab}\t\t" for lab in trial.labels),
        "\t\t" + "\t".join(f"X{i + 1}\tY{i + 1}\tZ{i + 1}" for i in range(m)),
        "",
    ]
    for k in range(n):
        vals = (trial.positions[k].reshape(-1) * scale).tolist()
        cells = ["" if not math.isfinite(v) else repr(float(v)) for v in vals]
        out.append(f"{k + 1}\t{trial.time_s[k]:.6f}\t" + "\t".join(cells))
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(out) + "\n", encoding="utf-8")
