from __future__ import annotations

from . import beyond as beyond
from . import centres as centres
from . import cgm1 as cgm1
from . import fidelity as fidelity
from . import hip_rules as hip_rules
from . import peers as peers
from . import realdata as realdata
from . import seeds as seeds
from . import speed as speed

__all__ = ["beyond", "centres", "cgm1", "fidelity", "hip_rules", "peers", "realdata", "seeds", "speed"]
