"""Presentation: the figures, one module per consumer, and the Rerun recordings.

- :mod:`.style`: the shared style, colours from the registry, the deterministic writer;
- :mod:`.paper`: the paper's Figs 1–3; :mod:`.kinematics`: the gait lab's report; :mod:`.studies`: the studies' figures;
- :mod:`.recording`: a trial's every frame, for Rerun.
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
