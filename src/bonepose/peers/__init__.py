"""The peers (OpenSim IK, biorbd) on our model and trials: optional, behind the ``peers`` extra.

:mod:`.models` generates their model files from a bonepose model;
:mod:`.solvers` runs them and returns our :class:`Reconstruction`. Neither
package is imported until a peer is run.
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
