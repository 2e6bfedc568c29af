from __future__ import annotations

from bonepose.gait.cycles import gait_cycles as gait_cycles
from bonepose.gait.events import GaitEvent as GaitEvent
from bonepose.gait.events import zeni_events as zeni_events
from bonepose.gait.kinematics import clinical_angles as clinical_angles
from bonepose.gait.progression import progression_direction as progression_direction
from bonepose.gait.trial import gait_markers as gait_markers
from bonepose.gait.trial import gait_outputs as gait_outputs

__all__ = [
    "GaitEvent",
    "clinical_angles",
    "gait_cycles",
    "gait_markers",
    "gait_outputs",
    "progression_direction",
    "zeni_events",
]
