from __future__ import annotations

from . import atomic as atomic
from . import cachedir as cachedir
from . import lazy as lazy

__all__ = ["atomic", "cachedir", "lazy"]
