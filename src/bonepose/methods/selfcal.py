"""``gom_sc``: self-calibrated GOM, the joint centres estimated from the trial with the poses.

GOM pivots every segment about joint centres fixed at calibration, so an
error in a centre (a regression's hip centre is typically 1–3 cm off)
enters every angle. ``gom_sc`` treats the centres as unknowns of the whole
trial (:class:`CentrePrior` says which):

- each hip centre, three coordinates in the pelvis frame (the default);
- optionally each knee centre, one coordinate along the knee's axis (the
  epicondylar or SARA axis the model was calibrated with), and each ankle
  centre along the malleolar axis where a foot hangs from it (without a
  foot no marker depends on the ankle centre).

Why the knee is not estimated by default: on subject01's walk it moved the
knee centres 3.5 and 5.8 cm along their axes, out of the knee. A knee
centre's position along the flexion axis is seen only through the knee's
ab/adduction and rotation, which under skin artefact are mostly the
artefact, so the data move it by what the artefact does.

The objective is the sum over the trial's frames of GOM's objective, Eq. (3)
with GOM's weights, in units of its noise, plus a Gaussian prior on each
centre centred on the calibration's own (the regression's) with the
regression's published SD: Harrington et al. (2007)'s leave-one-out errors
for the hips (:data:`~bonepose.calibration.hip_centre.HARRINGTON_SD_M`, whatever
rule placed them), and :data:`KNEE_SD_M` and :data:`ANKLE_SD_M` along the
knee and ankle axes, about the spread of palpating an epicondyle or a
malleolus (Della Croce et al. 1999, J Biomech 32:1365–1375)::

    F(θ) = Σ_frames min_ξ f(ξ; θ) / (s² τ) + Σ_k (θ_k / σ_k)²

with θ the centres' displacements from the calibration's (m). GOM's
weights are scaled to a largest of 1 per frame, so f has no noise unit of
its own: s² is the weighted residual variance per coordinate of the
segments' own rigid fits (SOM), which measure the clusters' deformation
whatever the joint centres, floored at the 1 mm marker noise of
:mod:`.irls`; and τ is the number of frames per independent one, the
residuals' autocorrelation summed up to its first non-positive lag (Geyer
1992). Skin artefact is smooth in time: counting every frame as
independent (τ = 1) let the walk's artefact move subject01's hip centres by
up to 5.6 cm (2.8 cm with τ). F is then a χ², and its curvature
gives the estimate's SD.

The solve is a variable projection. The frames' poses ξ are GOM's, solved
in one batch for the current centres; a centre's displacement moves every
marker below its joint linearly at fixed ξ (by ``R_parent v − R_child v'``,
the same lab displacement seen from either segment at the static pose), so
the reduced problem in θ has the exact gradient ``Σ J_θᵀ W r`` (the
envelope theorem) and the Gauss–Newton Hessian of the Schur complement
``Σ (J_θᵀWJ_θ − J_θᵀWJ_ξ (J_ξᵀWJ_ξ)⁻¹ J_ξᵀWJ_θ)``, accumulated frame by
frame from the explicit Jacobians. Each outer step is one warm-started GOM
solve; a step that does not lower F is halved. It stops when the largest
centre step is below :data:`STEP_TOL_M`; a trial still moving after
:data:`OUTER_ITERATIONS` steps has every frame flagged
(``extra["centres_settled"]``).

The anatomical frames are then rebuilt from the static trial with the
estimated centres (:func:`bonepose.calibration.static.recalibrate`) and the trial
is solved again by GOM on that model, which the result carries
(``Reconstruction.model``). Its joints are ball joints (a hinge's own axis
would have to move with its centre).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from bonepose.calibration.hip_centre import HARRINGTON_SD_M
from bonepose.calibration.static import recalibrate, static_frames
from bonepose.methods import gom
from bonepose.methods.base import Reconstruction
from bonepose.methods.irls import SCALE_FLOOR_M
from bonepose.model import BallJoint, Coordinates, Model, Poses, Segment
from bonepose.so3 import finite_points

Array = NDArray[np.float64]

__all__ = [
    "CentrePrior",
    "CentreUnknown",
    "SelfCalibration",
    "self_calibrate",
    "gom_sc_many",
    "unknowns",
    "shifted",
    "reduced",
    "KNEE_SD_M",
    "ANKLE_SD_M",
    "OUTER_ITERATIONS",
    "STEP_TOL_M",
]

#: Prior SD (m) of the knee centre along its axis: about the spread of palpating an epicondyle.
KNEE_SD_M = 0.01
#: Prior SD (m) of the ankle centre along the malleolar axis.
ANKLE_SD_M = 0.01
#: Most outer (centre) steps before a trial whose centres still move is flagged.
OUTER_ITERATIONS = 30
#: The outer solve stops when no centre coordinate moves by more than this (m).
STEP_TOL_M = 1e-6
#: Halvings of a step that does not lower the objective before the solve stops.
HALVINGS = 10


@dataclass(frozen=True)
class CentrePrior:
    """Which centres are unknowns (``joints``: of ``hip``, ``knee``, ``ankle``) and their prior SDs (m): per hip
    the pelvis frame's X, Y, Z; the knee and the ankle along their axes."""

    joints: tuple[str, ...] = ("hip",)
    hip_sd_m: tuple[float, float, float] = (
        float(HARRINGTON_SD_M[0]),
        float(HARRINGTON_SD_M[1]),
        float(HARRINGTON_SD_M[2]),
    )
    knee_sd_m: float = KNEE_SD_M
    ankle_sd_m: float = ANKLE_SD_M

    def to_dict(self) -> dict:
        return {
            "joints": list(self.joints),
            "hip_sd_m": list(self.hip_sd_m),
            "knee_sd_m": self.knee_sd_m,
            "ankle_sd_m": self.ankle_sd_m,
        }


