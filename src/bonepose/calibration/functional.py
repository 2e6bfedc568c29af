"""Functional joint centres and axes: SCoRE (Ehrig et al. 2006) and SARA (Ehrig et al. 2007).

Both take the poses of a parent and a child segment over a movement, each
segment's frame fixed to its own marker cluster (here: each cluster's rigid
fit, SOM's poses), and find where the two are joined.

**SCoRE**, the symmetrical centre of rotation estimation: the point with
coordinates ``c_p`` in the parent and ``c_c`` in the child that moves least
between them, the linear least-squares solution of

    R_p(t) c_p + t_p(t) = R_c(t) c_c + t_c(t)   for every frame t,

6 unknowns and 3 equations per frame. Its residual (the RMS over frames of
the mismatch, m) says how well one point explains the motion. Its
confidence is given three ways: the condition number of the stacked system
(large when the motion does not span two planes); a bootstrap over frames
(``n_boot`` resamples; frames of a movement are correlated, so its SD is a
lower bound on the true spread); and the **sensitivity** ``residual ·
√N / σ_min``, how far a mismatch as large as the residual, if it were
systematic (as skin artefact is), could move the centre along the
least-determined direction. A centre is called determined when the
sensitivity is at most :data:`MAX_SENSITIVITY_M` (2 cm), the condition at
most :data:`MAX_CONDITION` and the bootstrap SD at most
:data:`MAX_BOOT_SD_M`. (On subject01's walk, mostly hip flexion, the
bootstrap SD is under 6 mm while the centre lies 9 cm lateral of any
regression's; the sensitivity, 12–22 cm, is what tells.)

**SARA**, the symmetrical axis of rotation approach: the same system, whose
least singular vector is, for a hinge-like motion, the direction along which
the centre is not determined: the axis, in the parent's (its first three
entries) and the child's frame (its last three). The point on the axis is
the minimum-norm solution; :func:`sara` returns the point of the axis
nearest a given one (the epicondyle midpoint, for the knee).

:func:`bonepose.lab.calibrate.calibrate_functional` builds a model whose hip centres (SCoRE) and,
optionally, knee axes and centres (SARA) come from a movement trial.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError
from bonepose.model import Model, Poses, Segment

Array = NDArray[np.float64]

__all__ = [
    "CentreFit",
    "AxisFit",
    "score",
    "sara",
    "FunctionalResult",
    "functional_centres",
    "MAX_CONDITION",
    "MAX_BOOT_SD_M",
    "MAX_SENSITIVITY_M",
    "MIN_FRAMES",
    "MIN_AXIS_RATIO",
]

#: Above this condition number of SCoRE's system the centre is not determined by the motion.
MAX_CONDITION = 1e3
#: Above this bootstrap SD (m, largest over the axes) the centre is not determined well enough.
MAX_BOOT_SD_M = 0.01
#: Above this sensitivity (m, see the module) the centre is not determined by the motion.
MAX_SENSITIVITY_M = 0.02
#: The fewest frames with both segments' poses that a fit is made from.
MIN_FRAMES = 20
#: A SARA axis is determined when the system's second-least singular value is at least this many times its least:
#: the motion is hinge-like enough that one direction alone is undetermined. subject01's walk gives 4.6 at both
#: knees, and 1.9 and 1.2 at the ankles, whose left axis then lies 48 deg from the malleoli's.
MIN_AXIS_RATIO = 3.0


@dataclass(frozen=True)
class CentreFit:
    """A SCoRE fit: the centre in the parent's (``parent_m``) and the child's frame (``child_m``), (3,) m each.

    ``residual_m``: RMS over frames of the mismatch. ``condition``: of the
    stacked system. ``boot_sd_m``: (3,) bootstrap SD of ``parent_m`` per
    axis. ``sensitivity_m``: see the module. ``frames``: frames used.
    """

    parent_m: Array
    child_m: Array
    residual_m: float
    condition: float
    boot_sd_m: Array
    sensitivity_m: float
    frames: int

    @property
    def determined(self) -> bool:
        return bool(
            self.sensitivity_m <= MAX_SENSITIVITY_M
            and self.condition <= MAX_CONDITION
            and float(np.max(self.boot_sd_m)) <= MAX_BOOT_SD_M
        )


@dataclass(frozen=True)
class AxisFit:
    """A SARA fit: a unit axis in the parent's (``parent_axis``) and the child's frame, and a point on it in each (m)."""

    parent_axis: Array
    child_axis: Array
    parent_m: Array
    child_m: Array
    residual_m: float
    axis_ratio: float  # second-least over least singular value: large for a hinge-like motion
    frames: int

    @property
    def determined(self) -> bool:
        return bool(self.axis_ratio >= MIN_AXIS_RATIO)


def _system(R_p: Array, t_p: Array, R_c: Array, t_c: Array) -> tuple[Array, Array, NDArray[np.bool_]]:
    """Per-frame blocks A_t = [R_p, −R_c] (N, 3, 6) and b_t = t_c − t_p (N, 3), and the frames where both are known."""
    ok = (
        np.all(np.isfinite(R_p), axis=(1, 2))
        & np.all(np.isfinite(R_c), axis=(1, 2))
        & np.all(np.isfinite(t_p), axis=1)
        & np.all(np.isfinite(t_c), axis=1)
    )
    A = np.concatenate([R_p[ok], -R_c[ok]], axis=2)
    b = t_c[ok] - t_p[ok]
    return A, b, ok


def score(
    R_p: Array,
    t_p: Array,
    R_c: Array,
    t_c: Array,
    *,
    n_boot: int = 200,
    seed: int = 0,
    source: str = "trial",
    where: str = "joint",
) -> CentreFit:
    """SCoRE on poses (N, 3, 3) and origins (N, 3) m of a parent and a child segment (see the module)."""
    A, b, ok = _system(R_p, t_p, R_c, t_c)
    n = A.shape[0]
    if n < MIN_FRAMES:
        raise InputError(
            source,
            where,
            f"a functional centre needs at least {MIN_FRAMES} frames with both segments' markers; {n} have them",
        )
    M = np.einsum("nki,nkj->nij", A, A)  # (N, 6, 6): A_tᵀ A_t
    v = np.einsum("nki,nk->ni", A, b)  # (N, 6): A_tᵀ b_t
    MtM, Mtb = M.sum(axis=0), v.sum(axis=0)
    x = np.linalg.solve(MtM, Mtb) if np.linalg.cond(MtM) < 1e15 else np.linalg.lstsq(MtM, Mtb, rcond=None)[0]
    r = np.einsum("nki,i->nk", A, x) - b
    residual = float(np.sqrt(np.mean(np.sum(r * r, axis=1))))
    s = np.linalg.svd(A.reshape(-1, 6), compute_uv=False)
    condition = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    rng = np.random.default_rng(seed)
    counts = rng.multinomial(n, np.full(n, 1.0 / n), size=n_boot).astype(float)  # (B, N)
    MB = (counts @ M.reshape(n, 36)).reshape(n_boot, 6, 6)
    vB = counts @ v
    with np.errstate(all="ignore"):
        xB = np.linalg.solve(MB + 1e-12 * np.eye(6), vB[..., None])[..., 0]
    boot_sd = np.std(xB[:, :3], axis=0, ddof=1)
    sensitivity = float(residual * np.sqrt(n) / s[-1]) if s[-1] > 0 else float("inf")
    return CentreFit(
        parent_m=x[:3],
        child_m=x[3:],
        residual_m=residual,
        condition=condition,
        boot_sd_m=boot_sd,
        sensitivity_m=sensitivity,
        frames=n,
    )


def sara(
    R_p: Array,
    t_p: Array,
    R_c: Array,
    t_c: Array,
    near_parent_m: Array | None = None,
    *,
    source: str = "trial",
    where: str = "joint",
) -> AxisFit:
    """SARA on parent and child poses: the axis, and its point nearest ``near_parent_m`` (parent frame, m) if given."""
    A, b, _ = _system(R_p, t_p, R_c, t_c)
    n = A.shape[0]
    if n < MIN_FRAMES:
        raise InputError(
            source,
            where,
            f"a functional axis needs at least {MIN_FRAMES} frames with both segments' markers; {n} have them",
        )
    U, s, Vt = np.linalg.svd(A.reshape(-1, 6), full_matrices=False)
    axis6 = Vt[-1]
    # the minimum-norm solution with the least singular direction left out
    x = Vt[:-1].T @ ((U[:, :-1].T @ b.reshape(-1)) / s[:-1])
    pa, ca = axis6[:3] / np.linalg.norm(axis6[:3]), axis6[3:] / np.linalg.norm(axis6[3:])
    if near_parent_m is not None:  # slide along the axis (both frames together) to the point nearest the one given
        lam = float(np.dot(np.asarray(near_parent_m) - x[:3], axis6[:3]) / np.dot(axis6[:3], axis6[:3]))
        x = x + lam * axis6
    r = np.einsum("nki,i->nk", A, x) - b
    residual = float(np.sqrt(np.mean(np.sum(r * r, axis=1))))
    ratio = float(s[-2] / s[-1]) if s[-1] > 0 else float("inf")
    return AxisFit(
        parent_axis=pa, child_axis=ca, parent_m=x[:3], child_m=x[3:], residual_m=residual, axis_ratio=ratio, frames=n
    )


@dataclass
class FunctionalResult:
    """What :func:`functional_centres` found, per side: the hip fits and the knee fits (absent when not asked)."""

    hips: dict[str, CentreFit] = field(default_factory=dict)
    knees: dict[str, AxisFit] = field(default_factory=dict)
    ankles: dict[str, AxisFit] = field(default_factory=dict)
    #: (joint kind, side) -> why no fit was tried: a segment without a rigid fit of its own (fewer than three markers)
    unfit: dict[tuple[str, str], str] = field(default_factory=dict)

    def summary(self) -> dict:
        """JSON-ready numbers for summary.json (m)."""
        out: dict = {}
        for side, f in self.hips.items():
            out.setdefault(side, {})["hip"] = {
                "centre_pelvis_m": [float(x) for x in f.parent_m],
                "residual_m": f.residual_m,
                "condition": f.condition,
                "bootstrap_sd_m": [float(x) for x in f.boot_sd_m],
                "sensitivity_m": f.sensitivity_m,
                "frames": f.frames,
                "determined": f.determined,
            }
        for joint, parent, fits in (("knee", "thigh", self.knees), ("ankle", "shank", self.ankles)):
            for side, k in fits.items():
                out.setdefault(side, {})[joint] = {
                    f"axis_{parent}": [float(x) for x in k.parent_axis],
                    f"centre_{parent}_m": [float(x) for x in k.parent_m],
                    "residual_m": k.residual_m,
                    "axis_ratio": k.axis_ratio,
                    "frames": k.frames,
                    "determined": k.determined,
                }
        return out


def functional_centres(
    model: Model, poses: Poses, *, hips: bool = True, knees: bool = False, ankles: bool = False, source: str = "trial"
) -> FunctionalResult:
    """With ``hips`` SCoRE for each hip (pelvis → thigh), with ``knees`` SARA for each knee (thigh → shank) and with
    ``ankles`` for each ankle (shank → foot, where the model has feet), from per-segment poses.

    ``poses`` are each segment's own rigid fit (SOM), in ``model``'s
    frames; a fit's centre is then in the parent's anatomical frame of
    ``model``, the point of the axis nearest the model's own centre.
    """
    out = FunctionalResult()

    def fitted(seg: Segment, kind: str) -> bool:
        """Both segments have a rigid fit of their own; else say why in ``out.unfit``."""
        parent = model.segment(cast(str, seg.parent))  # a joint's child: never the root
        few = [f"{x.name} has {len(x.markers)}" for x in (parent, seg) if len(x.markers) < 3]
        if few:
            out.unfit[(kind, seg.side)] = (
                f"a functional fit needs each segment's own rigid fit, three cluster markers on both; {' and '.join(few)}"
            )
        return not few

    for seg in model.segments:
        if not hips or seg.kind != "thigh" or seg.parent is None or not fitted(seg, "hip"):
            continue
        ip, ic = poses.index(seg.parent), poses.index(seg.name)
        out.hips[seg.side] = score(
            poses.R[:, ip],
            poses.p[:, ip],
            poses.R[:, ic],
            poses.p[:, ic],
            source=source,
            where=f"{seg.joint_name} (functional)",
        )
    for wanted, kind, fits in ((knees, "shank", out.knees), (ankles, "foot", out.ankles)):
        if not wanted:
            continue
        for seg in model.segments:
            if seg.kind != kind or seg.parent is None or not fitted(seg, "knee" if kind == "shank" else "ankle"):
                continue
            ip, ic = poses.index(seg.parent), poses.index(seg.name)
            fits[seg.side] = sara(
                poses.R[:, ip],
                poses.p[:, ip],
                poses.R[:, ic],
                poses.p[:, ic],
                near_parent_m=seg.joint_centre,
                source=source,
                where=f"{seg.joint_name} (functional)",
            )
    return out
