"""Compile the solver ahead of the first run: ``python -m bonepose.methods.warm`` (``make env`` runs it).

GOM's kernel and SOM's start run in C (:mod:`bonepose.methods.native`), built
by the C compiler on first use into a cache (about
:data:`bonepose.methods.native.BUILD_SECONDS` s), or in Numba, compiled on
first use and cached on disk (``__pycache__`` beside
:mod:`bonepose.methods.gom.kernel`, or ``NUMBA_CACHE_DIR``; about
:data:`bonepose.methods.gom.solver.COMPILE_SECONDS` s). Without this step the
first ``bonepose reconstruct`` pays the build (and says so). This builds the
C library and reconstructs a few frames of a synthetic two-legged model by
each compiled backend, which compiles every kernel that the CLI, the
workflow and the tests use, and prints how long it took; with warm caches it
takes a second.
"""

from __future__ import annotations

import sys
import time

import numpy as np

__all__ = ["warm", "main"]


def warm() -> float:
    """Build or compile (or load from the caches) the kernels of GOM and of its start, C's and Numba's; return the seconds it took."""
    from bonepose.methods import gom, native  # the compiled kernels on first use: Numba's import costs a second
    from bonepose.methods.gom import kernel  # the compiled kernels on first use: Numba's import costs a second
    from bonepose.model import (  # the compiled kernels on first use: Numba's import costs a second
        BallJoint,
        FreeJoint,
        Model,
        Poses,
        Segment,
    )

    t0 = time.perf_counter()
    backends = [b for b, ok in (("c", native.available()), ("numba", kernel.compiled())) if ok]
    if not backends:
        return 0.0
    rng = np.random.default_rng(0)

    def seg(name: str, parent: str | None, centre: list[float], side: str, kind: str) -> Segment:
        joint = FreeJoint() if parent is None else BallJoint()
        labels = tuple(f"{name}.{k}" for k in range(4))
        return Segment(
            name,
            parent,
            joint,
            "root" if parent is None else f"j_{name}",
            np.asarray(centre, dtype=float),
            labels,
            rng.normal(scale=0.05, size=(4, 3)),
            side,
            kind,
        )

    segments = [seg("pelvis", None, [0, 0, 0], "none", "pelvis")]
    for sfx, side, z in (("_r", "right", 0.08), ("_l", "left", -0.08)):
        segments += [
            seg(f"thigh{sfx}", "pelvis", [0, -0.1, z], side, "thigh"),
            seg(f"shank{sfx}", f"thigh{sfx}", [0, -0.4, 0], side, "shank"),
        ]
    model = Model(segments=tuple(segments), points={}, meta={})
    n = 8
    R = np.broadcast_to(np.eye(3), (n, model.n_segments, 3, 3)).copy()
    p = np.zeros((n, model.n_segments, 3))
    truth = model.forward(model.coordinates(Poses(R=R, p=p, segments=model.names)))
    markers = model.markers(truth) + rng.normal(scale=0.002, size=(n, len(model.marker_labels), 3))
    for backend in backends:
        gom.reconstruct(model, markers, gom.GomOptions(backend=backend))  # type: ignore[arg-type]
    return time.perf_counter() - t0


def main() -> int:
    from bonepose.methods import native  # the compiled kernels on first use: Numba's import costs a second
    from bonepose.methods.gom.solver import (
        kernel_available,  # the compiled kernels on first use: Numba's import costs a second
    )

    t0 = time.perf_counter()  # the C library is built by the first question about it, below
    if not kernel_available():
        print("bonepose: no C compiler and no Numba: the solver runs in numpy, nothing to compile")
        return 0
    warm()
    seconds = time.perf_counter() - t0
    where = (
        f"the C library {native.library_path()}"
        if native.available()
        else "Numba's cache (no C compiler: the C kernels are not built)"
    )
    print(
        f"bonepose: the solver is compiled, in {where} ({seconds:.1f} s{', most of it compiling' if seconds > 3 else ''}); runs load it from there"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