@dataclass(frozen=True)
class CentreUnknown:
    """One centre's unknowns: ``k`` coordinates moving it by ``V_parent θ`` in the parent frame, ``V_child θ`` in the child's."""

    label: str
    parent: int
    child: int
    v_parent: Array  # (3, k)
    v_child: Array  # (3, k)
    v_lab: Array  # (3, k): the same displacement in the lab at the static pose
    sd_m: Array  # (k,)
    names: tuple[str, ...]


@dataclass
class SelfCalibration:
    """What ``gom_sc`` estimated for one trial.

    Attributes
    ----------
    names : tuple of str
        The unknowns: ``HJC_r.x`` (pelvis frame), ``KJC_r.axis`` (along the knee's axis) ...
    shift_m : (K,) array
        Their estimates, displacements from the calibration's centres (m).
    sd_m : (K,) array
        Their SDs from the objective's curvature (m).
    prior_sd_m : (K,) array
    centres_m : dict
        The estimated centres at the static pose in the lab, by label (m).
    iterations : int
        Outer steps taken.
    settled : bool
        The last step was below :data:`STEP_TOL_M`.
    objective, initial_objective : float
        F at the estimate and at the calibration's centres.
    """

    names: tuple[str, ...]
    shift_m: Array
    sd_m: Array
    prior_sd_m: Array
    centres_m: dict[str, Array]
    iterations: int
    settled: bool
    objective: float
    initial_objective: float
    prior: CentrePrior = field(default_factory=CentrePrior)

    def summary(self) -> dict:
        """A JSON-ready account of the estimate (mm)."""
        return {
            "method": "self-calibrated GOM (gom_sc)",
            "prior_sd_mm": {n: round(1e3 * float(s), 3) for n, s in zip(self.names, self.prior_sd_m, strict=True)},
            "shift_mm": {n: round(1e3 * float(s), 3) for n, s in zip(self.names, self.shift_m, strict=True)},
            "sd_mm": {n: round(1e3 * float(s), 3) for n, s in zip(self.names, self.sd_m, strict=True)},
            "iterations": self.iterations,
            "settled": self.settled,
            "objective": self.objective,
            "initial_objective": self.initial_objective,
        }


