"""OpenSim models, read and moved without OpenSim.

- :mod:`.functions`: the functions of a coordinate that drive a joint's axes (OpenSim's splines, lines, polynomials);
- :mod:`.model`: an OpenSim 4 ``.osim`` file's bodies, frames, joints, coordinates, markers and couplers
  (:func:`read_osim`);
- :mod:`.kinematics`: forward kinematics and the markers' Jacobian, batched over frames;
- :mod:`.ik`: OpenSim's inverse kinematics, solved to its optimum (:func:`solve_ik`);
- :mod:`.setup`: OpenSim's IK setup files (:func:`read_ik_setup`);
- :mod:`.pipeline`: a trial on the model, in memory and into files (``bonepose reconstruct --osim``).
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
