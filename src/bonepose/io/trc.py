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

import io
import math
import os
from pathlib import Path
from typing import Any, BinaryIO, cast

import numpy as np

from bonepose._shared.atomic import atomic_path
from bonepose.exceptions import InputError
from bonepose.io.trial import MarkerTrial

__all__ = ["read_trc", "write_trc", "UNIT_SCALE"]

UNIT_SCALE = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}
#: Data rows up to this size (bytes) are read by pyarrow in one go; larger ones by pandas, block by block.
FAST_PARSE_BYTES = 64 * 1024**2


def _float(cell: str, path: Path, where: str) -> float:
    cell = cell.strip()
    if cell == "":
        return math.nan
    try:
        return float(cell)
    except ValueError:
        raise InputError(path, where, f"expected a number, found {cell!r}") from None


#: How far (in frames) a Time cell may sit off the DataRate grid: writers round times (OpenSim to 1 ms).
TIME_TOL = 0.25


def _whole(text: str, path: Path, field: str) -> int:
    t = text.strip()
    if not t.isdigit():
        raise InputError(path, f"header field {field}", f"expected a whole number, found {text!r}")
    return int(t)


def _header(path: Path) -> tuple[list[str], int]:
    """The first five lines (the header) and the byte offset of the data."""
    lines: list[str] = []
    offset = 0
    with open(path, "rb") as f:
        for _ in range(5):
            raw = f.readline(1 << 20)
            if not raw:
                break
            offset += len(raw)
            try:
                lines.append(raw.decode("utf-8").rstrip("\r\n"))
            except UnicodeDecodeError as e:
                raise InputError(
                    path,
                    f"line {len(lines) + 1}",
                    f"not a text TRC file ({e.reason} at byte {offset - len(raw) + e.start})",
                ) from None
    return lines, offset


