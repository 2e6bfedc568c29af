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

from pathlib import Path
from typing import Any, cast

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from numpy.typing import NDArray

from bonepose._shared.atomic import atomic_path
from bonepose.exceptions import InputError
from bonepose.model import Model, Poses

__all__ = [
    "write_poses",
    "read_poses",
    "write_markers",
    "read_markers",
    "read_model_markers",
    "POSE_COLUMNS",
    "FLAG_COLUMNS",
    "EXTRA_FLAG_COLUMNS",
]

POSE_COLUMNS = (
    ["frame", "time_s", "segment"] + [f"R{i}{j}" for i in range(1, 4) for j in range(1, 4)] + ["px", "py", "pz"]
)
FLAG_COLUMNS = ["valid", "converged", "iterations", "cost", "markers_used"]
#: Per-frame flags only a lab trial's poses have: the marker samples gap-filled in the frame (bonepose.signal).
EXTRA_FLAG_COLUMNS = ["markers_filled"]

_PARQUET_OPTIONS: dict[str, Any] = dict(
    compression="zstd", compression_level=3, use_dictionary=True, write_statistics=False, store_schema=False
)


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
    data = a.buffers()[1]
    assert data is not None  # a numeric array without nulls has its data buffer
    return np.frombuffer(cast(Any, data), dtype=dtype, count=len(a), offset=a.offset * np.dtype(dtype).itemsize).copy()


def _array(x: NDArray) -> pa.Array:
    """A numeric Arrow array over a numpy array's buffer (``pa.array`` imports pandas)."""
    x = np.ascontiguousarray(x)
    types = {np.dtype(np.float64): pa.float64(), np.dtype(np.int32): pa.int32(), np.dtype(np.int64): pa.int64()}
    if x.dtype == np.bool_:
        bits = np.packbits(x, bitorder="little")
        return pa.Array.from_buffers(pa.bool_(), len(x), [None, pa.py_buffer(cast(Any, bits))])
    return pa.Array.from_buffers(types[x.dtype], len(x), [None, pa.py_buffer(cast(Any, x))])


def _strings(values: list[str]) -> pa.Array:
    """A UTF-8 Arrow array built from its offsets and data buffers."""
    raw = [v.encode("utf-8") for v in values]
    offsets = np.zeros(len(raw) + 1, dtype=np.int32)
    np.cumsum([len(b) for b in raw], out=offsets[1:])
    return pa.Array.from_buffers(
        pa.string(), len(raw), [None, pa.py_buffer(cast(Any, offsets)), pa.py_buffer(b"".join(raw))]
    )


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
    >>> from bonepose.calibration.static import calibrate
    >>> model = calibrate(read_trc("resources/opensim_subject01/subject01_static.trc"), load_markermap("src/bonepose/data/markermaps/opensim_gait2354.yaml"))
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
        for name in FLAG_COLUMNS + [
            k for k in flags if k not in FLAG_COLUMNS
        ]:  # a lab trial's markers_filled after the standard ones
            v = np.asarray(flags[name])
            v = (
                v.astype(np.int64)
                if v.dtype.kind in "iu"
                else v.astype(float)
                if v.dtype.kind == "f"
                else v.astype(bool)
            )
            cols[name] = np.repeat(v, S)
    _write_table(path, _table(cols))


def read_poses(path: str | Path) -> tuple[Poses, NDArray, dict[str, NDArray]]:
    """Read a poses file: (Poses, time_s (N,), flags per frame)."""
    t = pq.ParquetFile(path).read()  # not read_table: it imports pyarrow.dataset and pandas (~1 s)
    seg_all = t.column("segment").to_pylist()
    frames = _numpy(t, "frame")
    n = int(frames.max()) + 1
    S = len(seg_all) // n
    segments = tuple(str(s) for s in seg_all[:S])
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


def read_model_markers(path: str | Path, model: Model) -> tuple[NDArray, NDArray]:
    """The markers (N, M, 3) m and times (N,) s of :func:`write_markers`, checked against the model's marker order."""
    labels, markers, time_s = read_markers(path)
    if labels != model.marker_labels:
        raise InputError(
            path, "markers", f"{', '.join(labels)} differ from the model's {', '.join(model.marker_labels)}"
        )
    return markers, time_s


def read_markers(path: str | Path) -> tuple[tuple[str, ...], NDArray, NDArray]:
    """Read a markers file: (labels, (N, M, 3) positions in m, time_s (N,))."""
    t = pq.ParquetFile(path).read()  # not read_table: it imports pyarrow.dataset and pandas (~1 s)
    lab_all = t.column("marker").to_pylist()
    n = int(_numpy(t, "frame").max()) + 1
    m = len(lab_all) // n
    xyz = np.column_stack([_numpy(t, c) for c in ("x_m", "y_m", "z_m")]).reshape(n, m, 3)
    return tuple(str(x) for x in lab_all[:m]), xyz, _numpy(t, "time_s")[::m]
