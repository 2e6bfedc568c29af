"""GOM's damped Newton iteration: a compiled kernel, or the same algorithm in numpy.

:func:`solve` runs the C kernel (:mod:`bonepose.methods.native`) where it
can, else Numba's (:mod:`.kernel`), which gives the same bits; or
:func:`solve_numpy`, batched over frames (converged frames drop out of the
active set), where neither is available, the model's joint axes are not
constant, or ``backend="numpy"``. Both take the full Newton step where its
damped Hessian is positive definite and the Gauss–Newton one elsewhere, and
accept a step unless it raises the cost by more than the cost's own
rounding noise.
"""

from __future__ import annotations

import glob
import logging
import os
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.gom.options import NOISE_FACTOR, GomOptions
from bonepose.methods.gom.problem import Problem
from bonepose.model import Coordinates
from bonepose.so3 import finite_points

Array = NDArray[np.float64]

__all__ = [
    "solve",
    "solve_numpy",
    "kernel_available",
    "kernel_cached",
    "compiled_kernel",
    "kernel_arguments",
    "newton_step",
    "COMPILE_SECONDS",
]


def kernel_available() -> bool:
    """True where a compiled kernel runs (the C library, or Numba importable; not turned off)."""
    from bonepose.methods import native  # the compiled kernels on first use: Numba's import costs a second

    return native.compiled_backend("auto") is not None


def compiled_kernel(backend: str) -> Callable[..., Any] | None:
    """The compiled ``solve_frames`` that ``backend`` asks for ("auto": C, else Numba), or None for numpy.

    Raises RuntimeError where ``backend`` names a kernel that is not available here.
    """
    from bonepose.methods import native  # the compiled kernels on first use: Numba's import costs a second

    which = native.compiled_backend(backend)
    if which == "c":
        return native.solve_frames
    if which == "numba":
        from bonepose.methods.gom import kernel  # the compiled kernels on first use: Numba's import costs a second

        _announce_compile()
        return kernel.solve_frames
    return None


#: About how long the kernel's first compile takes on a laptop-class core (s), for the message that announces it.
COMPILE_SECONDS = 25


def kernel_cached() -> bool:
    """True when this process has Numba's kernel, or Numba's cache on disk has it (so no compile is due)."""

    from bonepose.methods.gom import kernel  # the compiled kernels on first use: Numba's import costs a second

    if getattr(kernel.solve_frames, "signatures", None):
        return True
    roots = (
        [os.environ["NUMBA_CACHE_DIR"]]
        if os.environ.get("NUMBA_CACHE_DIR")
        else [os.path.join(os.path.dirname(kernel.__file__), "__pycache__")]
    )
    return any(glob.glob(os.path.join(r, "**", "kernel.solve_frames-*.nbi"), recursive=True) for r in roots)


def _announce_compile() -> None:

    if not kernel_cached():
        logging.getLogger(__name__).info(
            "compiling the solver (once, about %d s; later runs use the cache)", COMPILE_SECONDS
        )


def solve(
    problem: Problem,
    markers: Array,
    q0: Coordinates,
    w: Array,
    options: GomOptions = GomOptions(),
) -> tuple[Coordinates, dict[str, NDArray]]:
    """Minimise Eq. (3) from ``q0`` for every frame at once.

    Parameters
    ----------
    problem : Problem
        The model's problem (:class:`~.problem.Problem`).
    markers : (N, M, 3) array, m
        Measured markers in ``model.marker_labels`` order; NaN = missing
        (its residual is dropped for that frame).
    q0 : Coordinates
        Start (N frames).
    w : (N, M) array
        Marker weights.
    options : GomOptions
        Tolerances, and the backend (compiled kernel or numpy).

    Returns
    -------
    q : Coordinates
        The solution.
    info : dict
        ``converged`` (N,) bool, ``iterations`` (N,) int, ``cost`` and
        ``initial_cost`` (N,) float.
    """
    enc = problem.kernel_model if options.backend != "numpy" else None
    if enc is None and options.backend in ("c", "numba"):
        raise RuntimeError(
            f"the {options.backend} GOM backend does not serve this model: a joint's axes are not constant"
        )
    solve_frames = compiled_kernel(options.backend) if enc is not None else None
    if solve_frames is not None:
        R, p, conv, nit, cost, c0 = solve_frames(*kernel_arguments(problem, markers, q0, w, options))
        return Coordinates(root_position=p, rotations=R), {
            "converged": conv,
            "iterations": nit,
            "cost": cost,
            "initial_cost": c0,
        }
    return solve_numpy(problem, markers, q0, w, options)


