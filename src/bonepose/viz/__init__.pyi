from __future__ import annotations

from . import kinematics as kinematics
from . import paper as paper
from . import recording as recording
from . import studies as studies
from . import style as style

__all__ = ["kinematics", "paper", "recording", "studies", "style"]
