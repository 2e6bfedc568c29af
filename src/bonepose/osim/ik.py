"""OpenSim's inverse kinematics on an OpenSim model (:mod:`.model`), solved to its optimum, batched over frames.

The objective is OpenSim's (its ``InverseKinematicsSolver`` on Simbody's assembler), frame by frame:

    F(q) = ½ Σᵢ wᵢ |xᵢ(q) − x̂ᵢ|² / Σᵢ wᵢ  +  ½ Σⱼ Wⱼ (qⱼ − q̂ⱼ)²

over the markers ``i`` the frame observes (a missing marker drops out of both sums) and the coordinate tasks ``j``;
locked coordinates stay at their default values, clamped ones within their ranges, and each coupler's dependent
coordinate follows its independent one exactly (OpenSim's constraint weight of infinity). A marker of the model and
the trial that the task set does not name takes weight 1 (OpenSim's default weight); one it names with weight 0 or
``apply`` false is not used.

Where a C compiler or Numba is at hand it is minimised frame after frame, as OpenSim tracks a trial: each frame
starts from the two before, extrapolated (the first from the model's default pose, as OpenSim's first frame does),
and takes damped Newton steps with the chain's analytic first and second derivatives once a step has been short,
Gauss–Newton before (:mod:`.kernel` in Numba, :mod:`.native` in C: the same operations, the same bits); a frame that
went far from its start is solved again from the default pose and keeps the lower cost. Without either, a batched
damped Gauss–Newton in numpy with the markers' Jacobian (:func:`~bonepose.osim.kinematics.marker_jacobian`) solves
every frame at once from the default pose, then again from a neighbour's where two neighbours differ by more than
:data:`BRANCH_JUMP`. Both hold a coordinate at a bound that the gradient pushes outward there, and stop at a step
below :data:`STEP_TOL`.
"""

from __future__ import annotations

import glob
import importlib.util
import logging
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError
from bonepose.io.trial import MarkerTrial
from bonepose.methods.gom.options import RESIDUAL_FLOOR_M2
from bonepose.osim import native
from bonepose.osim.flat import COST_NOISE, flatten
from bonepose.osim.kinematics import marker_jacobian, marker_positions, markers_below
from bonepose.osim.model import OsimModel
from bonepose.so3 import rigid_fit

__all__ = [
    "COMPILE_SECONDS",
    "DEFAULT_MARKER_WEIGHT",
    "IKResult",
    "IKTasks",
    "frames_in_range",
    "kernel_cached",
    "numba_available",
    "residual_weights",
    "solve_ik",
]

Array = NDArray[np.float64]

#: OpenSim's weight of a marker the task set does not name.
DEFAULT_MARKER_WEIGHT = 1.0
#: A step (rad or m) below which a frame has converged.
STEP_TOL = 1e-10
#: The damping each frame starts from (times the normal equations' diagonal), and its factor after a step that lowers
#: the cost.
MU0 = 1e-8
MU_DOWN = 0.1
#: The compiled kernel takes Newton steps (the residuals' curvature included) once a step has moved no coordinate by
#: more than this (rad, m); Gauss–Newton before.
NEWTON_STEP = 0.2
#: Frames whose solutions differ from their neighbour's by more than this (rad, or m) are solved again from it.
BRANCH_JUMP = 0.5


@dataclass(frozen=True)
class IKTasks:
    """What OpenSim's ``IKTaskSet`` asks: ``marker_weights`` {marker: weight} (a weight of 0 drops it) and
    ``coordinates`` {coordinate: (weight, value or None for its default)}."""

    marker_weights: dict[str, float] = field(default_factory=dict)
    coordinates: dict[str, tuple[float, float | None]] = field(default_factory=dict)


