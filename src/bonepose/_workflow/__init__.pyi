from __future__ import annotations

from . import codehash as codehash
from . import regression as regression
from . import scripting as scripting

__all__ = ["codehash", "regression", "scripting"]
