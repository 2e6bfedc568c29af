"""Typed settings of the simulated experiment: what a config becomes at the workflow's boundary.

The workflow turns each block of its config into one of these
(``TruthSettings(**config["truth"])`` and so on; the config keys are the
field names, and the schema fills its defaults first), so the library never
reads a config mapping. Each checks its own values, so a library user who
builds one by hand gets the same errors as the workflow's schema gives.
GOM's options are :class:`bonepose.methods.gom.GomOptions`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, get_args

from bonepose.exceptions import InputError
from bonepose.io.trial import MarkerTrial
from bonepose.model import Side, sides_of

__all__ = [
    "ArtefactModel",
    "ARTEFACT_MODELS",
    "DataSettings",
    "TruthSettings",
    "ArtefactSettings",
    "SimulationSettings",
]

ArtefactModel = Literal["sinusoid", "joint_driven", "rigid_cluster"]
ARTEFACT_MODELS: tuple[str, ...] = get_args(ArtefactModel)


@dataclass(frozen=True)
class DataSettings:
    """The experiment's real inputs.

    Attributes
    ----------
    static, walk : Path
        The static (calibration) and walking trials.
    marker_map : Path
        The marker map (YAML).
    side : {"right", "left", "both"}
        The modelled legs (the paper: right).
    walk_rate_hz : float, optional
        The walking trial's expected sampling rate, checked against the file.
    """

    static: Path
    walk: Path
    marker_map: Path
    side: Side
    walk_rate_hz: float | None = None

    def __post_init__(self) -> None:
        for k in ("static", "walk", "marker_map"):
            object.__setattr__(self, k, Path(getattr(self, k)))
        sides_of(self.side)

    @property
    def sides(self) -> tuple[str, ...]:
        return sides_of(self.side)

    def under(self, root: Path | None) -> DataSettings:
        """The same settings with relative paths taken from ``root``."""
        if root is None:
            return self
        fix = lambda p: p if p.is_absolute() else Path(root) / p  # noqa: E731
        return DataSettings(fix(self.static), fix(self.walk), fix(self.marker_map), self.side, self.walk_rate_hz)


@dataclass(frozen=True)
class TruthSettings:
    """How the true motion is made from the walking trial (see :func:`bonepose.experiment.truth.experimental_motion`).

    Attributes
    ----------
    cycle_start_s, cycle_end_s : float
        One gait cycle of the walking trial, s.
    cutoff_hz : float
        The zero-lag Butterworth low-pass of the experimental kinematics.
    frames : int
        Frames of the time-normalised cycle (the paper: 47).
    rate_hz : float
        Its sampling rate (the paper: 50 Hz).
    filter_order : int
        The Butterworth filter's order.
    """

    cycle_start_s: float
    cycle_end_s: float
    cutoff_hz: float
    frames: int
    rate_hz: float
    filter_order: int

    def __post_init__(self) -> None:
        if not self.cycle_end_s > self.cycle_start_s >= 0:
            raise InputError(
                None,
                "truth: cycle_start_s, cycle_end_s",
                f"are {self.cycle_start_s} and {self.cycle_end_s} s; expected 0 <= cycle_start_s < cycle_end_s",
            )
        if self.frames < 4 or self.rate_hz <= 0 or self.cutoff_hz <= 0 or self.filter_order < 1:
            raise InputError(
                None, "truth", "out of range: expected frames >= 4, rate_hz > 0, cutoff_hz > 0, filter_order >= 1"
            )

    def check_against(self, walk: MarkerTrial) -> None:
        """Refuse, by name, a cycle outside ``walk`` (its times, s)."""
        if self.cycle_start_s < walk.time_s[0] - 1e-9 or self.cycle_end_s > walk.time_s[-1] + 1e-9:
            raise InputError(
                walk.source,
                "cycle",
                f"{self.cycle_start_s}–{self.cycle_end_s} s is outside the trial ({walk.time_s[0]:.3f}–{walk.time_s[-1]:.3f} s)",
            )


@dataclass(frozen=True)
class ArtefactSettings:
    """The skin-movement artefact of the simulated trials (see :mod:`bonepose.experiment.artefacts`).

    Attributes
    ----------
    model : {"sinusoid", "joint_driven", "rigid_cluster"}
        The paper's A sin(ωt + φ), or one of the two models beyond it.
    amplitude_max_m : mapping
        A ~ U(0, limit) per segment kind (``pelvis``, ``thigh``, ``shank``)
        or full segment name, m.
    frequency_max_gait_multiple : float
        ω ~ U(0, k · 2π · gait frequency).
    phase_max_rad : float
        φ ~ U(0, phase_max_rad).
    rigid_fraction : float
        ``rigid_cluster`` only: the share of the amplitude budget that moves
        each cluster rigidly.
    """

    model: ArtefactModel
    amplitude_max_m: Mapping[str, float]
    frequency_max_gait_multiple: float
    phase_max_rad: float
    rigid_fraction: float

    def __post_init__(self) -> None:
        if self.model not in ARTEFACT_MODELS:
            raise ValueError(f"unknown artefact model {self.model!r}; expected one of {', '.join(ARTEFACT_MODELS)}")
        object.__setattr__(self, "amplitude_max_m", {str(k): float(v) for k, v in dict(self.amplitude_max_m).items()})
        if not 0.0 <= self.rigid_fraction <= 1.0:
            raise ValueError(f"rigid_fraction must lie in [0, 1], got {self.rigid_fraction}")

    def scaled(self, scale: float) -> ArtefactSettings:
        """The same artefact with every amplitude limit times ``scale``."""
        return ArtefactSettings(
            self.model,
            {k: v * scale for k, v in self.amplitude_max_m.items()},
            self.frequency_max_gait_multiple,
            self.phase_max_rad,
            self.rigid_fraction,
        )

    def with_model(self, model: ArtefactModel, rigid_fraction: float | None = None) -> ArtefactSettings:
        """The same limits under another artefact model."""
        rf = self.rigid_fraction if rigid_fraction is None else rigid_fraction
        return ArtefactSettings(model, self.amplitude_max_m, self.frequency_max_gait_multiple, self.phase_max_rad, rf)


@dataclass(frozen=True)
class SimulationSettings:
    """The draw of simulated trials: trial k uses ``SeedSequence(seed).spawn(trials)[k]``."""

    seed: int
    trials: int
    artefact: ArtefactSettings = field(repr=True)

    def __post_init__(self) -> None:
        if self.seed < 0 or self.trials < 1:
            raise ValueError(f"seed must be >= 0 and trials >= 1, got {self.seed} and {self.trials}")