@dataclass(frozen=True)
class IKResult:
    """Per frame: ``q`` (N, n_coordinates) in the model's units (rad, m), ``cost`` OpenSim's F, ``marker_sq_m2`` the
    weighted squared marker error Σ wᵢ |xᵢ − x̂ᵢ|², ``marker_rms_m`` / ``marker_max_m`` over the markers used,
    ``markers_used``, ``iterations``, ``converged``, ``at_bound`` (N, n_coordinates) clamped coordinates held at a
    bound, and ``undetermined`` (N, n_coordinates) coordinates no observed marker moves in the frame (NaN in ``q``:
    never the start's value passed off as a solution)."""

    coordinate_names: list[str]
    markers: list[str]
    time_s: Array
    q: Array
    cost: Array
    marker_sq_m2: Array
    marker_rms_m: Array
    marker_max_m: Array
    markers_used: NDArray[np.int64]
    iterations: NDArray[np.int64]
    converged: NDArray[np.bool_]
    at_bound: NDArray[np.bool_]
    undetermined: NDArray[np.bool_]


@dataclass(frozen=True)
class _Problem:
    model: OsimModel
    x_obs: Array  # (N, M, 3) observed markers, NaN where missing
    w: Array  # (M,) marker weights
    free: NDArray[np.intp]  # indices of the free coordinates
    q_fixed: Array  # (nq,) every coordinate's value where it is not free
    task_idx: NDArray[np.intp]
    task_w: Array
    task_v: Array
    lo: Array
    hi: Array

    def expand(self, x: Array) -> Array:
        q = np.broadcast_to(self.q_fixed, (len(x), len(self.q_fixed))).copy()
        q[:, self.free] = x
        return self.model.couple(q)

    def dq_dx(self, q: Array) -> Array:
        """(N, nq, nf): each coordinate's derivative with respect to the free ones (couplers by the chain rule)."""
        n, nq, nf = len(q), len(self.q_fixed), len(self.free)
        D = np.zeros((n, nq, nf))
        D[:, self.free, np.arange(nf)] = 1.0
        for c in self.model.couplers:
            D[:, c.dependent] = c.scale * c.function.derivative(q[:, c.independent])[:, None] * D[:, c.independent]
        return D

    def residuals(self, q: Array, xm: Array, rows: NDArray[np.intp]) -> tuple[Array, Array, Array]:
        """At coordinates ``q`` (n, nq) whose model markers are ``xm`` (n, M, 3), at the frames ``rows``: (the
        residuals (n, R), the weighted squared marker error (n,), the per-marker distances (n, M), NaN where
        missing)."""
        obs = self.x_obs[rows]
        seen = np.isfinite(obs).all(axis=2) & (self.w > 0)
        sw = np.sqrt(np.where(seen, self.w, 0.0))
        d = np.where(seen[..., None], xm - np.nan_to_num(obs), 0.0)
        wsum = np.maximum((self.w * seen).sum(axis=1), 1e-300)
        rm = (sw[..., None] * d).reshape(len(q), -1)
        ct = np.sqrt(wsum[:, None] * self.task_w) * (q[:, self.task_idx] - self.task_v)
        sq = (sw**2 * (d**2).sum(axis=2)).sum(axis=1)
        dist = np.where(seen, np.linalg.norm(d, axis=2), np.nan)
        return np.concatenate([rm, ct], axis=1), sq, dist

    def evaluate(self, x: Array, rows: NDArray[np.intp], jacobian: bool) -> tuple[Array, Array | None, Array, Array]:
        """At the frames ``rows`` (x (n, nf)): (residuals (n, R), their Jacobian (n, R, nf) or None, the weighted
        squared marker error (n,), the per-marker distances (n, M), NaN where missing). Half the residuals' squared
        norm is F · Σw."""
        q = self.expand(x)
        if jacobian:
            xm, Jq = marker_jacobian(self.model, q)
        else:
            xm, Jq = marker_positions(self.model, q), np.empty(0)
        r, sq, dist = self.residuals(q, xm, rows)
        if not jacobian:
            return r, None, sq, dist
        obs = self.x_obs[rows]
        seen = np.isfinite(obs).all(axis=2) & (self.w > 0)
        sw = np.sqrt(np.where(seen, self.w, 0.0))
        wsum = np.maximum((self.w * seen).sum(axis=1), 1e-300)
        D = self.dq_dx(q)
        Jm = np.einsum("nmkq,nqf->nmkf", Jq * sw[..., None, None], D).reshape(len(x), -1, len(self.free))
        Jt = np.sqrt(wsum[:, None, None] * self.task_w[None, :, None]) * D[:, self.task_idx]
        return r, np.concatenate([Jm, Jt], axis=1), sq, dist


