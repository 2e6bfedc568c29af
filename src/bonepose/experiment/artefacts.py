"""Skin-movement artefact models: the paper's sinusoid, and two more realistic ones.

Every coordinate of every marker gets ``A sin(ω t + φ)`` (Chèze et al. 1995),
with, for each marker coordinate independently,

- ``A ~ U(0, A_max[segment])``: 3 cm on the thigh, 1 cm on pelvis and shank;
- ``ω ~ U(0, ω_max)``: ``ω_max = 3 × 2π × gait frequency``;
- ``φ ~ U(0, 2π)``.

``t`` is the time from the first frame (heel strike), in s. Beyond the paper,
:func:`joint_driven` (displacement linear in the hip and knee angles, after
Bonci et al. 2014) and :func:`rigid_cluster` (a rigid motion of each cluster
that SOM cannot see, plus a deformation, after Camomilla et al. 2015) keep
the same amplitude budget per segment. The draws come
from a :class:`numpy.random.Generator`, in the order A, ω, φ, each an
(M, 3) array; :func:`trial_generators` gives every trial its own stream
spawned from one seed, so that any trial can be rebuilt alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from bonepose.model import Model
from bonepose.so3 import exp_so3

Array = NDArray[np.float64]

__all__ = [
    "SinusoidArtefact",
    "JointDrivenArtefact",
    "RigidClusterArtefact",
    "trial_generators",
    "amplitude_limits",
    "sinusoid",
    "joint_driven",
    "rigid_cluster",
    "MODELS",
]

#: The artefact models, by config name (``artefact.model``).
MODELS = ("sinusoid", "joint_driven", "rigid_cluster")


@dataclass(frozen=True)
class SinusoidArtefact:
    """One trial's artefact parameters, each (M, 3): A in m, ω in rad/s, φ in rad."""

    amplitude: Array
    omega: Array
    phase: Array

    def displacement(self, time_s: Array) -> Array:
        """(N, M, 3) displacements in m at times (N,) s."""
        t = np.asarray(time_s, dtype=float)[:, None, None]
        return self.amplitude * np.sin(self.omega * t + self.phase)

    def to_dict(self) -> dict:
        return {
            "amplitude_m": self.amplitude.tolist(),
            "omega_rad_s": self.omega.tolist(),
            "phase_rad": self.phase.tolist(),
        }


def trial_generators(seed: int, n_trials: int) -> list[np.random.Generator]:
    """One independent generator per trial, from ``SeedSequence(seed).spawn``."""
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(n_trials)]


def amplitude_limits(model: Model, limits_m: dict[str, float]) -> Array:
    """(M,) amplitude limit of each marker, in m, from limits per segment kind.

    ``limits_m`` maps a segment kind (``pelvis``, ``thigh``, ``shank``) or a
    full segment name (``thigh_r``) to a limit in m; the full name wins.
    """
    out = []
    for s in model.segments:
        kind = s.kind
        if s.name in limits_m:
            a = limits_m[s.name]
        elif kind in limits_m:
            a = limits_m[kind]
        else:
            raise KeyError(f"no artefact amplitude limit for segment {s.name!r} (kind {kind!r})")
        out += [float(a)] * len(s.markers)
    return np.asarray(out)


def sinusoid(
    rng: np.random.Generator,
    amplitude_max_m: Array,
    omega_max_rad_s: float,
    phase_max_rad: float = 2.0 * np.pi,
) -> SinusoidArtefact:
    """Draw one trial's artefact for markers with limits (M,) in m."""
    a_max = np.asarray(amplitude_max_m, dtype=float)
    m = a_max.shape[0]
    A = rng.uniform(0.0, 1.0, size=(m, 3)) * a_max[:, None]
    w = rng.uniform(0.0, omega_max_rad_s, size=(m, 3))
    phi = rng.uniform(0.0, phase_max_rad, size=(m, 3))
    return SinusoidArtefact(amplitude=A, omega=w, phase=phi)


@dataclass(frozen=True)
class JointDrivenArtefact:
    """Displacements linear in the joint angles (after Bonci et al. 2014).

    ``d(t) = A ⊙ (C θ̃(t)) / max_t |C θ̃(t)|`` per marker coordinate, with
    θ̃ the driving angles (rad) minus their mean over the trial, C (M, 3, J)
    coefficients ~ U(−1, 1) (zero for angles that do not drive a segment),
    and A (M, 3) ~ U(0, A_max) as in the sinusoid, so each coordinate's peak
    displacement is its A.
    """

    amplitude: Array
    coefficients: Array
    angles: Array  # (N, J) rad, centred

    def displacement(self, time_s: Array) -> Array:
        raw = np.einsum("mcj,nj->nmc", self.coefficients, self.angles)
        peak = np.max(np.abs(raw), axis=0)
        return self.amplitude * raw / np.where(peak > 0, peak, 1.0)

    def to_dict(self) -> dict:
        return {
            "model": "joint_driven",
            "amplitude_m": self.amplitude.tolist(),
            "coefficients": self.coefficients.tolist(),
        }


