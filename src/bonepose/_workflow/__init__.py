"""Private support of the workflow, the Makefile and the tests (not library API): thin entry points (:mod:`.scripting`),
the code hashes of the rerun triggers (:mod:`.codehash`), and the regression checks against the baselines (:mod:`.regression`).
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