def _problem(model: OsimModel, trial: MarkerTrial, tasks: IKTasks) -> tuple[_Problem, list[str]]:
    names = model.marker_names
    used = [m for m in names if m in trial.labels and tasks.marker_weights.get(m, DEFAULT_MARKER_WEIGHT) > 0]
    if not used:
        raise InputError(
            trial.source, "markers", f"none of the model's markers ({', '.join(names[:8])} ...) is in the trial"
        )
    idx = [names.index(m) for m in used]
    sub = replace(model, markers=tuple(model.markers[k] for k in idx))
    coords = model.coordinate_names
    dependent = {c.dependent for c in model.couplers}
    free = np.array([k for k, c in enumerate(model.coordinates) if not c.locked and k not in dependent], dtype=np.intp)
    for name in tasks.coordinates:
        if name not in coords:
            raise InputError(None, f"coordinate task {name}", f"is not a coordinate of the model {model.source}")
    tnames = [n for n, (w, _) in tasks.coordinates.items() if w > 0]
    task_idx = np.array([coords.index(n) for n in tnames], dtype=np.intp)
    defaults = np.array([c.default for c in model.coordinates])
    task_v = np.array(
        [defaults[coords.index(n)] if v is None else v for n, (w, v) in tasks.coordinates.items() if w > 0]
    )
    lo = np.array([c.range[0] if c.clamped else -np.inf for c in model.coordinates])[free]
    hi = np.array([c.range[1] if c.clamped else np.inf for c in model.coordinates])[free]
    x_obs = trial.select(used)
    prob = _Problem(
        model=sub,
        x_obs=x_obs,
        w=np.array([tasks.marker_weights.get(m, DEFAULT_MARKER_WEIGHT) for m in used]),
        free=free,
        q_fixed=defaults,
        task_idx=task_idx,
        task_w=np.array([tasks.coordinates[n][0] for n in tnames]),
        task_v=task_v.reshape(-1),
        lo=lo,
        hi=hi,
    )
    return prob, used


def _lm(
    prob: _Problem, x0: Array, rows: NDArray[np.intp], max_iter: int
) -> tuple[Array, NDArray[np.int64], NDArray[np.bool_]]:
    """Levenberg–Marquardt from ``x0`` (n, nf) at the frames ``rows``, all at once; each frame's damping its own."""
    n, nf = x0.shape
    x = np.clip(x0, prob.lo, prob.hi)
    r, J, _, _ = prob.evaluate(x, rows, True)
    assert J is not None
    cost = 0.5 * np.einsum("nr,nr->n", r, r)
    mu = np.full(n, 1e-3)
    active = np.ones(n, dtype=bool)
    iters = np.zeros(n, dtype=np.int64)
    converged = np.zeros(n, dtype=bool)
    eye = np.eye(nf)
    for _ in range(max_iter):
        a = np.flatnonzero(active)
        if not len(a):
            break
        Ja, ra, xa = J[a], r[a], x[a]
        H = np.einsum("nri,nrj->nij", Ja, Ja)
        g = np.einsum("nri,nr->ni", Ja, ra)
        held = ((xa <= prob.lo) & (g > 0)) | ((xa >= prob.hi) & (g < 0))
        keep = ~held
        Hk = H * (keep[:, :, None] & keep[:, None, :]) + eye * held[:, :, None]
        gk = g * keep
        scale = np.maximum(np.einsum("nii->ni", H), 1e-12)
        A = Hk + mu[a, None, None] * eye * scale[:, :, None]
        step = -np.linalg.solve(A, gk[..., None])[..., 0]
        xn = np.clip(xa + step, prob.lo, prob.hi)
        rn, Jn, _, _ = prob.evaluate(xn, rows[a], True)
        assert Jn is not None
        cn = 0.5 * np.einsum("nr,nr->n", rn, rn)
        better = cn <= cost[a] * (1.0 + COST_NOISE)
        iters[a] += 1
        acc = a[better]
        x[acc], r[acc], J[acc], cost[acc] = xn[better], rn[better], Jn[better], cn[better]
        mu[acc] = np.maximum(mu[acc] / 3.0, 1e-12)
        mu[a[~better]] *= 4.0
        moved = np.abs(xn - xa).max(axis=1)
        done = (moved < STEP_TOL) | (mu[a] > 1e12)
        converged[a[done]] = moved[done] < STEP_TOL
        active[a[done]] = False
    return x, iters, converged


