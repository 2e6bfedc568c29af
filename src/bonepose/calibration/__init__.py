"""Subject calibration: a model from a static trial.

- :mod:`.static`: the static trial's anatomical frames, joint centres and local marker coordinates (:func:`calibrate`);
- :mod:`.hip_centre`: the hip-centre regressions (Bell, Harrington, Hara) and a centre given by the user;
- :mod:`.functional`: functional joint centres and axes (SCoRE, SARA) from a moving trial.
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
