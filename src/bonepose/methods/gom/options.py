"""GOM's settings and the constants of its acceptance and weighting rules."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

__all__ = ["GomOptions", "Weighting", "Backend", "WEIGHTINGS", "BACKENDS", "NOISE_FACTOR", "RESIDUAL_FLOOR_M2"]

#: GOM's weightings of the segments' data (``W_i = I / e_i``, :class:`GomOptions`).
Weighting = Literal["trial_mean", "per_frame", "equal"]
WEIGHTINGS: tuple[str, ...] = get_args(Weighting)

Backend = Literal["auto", "c", "numba", "numpy"]
BACKENDS: tuple[str, ...] = get_args(Backend)

#: Safety factor on the cost's estimated rounding error (see Problem.objective_and_noise).
NOISE_FACTOR = 8.0

#: Floor of the SOM residual (m²) used in the weights, so a noise-free
#: segment (e = 0) gets a large but finite weight.
RESIDUAL_FLOOR_M2 = 1e-12


@dataclass(frozen=True)
class GomOptions:
    """Solver settings.

    Attributes
    ----------
    weighting : {"trial_mean", "per_frame", "equal"}
        ``W_i = I / e_i`` with ``e_i`` the SOM residual of segment i averaged
        over the trial (the paper's "average degree of skin movement
        artefacts"), or taken frame by frame, or all weights 1.
    max_iter : int
        Iteration cap per frame; a frame that hits it is flagged as not
        converged.
    xtol : float
        Converged when the largest step component is below this (m or rad).
        Tight (1e-12), so the solution does not move with rounding: a change
        of summation order then moves the result tables by far less than
        their 1e-9 regression tolerance.
    gtol : float
        Converged when the largest gradient component, relative to the cost,
        is below this.
    backend : {"auto", "c", "numba", "numpy"}
        A compiled kernel (C, :mod:`bonepose.methods.native`; Numba,
        :mod:`.kernel`) or the pure-numpy iteration; ``auto`` takes C where
        it is built or buildable, else Numba where it is importable, else
        numpy. They run the same algorithm: C and Numba give the same bits,
        numpy agrees to rounding.
    """

    weighting: Weighting = "trial_mean"
    max_iter: int = 50
    xtol: float = 1e-12
    gtol: float = 1e-14
    backend: Backend = "auto"

    def __post_init__(self) -> None:
        if self.weighting not in WEIGHTINGS:
            raise ValueError(f"unknown GOM weighting {self.weighting!r}; expected one of {', '.join(WEIGHTINGS)}")
        if self.backend not in BACKENDS:
            raise ValueError(f"unknown GOM backend {self.backend!r}; expected one of {', '.join(BACKENDS)}")
