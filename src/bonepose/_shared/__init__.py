"""Private utilities of every layer: atomic writes (:mod:`.atomic`), the cache folder (:mod:`.cachedir`), lazy package faces (:mod:`.lazy`)."""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
