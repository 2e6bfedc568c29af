"""The workflow's documented result files: poses and markers (Parquet), angles (CSV).

Every writer is deterministic (fixed column order, fixed Parquet writer
options, no timestamps) and atomic (temporary file, then rename).

**Poses** (Parquet, long form, one row per frame and segment)::

    frame, time_s, segment, R11..R33, px, py, pz,
    valid, converged, iterations, cost, markers_used

``R`` is the segment-to-lab rotation, row-major; ``p`` the segment origin
in m. The last five columns are the method's per-frame flags, repeated on
each segment's row.

**Markers** (Parquet, long form)::

    frame, time_s, marker, x_m, y_m, z_m

**Angles** (CSV)::

    frame, time_s, joint, side, flexion_deg, adduction_deg, rotation_deg
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from numpy.typing import NDArray

from bonepose.exceptions import InputError
from bonepose.io.atomic import atomic_path
from bonepose.model import JointInfo, Model, Poses

if TYPE_CHECKING:
    from bonepose.methods.base import Reconstruction

__all__ = [
    "write_poses",
    "read_poses",
    "write_markers",
    "read_markers",
    "write_csv",
    "CSV_BLOCK_ROWS",
    "read_csv",
    "write_angles",
    "write_clinical_angles",
    "read_table",
    "read_angle_table",
    "write_reconstruction",
    "read_model_markers",
    "POSE_COLUMNS",
    "FLAG_COLUMNS",
    "EXTRA_FLAG_COLUMNS",
]

POSE_COLUMNS = ["frame", "time_s", "segment"] + [f"R{i}{j}" for i in range(1, 4) for j in range(1, 4)] + ["px", "py", "pz"]
FLAG_COLUMNS = ["valid", "converged", "iterations", "cost", "markers_used"]
#: Per-frame flags only a lab trial's poses have: the marker samples gap-filled in the frame (bonepose.preprocess).
EXTRA_FLAG_COLUMNS = ["markers_filled"]

_PARQUET_OPTIONS = dict(compression="zstd", compression_level=3, use_dictionary=True, write_statistics=False, store_schema=False)


_NUMPY_TYPES = {pa.float64(): np.float64, pa.int32(): np.int32, pa.int64(): np.int64}


def _numpy(table: pa.Table, name: str) -> NDArray:
    """A column as a numpy array, read from the Arrow buffers.

    pyarrow's own ``to_numpy`` imports pandas (about 1 s), which would
    dominate a per-trial workflow job.
    """
    a = table.column(name).combine_chunks()
    if a.type == pa.bool_():
        return np.asarray(a.to_pylist(), dtype=bool)
    dtype = _NUMPY_TYPES.get(a.type)
    if dtype is None or a.null_count:
        raise ValueError(f"column {name!r}: unsupported type {a.type} or nulls")
    return np.frombuffer(a.buffers()[1], dtype=dtype, count=len(a), offset=a.offset * np.dtype(dtype).itemsize).copy()


def _array(x: NDArray) -> pa.Array:
    """A numeric Arrow array over a numpy array's buffer (``pa.array`` imports pandas)."""
    x = np.ascontiguousarray(x)
    types = {np.dtype(np.float64): pa.float64(), np.dtype(np.int32): pa.int32(), np.dtype(np.int64): pa.int64()}
    if x.dtype == np.bool_:
        bits = np.packbits(x, bitorder="little")
        return pa.Array.from_buffers(pa.bool_(), len(x), [None, pa.py_buffer(bits)])
    return pa.Array.from_buffers(types[x.dtype], len(x), [None, pa.py_buffer(x)])


def _strings(values: list[str]) -> pa.Array:
    """A UTF-8 Arrow array built from its offsets and data buffers."""
    raw = [v.encode("utf-8") for v in values]
    offsets = np.zeros(len(raw) + 1, dtype=np.int32)
    np.cumsum([len(b) for b in raw], out=offsets[1:])
    return pa.Array.from_buffers(pa.string(), len(raw), [None, pa.py_buffer(offsets), pa.py_buffer(b"".join(raw))])


