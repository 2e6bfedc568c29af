"""GOM on trials: the start, one batched solve, and the result with its flags."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.base import Reconstruction
from bonepose.methods.gom.initial import fill_unplaced, som_fits, start, starts, weights_from_residuals
from bonepose.methods.gom.options import GomOptions
from bonepose.methods.gom.problem import Problem
from bonepose.methods.gom.solver import solve
from bonepose.model import Coordinates, Model, Poses
from bonepose.so3 import finite_points

Array = NDArray[np.float64]

__all__ = [
    "reconstruct",
    "reconstruct_many",
    "reconstruct_batch",
    "reconstruct_chunked",
    "reconstruct_parallel",
    "result",
    "BLOCK_FRAMES",
]


def reconstruct(model: Model, markers: Array, options: GomOptions = GomOptions()) -> Reconstruction:
    """GOM reconstruction of (N, M, 3) markers (m, ``model.marker_labels`` order), started from the SOM/TA pose.

    Examples
    --------
    >>> from bonepose.io import read_trc, load_markermap
    >>> from bonepose.calibration.static import calibrate
    >>> model = calibrate(read_trc("resources/opensim_subject01/subject01_static.trc"), load_markermap("src/bonepose/data/markermaps/opensim_gait2354.yaml"))
    >>> walk = read_trc("resources/opensim_subject01/subject01_walk1.trc")
    >>> markers = walk.select(list(model.marker_labels))
    >>> rec = reconstruct(model, markers)
    >>> rec.poses.p.shape, float(rec.iterations.mean()) < 10
    ((151, 3, 3), True)
    """
    return reconstruct_chunked(model, markers, options, chunk_frames=max(markers.shape[0], 1))


def reconstruct_many(model: Model, trials: list[Array], options: GomOptions = GomOptions()) -> list[Reconstruction]:
    """GOM on several trials, [(N_k, M, 3) markers, ...], solved in one batch.

    Each trial gets its own SOM start and weights, exactly as
    :func:`reconstruct` would give it; the frames are then solved together.
    Complete trials (no gaps) also share one SOM pass, since a gap-free
    start never looks across frames.
    """
    if not trials:
        return []
    whole, _, bounds = reconstruct_batch(model, trials, options)
    return [whole.frames(slice(int(a), int(b))) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def reconstruct_batch(
    model: Model, trials: list[Array], options: GomOptions = GomOptions()
) -> tuple[Reconstruction, Array, NDArray]:
    """:func:`reconstruct_many` before the split: one result for all frames, the markers (N, M, 3) and the trial bounds (T + 1,)."""
    markers = np.concatenate(trials, axis=0)
    bounds = np.cumsum([0] + [len(m) for m in trials])
    if np.all(np.isfinite(markers)):
        som, e = som_fits(model, markers, options)
        q0 = model.coordinates(som)
        if not (np.all(np.isfinite(q0.rotations)) and np.all(np.isfinite(q0.root_position))):
            # a degenerate cluster somewhere: each trial's own start fills its gaps
            q0, w, e = starts(model, trials, options)
        else:
            w = weights_from_residuals(model, e, options.weighting, bounds)
    else:
        q0, w, e = starts(model, trials, options)
    q, info = solve(Problem(model), markers, q0, w, options)
    return result(model, q, info, markers, w, e), markers, bounds


def reconstruct_chunked(
    model: Model,
    markers: Array,
    options: GomOptions = GomOptions(),
    *,
    chunk_frames: int = 5000,
    progress: Callable[[int, int], None] | None = None,
) -> Reconstruction:
    """:func:`reconstruct` for long trials: the same result, solved ``chunk_frames`` at a time.

    The weights come from the whole trial's SOM residuals, as in
    :func:`reconstruct`, so chunking changes nothing but the memory held and
    the progress reported (``progress(done, total)`` after each chunk).
    """
    if chunk_frames < 1:
        raise ValueError(f"chunk_frames must be at least 1, got {chunk_frames}")
    q0, w, e = start(model, markers, options)
    problem = Problem(model)
    n = markers.shape[0]
    q = Coordinates(root_position=q0.root_position.copy(), rotations=q0.rotations.copy())
    info = {
        k: np.empty(n, dtype=t)
        for k, t in (("converged", bool), ("iterations", np.int64), ("cost", float), ("initial_cost", float))
    }
    for first in range(0, n, chunk_frames):
        sl = slice(first, min(first + chunk_frames, n))
        qc, ic = solve(problem, markers[sl], q0.take(np.arange(sl.start, sl.stop)), w[sl], options)
        q.root_position[sl], q.rotations[sl] = qc.root_position, qc.rotations
        for k in info:
            info[k][sl] = ic[k]
        if progress is not None:
            progress(sl.stop, n)
    return result(model, q, info, markers, w, e)


def result(
    model: Model,
    q: Coordinates,
    info: dict[str, NDArray],
    markers: Array,
    w: Array,
    e: Array,
    method: str = "gom",
    poses: Poses | None = None,
) -> Reconstruction:
    """The :class:`Reconstruction` of a solution ``q`` with the solver's ``info``, weights ``w`` and SOM residuals ``e``
    (``poses``: ``model.forward(q)``, where the caller has it already)."""
    poses = model.forward(q) if poses is None else poses
    return Reconstruction(
        method=method,
        poses=poses,
        valid=np.all(np.isfinite(poses.p), axis=(1, 2)),
        converged=info["converged"],
        iterations=info["iterations"],
        cost=info["cost"],
        initial_cost=info["initial_cost"],
        markers_used=finite_points(markers).sum(axis=1),
        extra={"som_residual": e, "weights": w},
    )


#: The frames of a block in :func:`reconstruct_parallel`: its unit of work.
BLOCK_FRAMES = 10_000


def reconstruct_parallel(
    model: Model,
    markers: Array,
    options: GomOptions = GomOptions(),
    *,
    workers: int = 2,
    block_frames: int = BLOCK_FRAMES,
) -> Reconstruction:
    """:func:`reconstruct` on ``workers`` threads: the trial cut into blocks of ``block_frames``, solved side by side.

    The compiled kernels release the GIL, so the blocks run in parallel. The
    weights come from the whole trial's SOM residuals, as in
    :func:`reconstruct`, and every frame is its own problem, so the result is
    :func:`reconstruct`'s whatever ``workers`` and ``block_frames`` are.

    Examples
    --------
    >>> from bonepose.io import read_trc, load_markermap
    >>> from bonepose.calibration.static import calibrate
    >>> model = calibrate(read_trc("resources/opensim_subject01/subject01_static.trc"), load_markermap("src/bonepose/data/markermaps/opensim_gait2354.yaml"))
    >>> walk = read_trc("resources/opensim_subject01/subject01_walk1.trc")
    >>> markers = walk.select(list(model.marker_labels))
    >>> import numpy as np
    >>> a, b = reconstruct(model, markers), reconstruct_parallel(model, markers, workers=2, block_frames=40)
    >>> np.array_equal(a.poses.R, b.poses.R) and np.array_equal(a.poses.p, b.poses.p)
    True
    """

    if workers < 1 or block_frames < 1:
        raise ValueError(f"workers and block_frames must be at least 1, got {workers} and {block_frames}")
    n = markers.shape[0]
    blocks = [slice(a, min(a + block_frames, n)) for a in range(0, n, block_frames)]
    # SOM's compiled fit serves complete trials only, so a trial with gaps is fitted whole, as reconstruct() fits it
    parts = blocks if np.all(np.isfinite(markers)) else [slice(0, n)]

    # every step that is frame by frame runs in the blocks (numpy releases the GIL too): the start's coordinates,
    # the solve and the poses; the gap filling and the weights look across frames and run once, on the whole
    def fit_block(sl: slice) -> tuple[Coordinates, Array]:
        som, e = som_fits(model, markers[sl], options)
        return model.coordinates(som), e

    with ThreadPoolExecutor(max_workers=workers) as pool:
        fits = list(pool.map(fit_block, parts))
    e = np.concatenate([f[1] for f in fits])
    q0 = fill_unplaced(model, Coordinates.concatenate([f[0] for f in fits]))
    w = weights_from_residuals(model, e, options.weighting)
    problem = Problem(model)

    def solve_block(sl: slice) -> tuple[Coordinates, dict[str, NDArray], Poses]:
        q, info = solve(problem, markers[sl], q0.take(np.arange(sl.start, sl.stop)), w[sl], options)
        return q, info, model.forward(q)

    with ThreadPoolExecutor(max_workers=workers) as pool:
        solved = list(pool.map(solve_block, blocks))
    q = Coordinates.concatenate([s[0] for s in solved])
    info = {k: np.concatenate([s[1][k] for s in solved]) for k in solved[0][1]}
    poses = Poses(
        R=np.concatenate([s[2].R for s in solved]), p=np.concatenate([s[2].p for s in solved]), segments=model.names
    )
    return result(model, q, info, markers, w, e, poses=poses)