def unknowns(model: Model, prior: CentrePrior) -> list[CentreUnknown]:
    frames = static_frames(model)
    out = []
    for j in model.joint_list():
        if j.kind not in prior.joints:
            continue
        parent, child = model.segments[j.parent], model.segments[j.child]
        if not isinstance(child.joint, BallJoint):
            raise ValueError(f"gom_sc estimates centres of ball joints; {j.name} is a {child.joint.kind}")
        Rp, Rc = frames[parent.name].R, frames[child.name].R
        if j.kind == "hip":
            v_lab = Rp
            sd = np.asarray(prior.hip_sd_m, dtype=float)
            names = tuple(f"{j.centre_label}.{a}" for a in "xyz")
        else:
            axis = frames[parent.name].axis  # the thigh's knee axis, the shank's malleolar axis
            assert axis is not None
            v_lab = (axis / np.linalg.norm(axis))[:, None]
            sd = np.array([prior.knee_sd_m if j.kind == "knee" else prior.ankle_sd_m])
            names = (f"{j.centre_label}.axis",)
        out.append(CentreUnknown(j.centre_label, j.parent, j.child, Rp.T @ v_lab, Rc.T @ v_lab, v_lab, sd, names))
    return out


def shifted(model: Model, blocks: list[CentreUnknown], theta: Array) -> Model:
    """The model with each centre moved by its θ, every segment frame kept (a gauge: the fit of ball joints does not see it)."""
    jc = [s.joint_centre.copy() for s in model.segments]
    local = [s.marker_local.copy() for s in model.segments]
    delta = [np.zeros(3) for _ in model.segments]  # the child's origin moves by this in its own frame
    par = model.parent_index()
    k = 0
    for b in blocks:
        t = theta[k : k + b.v_parent.shape[1]]
        k += b.v_parent.shape[1]
        jc[b.child] = jc[b.child] + b.v_parent @ t
        delta[b.child] = delta[b.child] + b.v_child @ t
    for i in range(model.n_segments):
        local[i] = local[i] - delta[i]
        if par[i] >= 0:  # its centre in the parent's frame moves with the parent's origin
            jc[i] = jc[i] - delta[par[i]]
    segs = tuple(
        Segment(s.name, s.parent, s.joint, s.joint_name, jc[i], s.markers, local[i], s.side, s.kind)
        for i, s in enumerate(model.segments)
    )
    names = model.names
    points = {
        n: (seg, np.asarray(xyz, dtype=float) - delta[names.index(seg)]) for n, (seg, xyz) in model.points.items()
    }
    return Model(segments=segs, points=points, meta=model.meta)


def _residuals(
    model: Model, blocks: list[CentreUnknown], q: Coordinates, markers: Array, wm: Array, frames: NDArray
) -> tuple[gom.Problem, Coordinates, Array, Array, Array]:
    """At GOM's poses ``q`` over ``frames``: the problem, the frames' coordinates, J_θ (n, 3M, K), the weights (n, 3M) and the residuals (n, 3M)."""
    problem = gom.Problem(model)
    qf = q.take(frames)
    poses = model.forward(qf)
    x = model.markers(poses)
    y = markers[frames]
    present = finite_points(y)
    r = np.where(present[..., None], x - np.where(present[..., None], y, 0.0), 0.0)
    n, m, _ = x.shape
    K = sum(b.v_parent.shape[1] for b in blocks)
    Jt = np.zeros((n, m, 3, K))
    k = 0
    for b in blocks:
        d = b.v_parent.shape[1]
        D = poses.R[:, b.parent] @ b.v_parent - poses.R[:, b.child] @ b.v_child  # (n, 3, d)
        Jt[:, problem.subtrees[b.child], :, k : k + d] = D[:, None]
        k += d
    return problem, qf, Jt.reshape(n, 3 * m, K), np.repeat(wm[frames], 3, axis=1), r.reshape(n, 3 * m)


def _gradient(
    model: Model, blocks: list[CentreUnknown], q: Coordinates, markers: Array, wm: Array, frames: NDArray
) -> Array:
    """The reduced gradient Σ J_θᵀ W r (K,) over ``frames`` at GOM's poses ``q`` (half the objective's: the envelope theorem)."""
    _, _, Jt, w3, r = _residuals(model, blocks, q, markers, wm, frames)
    return np.einsum("nik,ni->k", Jt, w3 * r)