def solve_ik(
    model: OsimModel,
    trial: MarkerTrial,
    tasks: IKTasks | None = None,
    *,
    time_range: tuple[float, float] | None = None,
    frames: slice | NDArray[np.intp] | None = None,
    max_iter: int = 200,
    numpy: bool = False,
    backend: str | None = None,
) -> IKResult:
    """OpenSim's inverse kinematics of ``trial`` (in the model's axes and m) on ``model``, at its optimum (see the
    module). ``time_range`` (s): the frames nearest its ends and those between, as OpenSim takes them; or ``frames``
    (all by default). Compiled, each frame from the one before as OpenSim tracks: in C (:mod:`.native`) where a C
    compiler built it, else by Numba (:mod:`.kernel`); else (or with ``numpy``) batched in numpy. ``backend``
    ("c", "numba") asks for one."""
    tasks = IKTasks() if tasks is None else tasks
    if time_range is not None:
        frames = frames_in_range(trial.time_s, time_range)
    if frames is not None:
        trial = MarkerTrial(
            labels=trial.labels,
            positions=trial.positions[frames],
            rate_hz=trial.rate_hz,
            time_s=trial.time_s[frames],
            source=trial.source,
            meta=trial.meta,
        )
    prob, used = _problem(model, trial, tasks)
    n = trial.n_frames
    x0 = np.broadcast_to(model.default_coordinates()[prob.free], (n, len(prob.free))).copy()
    every = np.arange(n, dtype=np.intp)
    kind = "numpy" if numpy else backend or ("c" if native.available() else "numba" if numba_available() else "numpy")
    if kind != "numpy":
        x, xm, iters, conv = _track(prob, x0[0], max_iter, kind)
        q = prob.expand(x)
    else:
        x, iters, conv = _lm(prob, x0, every, max_iter)
        x, iters, conv = _neighbours(prob, x, iters, conv, max_iter)
        q = prob.expand(x)
        xm = marker_positions(prob.model, q)
    r, sq, dist = prob.residuals(q, xm, every)
    seen = np.isfinite(dist)
    wsum = np.maximum((prob.w * seen).sum(axis=1), 1e-300)
    at_bound = np.zeros(q.shape, dtype=bool)
    at_bound[:, prob.free] = (x <= prob.lo) | (x >= prob.hi)
    undetermined = _undetermined(prob, seen)
    q = np.where(undetermined, np.nan, q)
    with np.errstate(invalid="ignore"):
        rms = np.sqrt(np.nanmean(dist**2, axis=1))
        worst = np.nanmax(np.where(seen, dist, -np.inf), axis=1)
    return IKResult(
        coordinate_names=model.coordinate_names,
        markers=used,
        time_s=trial.time_s,
        q=q,
        cost=0.5 * np.einsum("nr,nr->n", r, r) / wsum,
        marker_sq_m2=sq,
        marker_rms_m=rms,
        marker_max_m=np.where(seen.any(axis=1), worst, np.nan),
        markers_used=seen.sum(axis=1),
        iterations=iters,
        converged=conv,
        at_bound=at_bound,
        undetermined=undetermined,
    )


