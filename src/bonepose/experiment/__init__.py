"""The paper's simulated experiment, in one room.

- :mod:`.settings`: its typed settings (what a config becomes at the workflow's boundary);
- :mod:`.truth`: the true motion from a real walk; :mod:`.artefacts`: the skin-movement artefact models;
- :mod:`.simulation`: the calibrated model, the true motion, the simulated trials, scored;
- :mod:`.metrics`: the paper's error measures; :mod:`.tables`: the per-trial records and ensemble tables; :mod:`.stats`: bootstrap CIs and paired tests.
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