def reduced(
    model: Model, blocks: list[CentreUnknown], q: Coordinates, markers: Array, wm: Array, frames: NDArray
) -> tuple[Array, Array]:
    """The reduced gradient (K,) and the Gauss–Newton Hessian of the Schur complement (K, K), at GOM's poses ``q``."""
    problem, qf, Jt, w3, r = _residuals(model, blocks, q, markers, wm, frames)
    n = Jt.shape[0]
    Jq = problem.jacobian(qf).reshape(n, Jt.shape[1], problem.n_params)
    W = w3[:, :, None]
    A = Jq.transpose(0, 2, 1) @ (W * Jq)
    B = Jq.transpose(0, 2, 1) @ (W * Jt)
    C = Jt.transpose(0, 2, 1) @ (W * Jt)
    ridge = 1e-12 * np.maximum(np.trace(A, axis1=1, axis2=2) / A.shape[-1], 1e-300)
    X = np.linalg.solve(A + ridge[:, None, None] * np.eye(A.shape[-1]), B)
    H = (C - B.transpose(0, 2, 1) @ X).sum(axis=0)
    return np.einsum("nik,ni->k", Jt, w3 * r), 0.5 * (H + H.T)


def _correlation_time(r: Array, present: NDArray) -> float:
    """Frames per independent one, τ = 1 + 2 Σ ρ_k, the residuals' autocorrelation summed up to its first non-positive lag (Geyer 1992's initial positive sequence)."""
    n = r.shape[0]
    zero = np.sum(np.where(present[..., None], r * r, 0.0))
    if n < 3 or zero <= 0:
        return 1.0
    tau = 1.0
    for k in range(1, n - 1):
        both = present[k:] & present[:-k]
        rho = float(np.sum(np.where(both[..., None], r[k:] * r[:-k], 0.0))) / zero * n / (n - k)
        if rho <= 0:
            break
        tau += 2.0 * rho
    return min(tau, float(n))


def _data_scale(
    model: Model, markers: Array, wm: Array, frames: NDArray, options: gom.GomOptions, correlated: bool
) -> float:
    """1 / (s² τ), from the segments' own rigid fits (SOM), whose residuals are the clusters' deformation, whatever the joint centres.

    Only segments with three markers or more have a rigid fit of their own;
    the others add nothing to s² or τ.

    s² is the weighted residual variance per coordinate (at least the 1 mm
    noise floor of :mod:`.irls`, squared); τ the frames per independent one
    (:func:`_correlation_time`; 1 without ``correlated``, and where the
    residuals are below the floor, since they are then rounding errors).
    """
    som, _ = gom.som_fits(model, markers[frames], options)
    x = model.markers(som)
    y = markers[frames]
    fitted = np.array(
        [len(model.segments[i].markers) >= 3 for i in model.marker_segment]
    )  # a rigid fit needs three markers
    present = finite_points(y) & finite_points(x) & fitted
    r = np.where(present[..., None], (x - np.where(present[..., None], y, 0.0)) * np.sqrt(wm[frames])[..., None], 0.0)
    n_obs = 3 * int(present.sum())
    dof = 6 * sum(len(s.markers) >= 3 for s in model.segments) * len(frames)
    s2_fit = float(np.sum(r * r)) / max(n_obs - dof, 1)
    s2 = max(s2_fit, SCALE_FLOOR_M**2)
    # below the floor the residuals are not the clusters' deformation but rounding (noise-free markers), and their
    # correlation is that of rounding errors: it says nothing, and moved with every change of summation order
    tau = _correlation_time(r, present) if correlated and s2_fit > SCALE_FLOOR_M**2 else 1.0
    return 1.0 / (s2 * tau)


