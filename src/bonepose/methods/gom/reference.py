"""The reference GOM solve: the same problem, one frame at a time, by :func:`scipy.optimize.least_squares`.

The unknowns are an increment about the SOM/TA start (translations in m,
rotation vectors in rad, applied as in :func:`~.solver.solve`), with the
explicit Jacobian (:meth:`~.problem.Problem.jacobian`, not the moments the
fast solver uses) and scipy's trust-region solver. It stops on the
gradient only: a test of the cost's decrease (``ftol``) would stop where
the cost's last digits are rounding, ~1e-8 rad short of the optimum. Slow;
it is what the tests hold the batched solver against.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ...model import Coordinates, Model
from ..base import Reconstruction
from .options import GomOptions
from .problem import Problem
from .start import start

Array = NDArray[np.float64]

__all__ = ["reconstruct_reference"]


def reconstruct_reference(model: Model, markers: Array, options: GomOptions = GomOptions()) -> Reconstruction:
    """GOM of (N, M, 3) markers (m) by ``least_squares``, frame by frame (see the module)."""
    from scipy.optimize import least_squares

    problem = Problem(model)
    q0, w, e = start(model, markers, options)
    P = problem.n_params
    n = markers.shape[0]
    q = Coordinates(root_position=q0.root_position.copy(), rotations=q0.rotations.copy())
    cost = np.empty(n)
    conv = np.zeros(n, dtype=bool)
    nit = np.zeros(n, dtype=np.int64)
    for k in range(n):
        qk = q0.take([k])
        mk = markers[k : k + 1]
        present = np.all(np.isfinite(mk[0]), axis=-1)
        sw = np.sqrt(w[k, present])

        def resid(d: Array, qk=qk, mk=mk, present=present, sw=sw) -> Array:
            qq = problem.retract(qk, d[None, :])
            x = model.markers(model.forward(qq))[0]
            return ((x[present] - mk[0, present]) * sw[:, None]).ravel()

        def jac(d: Array, qk=qk, present=present, sw=sw) -> Array:
            # increments compose on the left, so at d the Jacobian in d is the
            # one at the retracted point up to O(|d|): exact at the solution,
            # where the stopping test is made
            qq = problem.retract(qk, d[None, :])
            J = problem.jacobian(qq)[0]
            return (J[present] * sw[:, None, None]).reshape(-1, P)

        sol = least_squares(resid, np.zeros(P), jac=jac, method="trf", x_scale=1.0, ftol=None, xtol=None, gtol=1e-14, max_nfev=200)
        qq = problem.retract(qk, sol.x[None, :])
        q.root_position[k] = qq.root_position[0]
        q.rotations[k] = qq.rotations[0]
        cost[k] = 2.0 * sol.cost
        conv[k] = sol.status > 0
        nit[k] = sol.nfev
    poses = model.forward(q)
    return Reconstruction(
        method="gom_reference",
        poses=poses,
        valid=np.all(np.isfinite(poses.p), axis=(1, 2)),
        converged=conv,
        iterations=nit,
        cost=cost,
        initial_cost=problem.objective(q0, markers, w),
        markers_used=np.all(np.isfinite(markers), axis=-1).sum(axis=1),
        extra={"som_residual": e, "weights": w},
    )
