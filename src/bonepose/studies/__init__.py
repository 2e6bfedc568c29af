"""The studies beyond the paper, one per module: :mod:`.beyond` (GOM's variants under three artefact models), :mod:`.seeds`
(the paper's numbers over many seeds), :mod:`.centres` (how a hip-centre error spreads), :mod:`.cgm1` (GOM on CGM1 against
Plug-in Gait), :mod:`.fidelity` (which reading of the paper's simulation reproduces it), :mod:`.peers` (the peers beside GOM),
:mod:`.realdata` (real trials beside OpenSim IK and Plug-in Gait), :mod:`.speed` (frames per second).
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