def self_calibrate(
    model: Model,
    markers: Array,
    options: gom.GomOptions = gom.GomOptions(),
    prior: CentrePrior = CentrePrior(),
    *,
    correlated: bool = True,
) -> tuple[Reconstruction, SelfCalibration]:
    """``gom_sc`` on one trial of (N, M, 3) markers (m, ``model.marker_labels`` order); see the module.

    Returns the GOM reconstruction on the recalibrated model (which it
    carries as ``.model``), and the estimate.
    """
    blocks = unknowns(model, prior)
    sd = np.concatenate([b.sd_m for b in blocks])
    lam = 1.0 / sd**2
    q0, w, e = gom.start(model, markers, options)
    wm = np.where(finite_points(markers), w, 0.0)
    q, info = gom.solve(gom.Problem(model), markers, q0, w, options)
    frames = np.flatnonzero(np.isfinite(info["cost"]))
    theta = np.zeros(sd.size)
    scale = _data_scale(model, markers, wm, frames, options, correlated)

    def objective(cost: Array, t: Array) -> float:
        return float(scale * np.sum(cost[frames]) + np.sum(lam * t * t))

    F = F0 = objective(info["cost"], theta)
    settled, iterations = False, 0
    current = model
    g, Hd = reduced(current, blocks, q, markers, wm, frames)
    H = scale * Hd + np.diag(lam)
    while iterations < OUTER_ITERATIONS:
        iterations += 1
        # the Schur complement changes little with the centres: it is built once, and again after a step
        # it could not take whole; the gradient, exact, is recomputed at every step
        step = -np.linalg.solve(H, scale * g + lam * theta)
        alpha, accepted = 1.0, False
        for _ in range(HALVINGS):
            cand = theta + alpha * step
            trial_model = shifted(model, blocks, cand)
            qc, ic = gom.solve(gom.Problem(trial_model), markers, q, w, options)
            Fc = objective(ic["cost"], cand)
            if Fc <= F * (1.0 + 1e-12):
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            settled = float(np.max(np.abs(step))) < 1e3 * STEP_TOL_M
            break
        moved = float(np.max(np.abs(cand - theta)))
        theta, q, F, current = cand, qc, Fc, trial_model
        if moved < STEP_TOL_M:
            settled = True
            break
        if alpha < 1.0:
            g, Hd = reduced(current, blocks, q, markers, wm, frames)
            H = scale * Hd + np.diag(lam)
        else:
            g = _gradient(current, blocks, q, markers, wm, frames)
    frames0 = static_frames(model)
    centres: dict[str, Array] = {}
    k = 0
    for b in blocks:
        d = b.v_parent.shape[1]
        centres[b.label] = frames0[model.segments[b.child].name].origin_m + b.v_lab @ theta[k : k + d]
        k += d
    final = recalibrate(model, centres)
    est = SelfCalibration(
        names=tuple(n for b in blocks for n in b.names),
        shift_m=theta,
        sd_m=np.sqrt(np.diag(np.linalg.inv(H))),
        prior_sd_m=sd,
        centres_m=centres,
        iterations=iterations,
        settled=settled,
        objective=F,
        initial_objective=F0,
        prior=prior,
    )
    final.meta["hip_joint_centre"] = (
        f"self-calibrated by gom_sc from {model.meta.get('hip_joint_centre', 'the calibration')}"
    )
    final.meta["self_calibration"] = est.summary()
    # GOM on the rebuilt model, started from the estimate's poses in the new frames (the same optimum: the frames are a gauge)
    frames1 = static_frames(final)
    last = current.forward(q)
    change = np.stack(
        [frames0[n].R.T @ frames1[n].R for n in model.names]
    )  # (S, 3, 3): old frame to new, fixed in each segment
    qs, info = gom.solve(
        gom.Problem(final),
        markers,
        final.coordinates(Poses(R=last.R @ change, p=last.p, segments=last.segments)),
        w,
        options,
    )
    rec = gom.result(final, qs, info, markers, w, e, method="gom_sc")
    rec.model = final
    rec.converged = rec.converged & settled
    rec.extra["centres_settled"] = np.full(markers.shape[0], settled)
    return rec, est


def gom_sc_many(model: Model, trials: list[Array], options: gom.GomOptions = gom.GomOptions()) -> list[Reconstruction]:
    """``gom_sc`` on each of several trials, [(N_k, M, 3) markers, ...]: each trial estimates its own centres."""
    return [self_calibrate(model, m, options)[0] for m in trials]