def _table(columns: dict[str, NDArray | list[str]]) -> pa.Table:
    arrays = [_strings(v) if isinstance(v, list) else _array(np.asarray(v)) for v in columns.values()]
    return pa.Table.from_arrays(arrays, names=list(columns))


def _write_table(path: str | Path, table: pa.Table) -> None:
    with atomic_path(path) as tmp:
        pq.write_table(table.replace_schema_metadata(None), tmp, **_PARQUET_OPTIONS)


def write_poses(path: str | Path, poses: Poses, time_s: NDArray, flags: dict[str, NDArray] | None = None) -> None:
    """Write (N, S) poses in the documented long form.

    Examples
    --------
    >>> from bonepose.io import read_trc, load_markermap
    >>> from bonepose.calibration import calibrate
    >>> model = calibrate(read_trc("resources/opensim_subject01/subject01_static.trc"), load_markermap("resources/markermaps/opensim_gait2354.yaml"))
    >>> walk = read_trc("resources/opensim_subject01/subject01_walk1.trc")
    >>> markers = walk.select(list(model.marker_labels))
    >>> from bonepose.methods import reconstruct
    >>> rec = reconstruct("gom", model, markers)
    >>> write_poses(tmp + "poses.parquet", rec.poses, walk.time_s)
    >>> poses, time_s, flags = read_poses(tmp + "poses.parquet")
    >>> bool((poses.R == rec.poses.R).all()), time_s.shape
    (True, (151,))
    """
    n, S = poses.p.shape[:2]
    cols: dict[str, NDArray | list[str]] = {
        "frame": np.repeat(np.arange(n, dtype=np.int32), S),
        "time_s": np.repeat(np.asarray(time_s, dtype=float), S),
        "segment": list(poses.segments) * n,
    }
    Rf = poses.R.reshape(n * S, 9)
    for k, name in enumerate(POSE_COLUMNS[3:12]):
        cols[name] = Rf[:, k]
    pf = poses.p.reshape(n * S, 3)
    for k, name in enumerate(("px", "py", "pz")):
        cols[name] = pf[:, k]
    if flags is not None:
        for name in FLAG_COLUMNS + [k for k in flags if k not in FLAG_COLUMNS]:  # a lab trial's markers_filled after the standard ones
            v = np.asarray(flags[name])
            v = v.astype(np.int64) if v.dtype.kind in "iu" else v.astype(float) if v.dtype.kind == "f" else v.astype(bool)
            cols[name] = np.repeat(v, S)
    _write_table(path, _table(cols))


def read_poses(path: str | Path) -> tuple[Poses, NDArray, dict[str, NDArray]]:
    """Read a poses file: (Poses, time_s (N,), flags per frame)."""
    t = pq.ParquetFile(path).read()  # not read_table: it imports pyarrow.dataset and pandas (~1 s)
    seg_all = t.column("segment").to_pylist()
    frames = _numpy(t, "frame")
    n = int(frames.max()) + 1
    S = len(seg_all) // n
    segments = tuple(seg_all[:S])
    R = np.column_stack([_numpy(t, c) for c in POSE_COLUMNS[3:12]]).reshape(n, S, 3, 3)
    p = np.column_stack([_numpy(t, c) for c in ("px", "py", "pz")]).reshape(n, S, 3)
    time_s = _numpy(t, "time_s")[::S]
    flags = {c: _numpy(t, c)[::S] for c in [*FLAG_COLUMNS, *EXTRA_FLAG_COLUMNS] if c in t.column_names}
    return Poses(R=R, p=p, segments=segments), time_s, flags


def write_markers(path: str | Path, labels: tuple[str, ...], markers: NDArray, time_s: NDArray) -> None:
    """Write (N, M, 3) marker positions (m) in the documented long form."""
    n, m, _ = markers.shape
    xyz = markers.reshape(n * m, 3)
    _write_table(
        path,
        _table(
            {
                "frame": np.repeat(np.arange(n, dtype=np.int32), m),
                "time_s": np.repeat(np.asarray(time_s, dtype=float), m),
                "marker": list(labels) * n,
                "x_m": xyz[:, 0],
                "y_m": xyz[:, 1],
                "z_m": xyz[:, 2],
            }
        ),
    )


