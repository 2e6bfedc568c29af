"""bonepose: bone poses from skin markers by global optimisation under joint constraints.

The main entry points, importable from the top level (loaded on first use,
so that ``import bonepose`` stays light):

- :func:`calibrate` (:mod:`bonepose.calibration`): a model from a static trial and a marker map;
- :func:`reconstruct`, :func:`reconstruct_trials` (:mod:`bonepose.methods`): any registered method;
- :class:`GomOptions` (:mod:`bonepose.methods.gom`): GOM's settings;
- :func:`joint_angles` (:mod:`bonepose.angles`): Grood & Suntay hip and knee angles;
- :func:`read_trc`, :func:`read_c3d`, :func:`load_markermap`, :func:`read_trial`: the inputs;
- :func:`reconstruct_files` (:mod:`bonepose.labtrial`): what ``bonepose reconstruct`` runs;
- :class:`Model`, :class:`Poses`, :class:`Coordinates` (:mod:`bonepose.model`);
- :data:`REGISTRY` (:mod:`bonepose.registry`): every method.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "calibrate": "bonepose.calibration",
    "reconstruct": "bonepose.methods",
    "reconstruct_trials": "bonepose.methods",
    "REGISTRY": "bonepose.registry",
    "GomOptions": "bonepose.methods.gom",
    "joint_angles": "bonepose.angles",
    "read_trc": "bonepose.io.trc",
    "read_c3d": "bonepose.io.c3d",
    "load_markermap": "bonepose.io.markermap",
    "read_trial": "bonepose.labtrial",
    "reconstruct_files": "bonepose.labtrial",
    "Model": "bonepose.model",
    "Poses": "bonepose.model",
    "Coordinates": "bonepose.model",
    "InputError": "bonepose.exceptions",
}

__all__ = ["__version__", *_EXPORTS]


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
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'bonepose' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
