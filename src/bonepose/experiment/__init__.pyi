from __future__ import annotations

from bonepose.experiment.settings import ArtefactSettings as ArtefactSettings
from bonepose.experiment.settings import DataSettings as DataSettings
from bonepose.experiment.settings import SimulationSettings as SimulationSettings
from bonepose.experiment.settings import TruthSettings as TruthSettings
from bonepose.experiment.simulation import calibrate_experiment as calibrate_experiment
from bonepose.experiment.simulation import simulate_trials as simulate_trials
from bonepose.experiment.simulation import true_motion as true_motion
from bonepose.experiment.truth import Truth as Truth

__all__ = [
    "ArtefactSettings",
    "DataSettings",
    "SimulationSettings",
    "Truth",
    "TruthSettings",
    "calibrate_experiment",
    "simulate_trials",
    "true_motion",
]