def write_reconstruction(path: str | Path, rec: Reconstruction, time_s: NDArray) -> None:
    """:func:`write_poses` of a :class:`~bonepose.methods.base.Reconstruction`, with its per-frame flags."""
    write_poses(path, rec.poses, time_s, {k: getattr(rec, k) for k in FLAG_COLUMNS})


def read_model_markers(path: str | Path, model: Model) -> tuple[NDArray, NDArray]:
    """The markers (N, M, 3) m and times (N,) s of :func:`write_markers`, checked against the model's marker order."""
    labels, markers, time_s = read_markers(path)
    if labels != model.marker_labels:
        raise InputError(path, "markers", f"{', '.join(labels)} differ from the model's {', '.join(model.marker_labels)}")
    return markers, time_s


def read_markers(path: str | Path) -> tuple[tuple[str, ...], NDArray, NDArray]:
    """Read a markers file: (labels, (N, M, 3) positions in m, time_s (N,))."""
    t = pq.ParquetFile(path).read()  # not read_table: it imports pyarrow.dataset and pandas (~1 s)
    lab_all = t.column("marker").to_pylist()
    n = int(_numpy(t, "frame").max()) + 1
    m = len(lab_all) // n
    xyz = np.column_stack([_numpy(t, c) for c in ("x_m", "y_m", "z_m")]).reshape(n, m, 3)
    return tuple(lab_all[:m]), xyz, _numpy(t, "time_s")[::m]


def _cell(v: object) -> str:
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return "" if np.isnan(f) else repr(f)
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    return str(v)


def _column_cells(values: list | NDArray) -> tuple[list[str], bool]:
    """A column's cells as :func:`_cell` writes them, and whether they are plain (no character CSV would quote).

    Numbers, and columns of one built-in type, in one pass each: a long trial's tables have millions of cells.
    """
    if isinstance(values, np.ndarray) and values.dtype.kind == "f":
        return _float_cells(values.astype(float).tolist()), True
    if isinstance(values, np.ndarray) and values.dtype.kind in "iu":
        return list(map(str, values.tolist())), True
    kinds = set(map(type, values))
    if kinds == {float}:
        return _float_cells(values), True
    if kinds == {int}:
        return list(map(str, values)), True
    cells = list(values) if kinds == {str} else [_cell(v) for v in values]
    return cells, _QUOTED.search("".join(set(cells))) is None  # one scan of the distinct cells, not one per cell


def _float_cells(xs: list[float]) -> list[str]:
    return ["" if v != v else repr(v) for v in xs]


#: A cell CSV quotes (RFC 4180): one holding the delimiter, a quote or a line break.
_QUOTED = re.compile(r'[,"\r\n]')


#: write_csv formats and writes this many rows at a time, so a long trial's tables never hold all their cells as text.
CSV_BLOCK_ROWS = 1 << 16


def write_csv(path: str | Path, columns: dict[str, list | NDArray]) -> None:
    """Write columns as CSV (RFC 4180 quoting), floats as their shortest round-trip repr, NaN empty.

    Written a block of :data:`CSV_BLOCK_ROWS` rows at a time. Where no cell of a block needs quoting (and there
    are two columns or more: a lone empty cell is written ``""``), its lines are joined directly: the csv
    module's bytes (a test holds it) in a third of its time.
    """
    names = list(columns)
    lengths = {len(v) for v in columns.values()}
    if len(lengths) > 1:
        raise ValueError(f"columns of different lengths: {sorted(lengths)}")
    n = lengths.pop() if lengths else 0
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(_csv_lines([[c] for c in names], plain=not any(_QUOTED.search(c) for c in names)) if names else "\n")
        for a in range(0, n, CSV_BLOCK_ROWS):
            block = [_column_cells(columns[c][a : a + CSV_BLOCK_ROWS]) for c in names]
            f.write(_csv_lines([cells for cells, _ in block], plain=all(p for _, p in block)))


