"""OpenSim models, read and moved without OpenSim.

- :mod:`.functions`: the functions of a coordinate that drive a joint's axes (OpenSim's splines, lines, polynomials);
- :mod:`.model`: an OpenSim 4 ``.osim`` file's bodies, frames, joints, coordinates, markers and couplers
  (:func:`read_osim`);
- :mod:`.kinematics`: forward kinematics, batched over frames (:func:`forward`, :func:`marker_positions`).
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