@dataclass(frozen=True)
class RigidClusterArtefact:
    """A rigid motion of each cluster on its bone plus a deformation (after Camomilla et al. 2015).

    Per segment, a rotation vector ρ(t) and a translation τ(t) (segment
    frame), each component ``a sin(ω t + φ)``, move the cluster rigidly
    about its centroid; then a per-marker sinusoid deforms it. The rigid
    part carries ``rigid_fraction`` of the amplitude budget A_max; SOM
    cannot see it, because the cluster keeps its shape.
    """

    R: Array  # (N, S, 3, 3) true segment rotations
    segment_of: NDArray[np.int64]
    local: Array  # (M, 3)
    centroid: Array  # (S, 3)
    rot: SinusoidArtefact  # (S, 3) rad
    trans: SinusoidArtefact  # (S, 3) m
    deform: SinusoidArtefact  # (M, 3) m

    def displacement(self, time_s: Array) -> Array:

        rho = self.rot.displacement(time_s)  # (N, S, 3)
        tau = self.trans.displacement(time_s)
        E = exp_so3(rho) - np.eye(3)  # (N, S, 3, 3)
        s = self.segment_of
        lever = self.local - self.centroid[s]
        local_d = np.einsum("nmij,mj->nmi", E[:, s], lever) + tau[:, s]
        return np.einsum("nmij,nmj->nmi", self.R[:, s], local_d) + self.deform.displacement(time_s)

    def to_dict(self) -> dict:
        return {
            "model": "rigid_cluster",
            "rotation_rad": self.rot.to_dict(),
            "translation_m": self.trans.to_dict(),
            "deformation_m": self.deform.to_dict(),
        }


#: Which joint angles drive each segment kind's markers in the joint-driven model.
DRIVERS = {"pelvis": ("hip",), "thigh": ("hip", "knee"), "shank": ("knee",)}


def joint_driven(
    rng: np.random.Generator, model: Model, amplitude_max_m: Array, angles: dict[str, Array]
) -> JointDrivenArtefact:
    """Draw a joint-driven artefact; ``angles`` maps joint names (``hip_r``) to (N, 3) rad."""
    names = sorted(angles)
    theta = np.concatenate([angles[j] for j in names], axis=1)
    theta = theta - theta.mean(axis=0)
    J = theta.shape[1]
    a_max = np.asarray(amplitude_max_m, dtype=float)
    m = a_max.shape[0]
    A = rng.uniform(0.0, 1.0, size=(m, 3)) * a_max[:, None]
    C = rng.uniform(-1.0, 1.0, size=(m, 3, J))
    mask = np.zeros((m, J))
    k = 0
    joints = model.joint_map()
    for s in model.segments:
        kind = s.kind
        for _ in s.markers:
            for jj, name in enumerate(names):
                same_side = s.side == "none" or joints[name].side == s.side
                if joints[name].kind in DRIVERS.get(kind, ()) and same_side:
                    mask[k, 3 * jj : 3 * jj + 3] = 1.0
            k += 1
    return JointDrivenArtefact(amplitude=A, coefficients=C * mask[:, None, :], angles=theta)


def rigid_cluster(
    rng: np.random.Generator,
    model: Model,
    poses_R: Array,
    amplitude_max_m: Array,
    omega_max_rad_s: float,
    rigid_fraction: float,
    phase_max_rad: float = 2.0 * np.pi,
) -> RigidClusterArtefact:
    """Draw a rigid-cluster-plus-deformation artefact (see :class:`RigidClusterArtefact`)."""
    a_max = np.asarray(amplitude_max_m, dtype=float)
    seg = model.marker_segment
    local = model.marker_local
    S = model.n_segments
    centroid = np.stack([local[seg == i].mean(axis=0) for i in range(S)])
    radius = np.array([np.sqrt(np.mean(np.sum((local[seg == i] - centroid[i]) ** 2, axis=1))) for i in range(S)])
    seg_max = np.array([a_max[seg == i].max() for i in range(S)])
    f = float(rigid_fraction)
    # the rigid part: translations up to f A_max, rotations moving a marker at the cluster radius up to f A_max
    trans = sinusoid(rng, f * seg_max, omega_max_rad_s, phase_max_rad)
    rot = sinusoid(rng, f * seg_max / np.maximum(radius, 1e-3), omega_max_rad_s, phase_max_rad)
    deform = sinusoid(rng, (1.0 - f) * a_max, omega_max_rad_s, phase_max_rad)
    return RigidClusterArtefact(
        R=poses_R, segment_of=seg, local=local, centroid=centroid, rot=rot, trans=trans, deform=deform
    )
