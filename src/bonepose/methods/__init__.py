"""Reconstruction methods, one per module, behind one registry (:mod:`bonepose.methods.registry`).

- :mod:`.registry`: the one table of methods and peers (names, labels, colours, policy);
- :mod:`.run`: :func:`reconstruct` and :func:`reconstruct_trials`, any method by name;
- :mod:`.base`: the :class:`Reconstruction` every method returns;
- :mod:`.checks`: whether the markers can place the segments; :mod:`.quality`: residuals, outliers, implausible fits;
- the methods: :mod:`.dm`, :mod:`.som`, :mod:`.ta` (TA and BA), :mod:`.gom` (a package), and GOM's variants
  :mod:`.smoother`, :mod:`.irls`, :mod:`.hinge`, :mod:`.selfcal`; :mod:`.batched` their batched callables;
- the kernels: :mod:`.native` (C), :mod:`.som_kernel` and :mod:`.gom.kernel` (Numba), :mod:`.jit`, :mod:`.warm`.
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