def _csv_lines(cells: list[list[str]], *, plain: bool) -> str:
    """The CSV lines of columns of cells: joined directly where ``plain`` and two columns or more, else by the csv module."""
    if plain and len(cells) > 1:
        return "".join([",".join(row) + "\n" for row in zip(*cells, strict=True)])
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(zip(*cells, strict=True))
    return buf.getvalue()


def read_csv(path: str | Path) -> dict[str, list[str]]:
    """Read a CSV written by :func:`write_csv` as columns of strings."""
    with open(path, encoding="utf-8", newline="") as f:
        rows = list(csv.reader(f))
    names = rows[0]
    return {c: [r[k] for r in rows[1:]] for k, c in enumerate(names)}


def write_angles(path: str | Path, angles: dict[str, NDArray], joints: Mapping[str, JointInfo], time_s: NDArray) -> None:
    """Write joint angles ({joint name: (N, 3) rad}) in the documented CSV, in degrees; ``joints`` is the model's :meth:`~bonepose.model.Model.joint_map`."""
    names = list(angles)
    n = [angles[j].shape[0] for j in names]
    deg = np.concatenate([np.degrees(angles[j]) for j in names], axis=0) if names else np.zeros((0, 3))
    t = np.asarray(time_s, dtype=float)
    write_csv(
        path,
        {
            "frame": np.concatenate([np.arange(k) for k in n]).tolist() if names else [],
            "time_s": np.concatenate([t[:k] for k in n]) if names else t[:0],
            "joint": [joints[j].kind for j, k in zip(names, n, strict=True) for _ in range(k)],
            "side": [joints[j].side for j, k in zip(names, n, strict=True) for _ in range(k)],
            "flexion_deg": deg[:, 0],
            "adduction_deg": deg[:, 1],
            "rotation_deg": deg[:, 2],
        },
    )


def write_clinical_angles(path: str | Path, angles: dict[tuple[str, str], NDArray], time_s: NDArray) -> None:
    """Write a lab trial's clinical angles ({(joint, side): (N, 3) rad}, :mod:`bonepose.gait.kinematics`) as ``angles.csv``, in degrees.

    Columns: frame, time_s, joint (pelvis, hip, knee, ankle,
    foot_progression), side, and sagittal_deg, frontal_deg, transverse_deg
    (what each is per joint, and its sign: the module's table; empty where
    not defined or not computed).
    """
    keys = list(angles)
    t = np.asarray(time_s, dtype=float)
    n = t.shape[0]
    deg = np.concatenate([np.degrees(angles[k]) for k in keys], axis=0) if keys else np.zeros((0, 3))
    write_csv(
        path,
        {
            # each frame's number and time formatted once, not once per angle (a long trial's time cells were a quarter of its reprs)
            "frame": list(map(str, range(n))) * len(keys),
            "time_s": _float_cells(t.tolist()) * len(keys),
            "joint": [k[0] for k in keys for _ in range(n)],
            "side": [k[1] for k in keys for _ in range(n)],
            "sagittal_deg": deg[:, 0],
            "frontal_deg": deg[:, 1],
            "transverse_deg": deg[:, 2],
        },
    )


def read_table(path: str | Path) -> dict[str, list]:
    """Read a CSV of :func:`write_csv`; columns whose cells all parse become floats."""
    cols: dict[str, list] = dict(read_csv(path))
    for c, vals in cols.items():
        try:
            cols[c] = [float(v) if v != "" else float("nan") for v in vals]
        except ValueError:
            pass
    return cols


def read_angle_table(path: str | Path, *, side: str) -> dict[str, NDArray]:
    """Angles CSV -> {``hip``/``knee``: (N, 3) degrees} for one side."""
    t = read_csv(path)
    out: dict[str, list] = {}
    for j, s, f, a, r in zip(t["joint"], t["side"], t["flexion_deg"], t["adduction_deg"], t["rotation_deg"], strict=True):
        if s == side:
            out.setdefault(j, []).append((float(f), float(a), float(r)))
    return {j: np.asarray(v) for j, v in out.items()}
