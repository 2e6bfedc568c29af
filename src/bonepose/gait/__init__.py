"""What a gait lab reads from a trial beyond the poses, one job per module.

- :mod:`.progression`: the direction of progression (travel, or facing on a treadmill), or a given one;
- :mod:`.kinematics`: the clinical angles (pelvis, hip, knee, ankle, foot progression);
- :mod:`.events`: heel strikes and toe offs from the markers (Zeni et al. 2008), from force plates
  (a GRF ``.mot`` or a C3D's platforms), and from a C3D's EVENT section; :mod:`.peaks` the peak finder they use;
- :mod:`.cycles`: the gait cycles, time-normalised, and the spatio-temporal parameters;
- :mod:`.trial`: all of it for one trial.
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