def _line_tabs(buf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For a buffer of whole lines (uint8, each ending in a newline): (tab count, line index) of its non-blank lines."""
    nl = np.flatnonzero(buf == 10)
    starts = np.concatenate([[0], nl[:-1] + 1])
    tab_at = np.flatnonzero(buf == 9)  # far fewer than the bytes: no array of the buffer's length but masks
    tabs = np.searchsorted(tab_at, nl) - np.searchsorted(tab_at, starts)
    length = nl - starts
    nonblank = length > 0
    short = np.flatnonzero(nonblank & (length <= 2))
    for k in short:  # "\r" or a lone space: blank
        if not bytes(buf[starts[k] : nl[k]]).strip():
            nonblank[k] = False
    idx = np.flatnonzero(nonblank)
    return tabs[idx], idx


def _column_counts(f: BinaryIO, chunk: int = 1 << 23) -> tuple[np.ndarray, np.ndarray]:
    """(tab count, 0-based line number) of every non-blank line from ``f``'s position on, read in chunks, no loop per line."""
    tabs, lines = [], []
    carry = b""
    seen = 0
    while True:
        block = f.read(chunk)
        if not block:
            break
        block = carry + block
        cut = block.rfind(b"\n") + 1
        carry = block[cut:]
        if cut:
            buf = np.frombuffer(block, dtype=np.uint8, count=cut)
            t, i = _line_tabs(buf)
            tabs.append(t)
            lines.append(i + seen)
            seen += int(np.count_nonzero(buf == 10))
    if carry:
        t, i = _line_tabs(np.frombuffer(carry + b"\n", dtype=np.uint8))
        tabs.append(t)
        lines.append(i + seen)
    if not tabs:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate(tabs), np.concatenate(lines)


def read_trc(path: str | Path) -> MarkerTrial:
    """Read a TRC file into a :class:`MarkerTrial` (positions in m).

    The Time column must sit on the grid of 1/DataRate (to :data:`TIME_TOL` of
    a frame) and rise: times that fall back or repeat are refused; a step of a whole
    number of frames is frames dropped by the writer, and comes back as that
    many missing frames (NaN), counted in ``meta["dropped_frames"]``.
    Infinite values are missing markers. The data are parsed by pandas'
    C reader once the column count of every line has been checked.

    Examples
    --------
    >>> walk = read_trc("resources/opensim_subject01/subject01_walk1.trc")
    >>> walk.positions.shape, walk.rate_hz, walk.labels[:3]
    ((151, 41, 3), 60.0, ('R.ASIS', 'L.ASIS', 'V.Sacral'))
    """
    path = Path(path)
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        raise InputError(path, None, "file not found") from None
    if path.is_dir():
        raise InputError(path, None, "is a folder; expected a TRC file")
    lines, offset = _header(path)
    if len(lines) < 5:
        raise InputError(path, "header", f"expected 5 header lines, the file has {len(lines)} lines")
    if not lines[0].startswith("PathFileType"):
        raise InputError(path, "line 1", f"expected 'PathFileType ...', found {lines[0][:40]!r}")
    keys = lines[1].split("\t")
    vals = lines[2].split("\t")
    header = {k.strip(): v.strip() for k, v in zip(keys, vals, strict=False)}
    for k in ("DataRate", "NumFrames", "NumMarkers", "Units"):
        if k not in header:
            raise InputError(
                path, f"header field {k}", f"missing from line 2; found {', '.join(h for h in header if h)}"
            )
    rate = _float(header["DataRate"], path, "header field DataRate")
    if not (math.isfinite(rate) and 0 < rate <= 1e6):
        raise InputError(
            path, "header field DataRate", f"expected a positive, finite rate in Hz, found {header['DataRate']!r}"
        )
    units = header["Units"]
    if units not in UNIT_SCALE:
        raise InputError(path, "header field Units", f"expected one of {', '.join(UNIT_SCALE)}, found {units!r}")
    n_markers = _whole(header["NumMarkers"], path, "NumMarkers")
    n_frames_header = _whole(header["NumFrames"], path, "NumFrames")
    if n_markers < 1 or n_markers > 100_000:
        raise InputError(path, "header field NumMarkers", f"expected 1 to 100000 markers, found {n_markers}")
    if n_frames_header * (2 + 3 * n_markers) > 4 * size + 16:
        raise InputError(
            path,
            "header field NumFrames",
            f"NumFrames={n_frames_header} cannot fit in a file of {size} bytes (truncated, or a wrong header)",
        )

    names = lines[3].split("\t")
    if len(names) < 2 or names[0].strip() != "Frame#" or names[1].strip() != "Time":
        raise InputError(path, "line 4", "expected 'Frame#<tab>Time<tab>labels...'")
    labels = [c.strip() for c in names[2:] if c.strip()]
    if len(labels) != n_markers:
        raise InputError(path, "line 4", f"header says NumMarkers={n_markers} but line 4 has {len(labels)} labels")
    dup = sorted({lab for lab in labels if labels.count(lab) > 1})
    if dup:
        raise InputError(path, "line 4", f"duplicated marker labels: {', '.join(dup)}")

    ncol = 2 + 3 * n_markers
    with open(path, "rb") as f:
        f.seek(offset)
        tabs, line_of = _column_counts(f)
        if tabs.size == 0:
            raise InputError(path, "data", "no data rows after the header")
        # a trailing tab is allowed (some writers leave one); anything else must have ncol columns
        ok = (tabs == ncol - 1) | (tabs == ncol)
        if not ok.all():
            bad = int(np.flatnonzero(~ok)[0])
            raise InputError(
                path,
                f"line {6 + int(line_of[bad])}",
                f"expected {ncol} columns (frame, time, 3 x {n_markers} markers), found {int(tabs[bad]) + 1}",
            )
        f.seek(offset)
        time_col, cells = _parse_rows(f, tabs, ncol, path, line_of)
    if cells.shape[0] != n_frames_header:
        raise InputError(
            path, "data", f"header says NumFrames={n_frames_header} but the file has {cells.shape[0]} rows (truncated?)"
        )
    pos = cells.reshape(cells.shape[0], n_markers, 3)
    del cells
    pos *= UNIT_SCALE[units]
    infinite = int(np.any(np.isinf(pos), axis=-1).sum())
    pos[~np.isfinite(pos)] = np.nan  # inf is no position
    frames, dropped = _frame_index(time_col, rate, path)
    if dropped:
        full = np.full((int(frames[-1]) + 1, n_markers, 3), np.nan)
        full[frames] = pos
        pos = full
    t0 = time_col[0] if np.isfinite(time_col[0]) else 0.0
    time_s = t0 + np.arange(pos.shape[0]) / rate
    return MarkerTrial(
        labels=tuple(labels),
        positions=pos,
        rate_hz=float(rate),
        time_s=time_s,
        source=str(path),
        meta={
            "format": "trc",
            "units": units,
            "vertical_axis": "Y",
            "dropped_frames": int(dropped),
            "infinite_samples": infinite,
        },
    )


def _parse_rows(
    f: BinaryIO, tabs: np.ndarray, ncol: int, path: Path, line_of: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The Time column (R,) and the marker cells (R, ncol - 2) as floats, from ``f`` (at the data); empty cells NaN.

    Parsed by pandas' C reader in blocks of rows straight into the result, so the
    memory held is the result's and one block's. A bad cell is reported with its line.
    """
    start = f.tell()
    n = tabs.size
    if os.fstat(f.fileno()).st_size - start <= FAST_PARSE_BYTES:
        fast = _parse_rows_arrow(f.read(), n, ncol, bool((tabs == ncol).any()))
        if fast is not None:
            return fast
        f.seek(start)
    import pandas as pd  # pandas on first use: its import costs more than a small trial

    time_col = np.empty(n)
    cells = np.empty((n, ncol - 2))
    k = 0
    try:
        blocks = pd.read_csv(
            f, sep="\t", header=None, names=range(ncol + 1 if (tabs == ncol).any() else ncol), usecols=range(ncol), dtype=np.float64, engine="c",
            skip_blank_lines=True, na_values=[""], keep_default_na=False, skipinitialspace=True, chunksize=1 << 14,
        )  # fmt: skip
        for block in blocks:
            a = block.to_numpy(dtype=np.float64, copy=False)
            if k + len(a) > n:
                raise ValueError("more rows than lines")
            time_col[k : k + len(a)] = a[:, 1]
            cells[k : k + len(a)] = a[:, 2:]
            k += len(a)
    except (ValueError, pd.errors.ParserError):
        k = -1
    if k != n:
        f.seek(start)
        _locate_bad_cell(f, path)
        raise InputError(path, "data", "the data rows could not be read as numbers")
    return time_col, cells


def _parse_rows_arrow(data: bytes, n: int, ncol: int, trailing: bool) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`_parse_rows` of a small file's data rows by pyarrow's CSV reader (already imported for the result files, where
    pandas' import costs more than a short trial's whole reconstruction); None where it would not read them all as
    numbers, for pandas' reader to read them or to say where they fail."""
    import pyarrow as pa  # pyarrow on first use: after the side jobs fork
    from pyarrow import csv as pacsv  # pyarrow on first use: after the side jobs fork

    names = [f"c{k}" for k in range(ncol + (1 if trailing else 0))]
    try:
        t = pacsv.read_csv(
            io.BytesIO(data),
            read_options=pacsv.ReadOptions(column_names=names, use_threads=False),
            parse_options=pacsv.ParseOptions(delimiter="\t", ignore_empty_lines=True),
            convert_options=pacsv.ConvertOptions(
                column_types={c: pa.float64() for c in names[:ncol]},
                include_columns=names[:ncol],
                null_values=[""],
                strings_can_be_null=False,
            ),
        )
    except (pa.ArrowInvalid, pa.ArrowTypeError, pa.ArrowNotImplementedError):
        return None
    if t.num_rows != n:
        return None
    # one row-major (R, ncol - 1) copy, nulls NaN, in one call (a column at a time took six times as long)
    m = np.asarray(
        cast(Any, t.select(names[1:ncol])).to_tensor(null_to_nan=True, row_major=True)
    )  # the stubs lack to_tensor
    return m[:, 0].copy(), np.ascontiguousarray(m[:, 1:])


def _locate_bad_cell(f: BinaryIO, path: Path) -> None:
    """Raise the InputError of the first cell that is not a number (slow: only after pandas failed)."""
    for k, raw in enumerate(f):
        line = raw.decode("utf-8", errors="replace").rstrip("\r\n")
        for c in line.split("\t"):
            _float(c, path, f"line {6 + k}")


def _frame_index(time_s: np.ndarray, rate: float, path: Path) -> tuple[np.ndarray, int]:
    """Each row's frame number from the Time column (0-based), and how many frames the writer dropped."""
    n = time_s.size
    if not np.all(np.isfinite(time_s)):
        k = int(np.flatnonzero(~np.isfinite(time_s))[0])
        raise InputError(path, f"data row {k + 1}", "the Time cell is empty or not finite")
    if n < 2:
        return np.arange(n), 0
    pos = (time_s - time_s[0]) * rate
    k = np.rint(pos)
    off = np.abs(pos - k) > TIME_TOL
    step = np.diff(k)
    bad = np.concatenate([[False], (step < 1)]) | off
    if bad.any():
        i = max(int(np.flatnonzero(bad)[0]), 1)
        d = (time_s[i] - time_s[i - 1]) * rate
        what = (
            "falls back"
            if d < 0
            else "repeats"
            if abs(d) < 0.5
            else f"is {pos[i] - k[i]:+.2f} frames off the DataRate grid"
        )
        raise InputError(
            path,
            f"data row {i + 1}",
            f"Time {what} (row {i}: {time_s[i - 1]:.6g} s, row {i + 1}: {time_s[i]:.6g} s); expected steps of whole frames of 1/DataRate = {1 / rate:.6g} s",
        )
    frames = k.astype(np.int64)
    return frames, int(frames[-1] + 1 - n)


def write_trc(path: str | Path, trial: MarkerTrial, *, units: str = "mm") -> None:
    """Write a trial as TRC (atomically). NaN becomes an empty cell."""
    scale = 1.0 / UNIT_SCALE[units]
    n, m, _ = trial.positions.shape
    path = Path(path)
    out = [
        "PathFileType\t4\t(X/Y/Z)\t" + "".join(c if c.isprintable() else "?" for c in path.name),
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
