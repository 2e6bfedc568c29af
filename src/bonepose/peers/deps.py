"""Importing the peers' packages, which the ``peers`` extra installs."""

from __future__ import annotations

import importlib
from types import ModuleType

from bonepose.exceptions import InputError

__all__ = ["require"]

_EXTRA = {"opensim": "opensim==4.6", "biorbd": "biorbd==1.12.4"}


def require(module: str) -> ModuleType:
    """Import a peer's package, or fail with one line that says how to get it."""

    try:
        mod = importlib.import_module(module)
    except ImportError as e:
        raise InputError(
            None,
            "peers",
            f"needs {_EXTRA[module]}, which is not installed ({e}); install the extra: pip install 'bonepose[peers]'",
        ) from None
    if module == "opensim":  # no opensim.log in the working directory, and only its warnings
        mod.Logger.removeFileSink()
        mod.Logger.setLevelString("warn")
    return mod
