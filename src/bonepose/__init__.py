"""bonepose: bone poses from skin markers by global optimisation under joint constraints.

The main entry points, importable from the top level (loaded on first use,
so that ``import bonepose`` stays light; ``__init__.pyi`` lists them):

- :func:`calibrate` (:mod:`bonepose.calibration`): a model from a static trial and a marker map;
- :func:`reconstruct`, :func:`reconstruct_trials` (:mod:`bonepose.methods`): any registered method;
- :class:`GomOptions` (:mod:`bonepose.methods.gom`): GOM's settings;
- :func:`joint_angles` (:mod:`bonepose.angles`): Grood & Suntay hip and knee angles;
- :func:`read_trc`, :func:`read_c3d`, :func:`load_markermap`, :func:`read_trial` (:mod:`bonepose.io`): the inputs;
- :func:`reconstruct_files` (:mod:`bonepose.lab`): what ``bonepose reconstruct`` runs;
- :class:`Model`, :class:`Poses`, :class:`Coordinates` (:mod:`bonepose.model`);
- :data:`REGISTRY` (:mod:`bonepose.methods.registry`): every method.

The layers, from the top (each imports only from those below it; a test holds the code to it):
the command line (:mod:`bonepose.cli`), :mod:`bonepose.cohort` and the workflow's support; :mod:`bonepose.lab`,
:mod:`bonepose.studies` and :mod:`bonepose.viz`; :mod:`bonepose.cgm1`, :mod:`bonepose.experiment` and
:mod:`bonepose.peers`; :mod:`bonepose.methods`; :mod:`bonepose.gait` and :mod:`bonepose.calibration`;
:mod:`bonepose.io`; :mod:`bonepose.model`, :mod:`bonepose.angles` and :mod:`bonepose.signal`; :mod:`bonepose.so3`,
:mod:`bonepose.exceptions` and the private utilities.
"""

from __future__ import annotations

from typing import Any

from bonepose._shared.lazy import attach_stub

_getattr, __dir__, _names = attach_stub(__name__, __file__)
__all__ = ["__version__", *_names]


def _version() -> str:
    # importlib.metadata costs about 50 ms, paid by every workflow job at ``import bonepose``: read on first use
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("bonepose")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree without installing
        return "0.0.0"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        globals()[name] = _version()
        return globals()[name]
    return _getattr(name)