def kernel_arguments(
    problem: Problem, markers: Array, q0: Coordinates, w: Array, options: GomOptions = GomOptions()
) -> tuple:
    """The arguments of a compiled ``solve_frames`` (C's or Numba's) for :func:`solve`'s: missing markers as weight 0.

    ``problem.kernel_model`` must not be None (every joint's axes constant).
    """
    assert problem.kernel_model is not None, "the compiled kernels need constant joint axes"
    par, jc, axes, naxes, col, anc, seg_of, local = problem.kernel_model
    present = finite_points(markers)
    wm = np.ascontiguousarray(np.where(present, w, 0.0), dtype=float)
    y = np.ascontiguousarray(np.where(present[..., None], markers, 0.0), dtype=float)
    return (
        y, wm, np.ascontiguousarray(q0.rotations, dtype=float), np.ascontiguousarray(q0.root_position, dtype=float),
        par, jc, axes, naxes, col, anc, seg_of, local, int(options.max_iter), float(options.xtol), float(options.gtol), NOISE_FACTOR * float(np.finfo(float).eps),
    )  # fmt: skip


def newton_step(A: Array, Hs: Array, g: Array) -> Array:
    """The step -(A + Hs)⁻¹ g (N, P) where A + Hs is positive definite, else -A⁻¹ g.

    ``A`` (N, P, P) is the Gauss–Newton matrix, damped or not, ``Hs`` the
    second-order part of the Hessian: the full Newton step where it is safe,
    Gauss–Newton elsewhere, as the kernel's Cholesky test decides.
    """
    An = A + Hs
    pd = np.linalg.eigvalsh(An)[:, 0] > 0.0
    return np.asarray(-np.linalg.solve(np.where(pd[:, None, None], An, A), g[..., None])[..., 0], dtype=np.float64)


def solve_numpy(
    problem: Problem,
    markers: Array,
    q0: Coordinates,
    w: Array,
    options: GomOptions = GomOptions(),
) -> tuple[Coordinates, dict[str, NDArray]]:
    """:func:`solve` in numpy, batched over frames (the fallback, and the kernel's check); same arguments and returns."""
    n = markers.shape[0]
    P = problem.n_params
    q = Coordinates(root_position=q0.root_position.copy(), rotations=q0.rotations.copy())
    initial_cost, noise = problem.objective_and_noise(q, markers, w)
    cost = initial_cost.copy()
    lam = np.full(n, 1e-3)
    converged = np.zeros(n, dtype=bool)
    iterations = np.zeros(n, dtype=np.int64)
    ok = np.isfinite(initial_cost) & np.all(np.isfinite(q.rotations), axis=(1, 2, 3))
    active = np.flatnonzero(ok)
    eye = np.eye(P)
    for _ in range(options.max_iter):
        if active.size == 0:
            break
        qa = q.take(active)
        H, g, c, Hs = problem.normal_equations(qa, markers[active], w[active], newton=True)
        diag = np.einsum("npp->np", H)
        damp = lam[active, None] * (diag + 1e-9 * diag.max(axis=1, keepdims=True) + 1e-15)
        delta = newton_step(H + damp[:, :, None] * eye, Hs, g)
        q_new = problem.retract(qa, delta)
        c_new, noise_new = problem.objective_and_noise(q_new, markers[active], w[active])
        # a step is accepted unless it raises the cost by more than its rounding
        # noise: the step comes from the gradient, which stays accurate where
        # the cost's last digits are noise, so the iteration goes on converging
        accept = c_new <= c + noise[active]
        iterations[active] += 1
        q.root_position[active[accept]] = q_new.root_position[accept]
        q.rotations[active[accept]] = q_new.rotations[accept]
        cost[active[accept]] = c_new[accept]
        noise[active[accept]] = noise_new[accept]
        lam[active] = np.where(accept, np.maximum(lam[active] / 100.0, 1e-12), np.minimum(lam[active] * 4.0, 1e12))
        step = np.max(np.abs(delta), axis=1)
        grad = np.max(np.abs(g), axis=1)
        done = (step < options.xtol) | (grad <= options.gtol * np.maximum(c, 1e-300)) | (c == 0.0)
        converged[active[done]] = True
        active = active[~done]
    return q, {"converged": converged, "iterations": iterations, "cost": cost, "initial_cost": initial_cost}
