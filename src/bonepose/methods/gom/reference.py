"""The reference GOM solve: the same problem, one frame at a time, by :func:`scipy.optimize.least_squares`.

The unknowns are an increment about the SOM/TA start (translations in m,
rotation vectors in rad, applied as in :func:`~.solver.solve`), with the
explicit Jacobian (:meth:`~.problem.Problem.jacobian`, not the moments the
fast solver uses) and scipy's trust-region solver. It stops on the
gradient only: a test of the cost's decrease (``ftol``) would stop where
the cost's last digits are rounding. Even so, its trust region can
collapse up to ~1e-7 rad short of the optimum (seed 424242, trial 0,
frame 19), so each frame is then polished by full Newton steps from its own
solution until the Newton distance |H⁻¹g| is below :data:`POLISH_TOL`; a
frame is ``converged`` when it gets there. The tests then compare optimum
with optimum, and the certificate |H⁻¹g| of each says which is nearer.
Slow; it is what the tests hold the batched solver against.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.base import Reconstruction
from bonepose.methods.gom.initial import start
from bonepose.methods.gom.options import GomOptions
from bonepose.methods.gom.problem import Problem
from bonepose.methods.gom.solver import newton_step
from bonepose.methods.gom.trials import result
from bonepose.model import Coordinates, Model
from bonepose.so3 import finite_points

Array = NDArray[np.float64]

__all__ = ["reconstruct_reference", "newton_polish", "POLISH_TOL"]

#: The Newton distance (m or rad) at which a polished reference frame counts as at the optimum.
POLISH_TOL = 1e-13


def newton_polish(
    problem: Problem, q: Coordinates, markers: Array, w: Array, steps: int = 20
) -> tuple[Coordinates, NDArray]:
    """Full Newton steps (Gauss-Newton where the full Hessian is not positive definite) from ``q``, every frame at once.

    Returns the polished coordinates and each frame's last Newton distance
    max |H⁻¹g| (N,). Meant for points already near the optimum (no damping).
    """
    dist = np.full(q.n_frames, np.inf)
    for _ in range(steps):
        H, g, _, Hs = problem.normal_equations(q, markers, w, newton=True)
        delta = newton_step(H, Hs, g)
        dist = np.max(np.abs(delta), axis=1)
        moving = dist >= POLISH_TOL
        if not moving.any():
            break
        q = problem.retract(q, np.where(moving[:, None], delta, 0.0))
    return q, dist


def reconstruct_reference(model: Model, markers: Array, options: GomOptions = GomOptions()) -> Reconstruction:
    """GOM of (N, M, 3) markers (m) by ``least_squares``, frame by frame (see the module)."""
    from scipy.optimize import least_squares  # scipy's submodule on first use: start-up does not pay for it

    problem = Problem(model)
    q0, w, e = start(model, markers, options)
    P = problem.n_params
    n = markers.shape[0]
    q = Coordinates(root_position=q0.root_position.copy(), rotations=q0.rotations.copy())
    nit = np.zeros(n, dtype=np.int64)
    for k in range(n):
        qk = q0.take([k])
        mk = markers[k : k + 1]
        present = finite_points(mk[0])
        sw = np.sqrt(w[k, present])

        def resid(
            d: Array, qk: Coordinates = qk, mk: Array = mk, present: NDArray[np.bool_] = present, sw: Array = sw
        ) -> Array:
            qq = problem.retract(qk, d[None, :])
            x = model.markers(model.forward(qq))[0]
            return ((x[present] - mk[0, present]) * sw[:, None]).ravel()

        def jac(d: Array, qk: Coordinates = qk, present: NDArray[np.bool_] = present, sw: Array = sw) -> Array:
            # increments compose on the left, so at d the Jacobian in d is the
            # one at the retracted point up to O(|d|): exact at the solution,
            # where the stopping test is made
            qq = problem.retract(qk, d[None, :])
            J = problem.jacobian(qq)[0]
            return (J[present] * sw[:, None, None]).reshape(-1, P)

        sol = cast(Any, least_squares)(  # scipy-stubs 1.16 take the name for its module
            resid, np.zeros(P), jac=jac, method="trf", x_scale=1.0, ftol=None, xtol=None, gtol=1e-14, max_nfev=200
        )
        qq = problem.retract(qk, sol.x[None, :])
        q.root_position[k] = qq.root_position[0]
        q.rotations[k] = qq.rotations[0]
        nit[k] = sol.nfev
    q, dist = newton_polish(problem, q, markers, w)
    info = {
        "converged": dist < POLISH_TOL * 10,
        "iterations": nit,
        "cost": problem.objective(q, markers, w),
        "initial_cost": problem.objective(q0, markers, w),
    }
    return result(model, q, info, markers, w, e, method="gom_reference")
