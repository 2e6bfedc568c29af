"""The Conventional Gait Model (CGM1, Vicon's Plug-in Gait lower body).

- :mod:`.model`: the model frame by frame, as Plug-in Gait computes it: the subject's measurements, the calibration, the segments and angles;
- :mod:`.gom`: GOM over CGM1's segments and joint centres;
- :mod:`.pipeline`: a lab's trial through CGM1 (``bonepose reconstruct --model cgm1``).
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
