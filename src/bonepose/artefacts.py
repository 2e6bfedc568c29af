"""Skin-movement artefact, the paper's model.

Every coordinate of every marker gets ``A sin(ω t + φ)`` (Chèze et al. 1995),
with, for each marker coordinate independently,

- ``A ~ U(0, A_max[segment])``: 3 cm on the thigh, 1 cm on pelvis and shank;
- ``ω ~ U(0, ω_max)``: ``ω_max = 3 × 2π × gait frequency``;
- ``φ ~ U(0, 2π)``.

``t`` is the time from the first frame (heel strike), in s. The draws come
from a :class:`numpy.random.Generator`, in the order A, ω, φ, each an
(M, 3) array; :func:`trial_generators` gives every trial its own stream
spawned from one seed, so that any trial can be rebuilt alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .model import Model

Array = NDArray[np.float64]

__all__ = ["SinusoidArtefact", "trial_generators", "amplitude_limits", "sinusoid"]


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
        kind = s.name.split("_")[0]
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
