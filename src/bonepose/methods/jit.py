"""Numba, where it is importable: the compiled kernels' decorator.

``njit`` is Numba's, or a no-op stand-in without Numba (the kernels then run
as plain Python, which only the tests' numpy paths need). ``compiled()``
says which; ``BONEPOSE_NUMBA=0`` turns Numba off.
"""

from __future__ import annotations

import os
from typing import Any

__all__ = ["njit", "compiled"]

try:  # pragma: no cover - exercised by whichever environment runs the tests
    if os.environ.get("BONEPOSE_NUMBA", "1") == "0":
        raise ImportError("BONEPOSE_NUMBA=0")
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False

    def njit(*args: Any, **kwargs: Any) -> Any:  # type: ignore[no-redef]
        def wrap(f: Any) -> Any:
            return f

        return wrap if not (len(args) == 1 and callable(args[0])) else args[0]


def compiled() -> bool:
    """True where the compiled kernels are used (Numba importable, not turned off)."""
    return HAVE_NUMBA