def _undetermined(prob: _Problem, seen: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(N, nq): the free coordinates that no observed marker of the frame moves (no marker below their joint) and no
    coordinate task holds, and the couplers' dependents of such coordinates; their values would be the start's."""
    model = prob.model
    below = markers_below(model)
    out = np.zeros((seen.shape[0], len(model.coordinates)), dtype=bool)
    tasked = set(prob.task_idx.tolist())
    free = set(prob.free.tolist())
    for j in model.joints:
        ks = {a.coordinate for a in j.axes if a.coordinate is not None} & free - tasked
        if not ks:
            continue
        idx = below[j.name]
        none = ~seen[:, idx].any(axis=1) if idx else np.ones(seen.shape[0], dtype=bool)
        for k in ks:
            out[:, k] |= none
    for c in model.couplers:
        out[:, c.dependent] |= out[:, c.independent]
    return out


def _track(
    prob: _Problem, x0: Array, max_iter: int, kind: str
) -> tuple[Array, Array, NDArray[np.int64], NDArray[np.bool_]]:
    """The compiled kernel (``kind`` "c" or "numba") over the frames in turn, from ``x0`` (nf,)."""
    fm = flatten(prob.model)
    nf = len(prob.free)
    free_of = np.full(len(prob.q_fixed), -1, dtype=np.int64)
    free_of[prob.free] = np.arange(nf)
    if kind == "c":
        problem = {"free_": prob.free, "free_of": free_of, "task_k": prob.task_idx, "w": prob.w, "qfix": prob.q_fixed,
                   "lo": prob.lo, "hi": prob.hi, "task_w": prob.task_w, "task_v": prob.task_v}  # fmt: skip
        x, xm, it, cv = native.track(
            fm, problem, prob.x_obs, x0, max_iter=max_iter, step_tol=STEP_TOL, mu0=MU0, mu_down=MU_DOWN,
            newton_step=NEWTON_STEP, jump=BRANCH_JUMP, cost_noise=COST_NOISE,
        )  # fmt: skip
        return x, xm, it, cv.astype(bool)
    from bonepose.osim import (
        kernel,  # Numba's kernel, imported only where it runs: Numba's import costs a quarter second
    )

    if not kernel_cached():
        logging.getLogger(__name__).info(
            "compiling OpenSim IK's kernel (once, about %d s; later runs use the cache)", COMPILE_SECONDS
        )
    n = prob.x_obs.shape[0]
    out_x = np.empty((n, nf))
    out_xm = np.empty((n, len(prob.w), 3))
    out_iter = np.zeros(n, dtype=np.int64)
    out_conv = np.zeros(n, dtype=np.int64)
    f64 = np.ascontiguousarray
    run: Callable[..., None] = kernel.track  # Numba's dispatcher, typed for mypy as what it is: a call
    run(
        f64(prob.x_obs, dtype=np.float64), f64(prob.w, dtype=np.float64), f64(x0, dtype=np.float64),
        f64(prob.free, dtype=np.int64), free_of, f64(prob.q_fixed, dtype=np.float64),
        f64(prob.lo, dtype=np.float64), f64(prob.hi, dtype=np.float64),
        f64(prob.task_idx, dtype=np.int64), f64(prob.task_w, dtype=np.float64), f64(prob.task_v, dtype=np.float64),
        *(getattr(fm, k.name) for k in fields(fm)),
        max_iter, STEP_TOL, MU0, MU_DOWN, NEWTON_STEP, BRANCH_JUMP, COST_NOISE, out_x, out_xm, out_iter, out_conv,
    )  # fmt: skip
    return out_x, out_xm, out_iter, out_conv.astype(bool)


#: About how long the kernel's first compile takes on a 2-core machine (``python -m bonepose.osim.warm`` does it).
COMPILE_SECONDS = 8


def numba_available() -> bool:
    """Numba is installed and not turned off (``BONEPOSE_NUMBA=0``), found without importing it."""
    return os.environ.get("BONEPOSE_NUMBA", "1") != "0" and importlib.util.find_spec("numba") is not None


def kernel_cached() -> bool:
    """Whether Numba's kernel is in Numba's cache on disk (or compiled in this process)."""
    kernel = sys.modules.get("bonepose.osim.kernel")
    if kernel is not None and getattr(kernel.track, "signatures", None):
        return True
    root = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(os.path.dirname(__file__), "__pycache__")
    return bool(glob.glob(os.path.join(root, "**", "kernel.track-*.nbi"), recursive=True))


def residual_weights(model: OsimModel, trial: MarkerTrial, tasks: IKTasks) -> dict[str, float]:
    """GOM's weights on an OpenSim model (Lu & O'Connor's W_i = I/e_i): each body's markers weighted by the inverse
    of the body's rigid-fit residual (the sum of squared distances, m², of the model's marker positions on the body
    fitted to the trial's by a least-squares rigid transform), its mean over the frames that see three or more of
    them, floored at GOM's :data:`~bonepose.methods.gom.options.RESIDUAL_FLOOR_M2`, the largest 1; a body that no frame fits takes the
    smallest weight of the others. A marker the tasks drop (weight 0) stays dropped. {marker: weight}."""
    names = [m.name for m in model.markers if m.name in trial.labels]
    names = [n for n in names if tasks.marker_weights.get(n, DEFAULT_MARKER_WEIGHT) > 0]
    by_body: dict[str, list[int]] = {}
    for k, n in enumerate(names):
        by_body.setdefault(model.markers[model.marker_names.index(n)].body, []).append(k)
    obs = trial.select(names)
    e: dict[str, float] = {}
    for body, idx in by_body.items():
        if len(idx) < 3:
            continue
        local = np.stack([model.markers[model.marker_names.index(names[k])].location_m for k in idx])
        R, _, res = rigid_fit(local, obs[:, idx])
        res = res[np.isfinite(R).all(axis=(1, 2)) & np.isfinite(res)]
        if len(res):
            e[body] = float(res.mean())
    if not e:
        return {n: 1.0 for n in names}
    inv = {b: 1.0 / max(v, RESIDUAL_FLOOR_M2) for b, v in e.items()}
    low, top = min(inv.values()), max(inv.values())
    return {n: inv.get(model.markers[model.marker_names.index(n)].body, low) / top for n in names}


def frames_in_range(time_s: Array, time_range: tuple[float, float]) -> NDArray[np.intp]:
    """The frames from the one nearest ``time_range[0]`` to the one nearest ``time_range[1]`` (an open end: the trial's
    end), as OpenSim's IK tool takes a setup's time range."""
    t0, t1 = time_range
    i0 = 0 if not np.isfinite(t0) else int(np.argmin(np.abs(time_s - t0)))
    i1 = len(time_s) - 1 if not np.isfinite(t1) else int(np.argmin(np.abs(time_s - t1)))
    return np.arange(i0, i1 + 1, dtype=np.intp)


def _neighbours(
    prob: _Problem, x: Array, iters: NDArray[np.int64], conv: NDArray[np.bool_], max_iter: int
) -> tuple[Array, NDArray[np.int64], NDArray[np.bool_]]:
    """Frames far from their predecessor, solved again from it (forward, then backward), each keeping the lower cost."""
    for order in (range(1, len(x)), range(len(x) - 2, -1, -1)):
        for _ in range(3):
            prev = np.array([k - 1 if order.step == 1 else k + 1 for k in order], dtype=np.intp)
            here = np.array(list(order), dtype=np.intp)
            jump = np.abs(x[here] - x[prev]).max(axis=1) > BRANCH_JUMP
            if not jump.any():
                break
            k, p = here[jump], prev[jump]
            xr, ir, cr = _lm(prob, x[p], k, max_iter)
            old = 0.5 * (prob.evaluate(x[k], k, False)[0] ** 2).sum(axis=1)
            new = 0.5 * (prob.evaluate(xr, k, False)[0] ** 2).sum(axis=1)
            better = new < old - 1e-15 * np.maximum(old, 1.0)
            if not better.any():
                break
            x[k[better]], conv[k[better]] = xr[better], cr[better]
            iters[k[better]] += ir[better]
    return x, iters, conv
