"""Reconstruction methods, one per module, behind one registry.

Every method is called as ``METHODS[name](model, markers)`` with (N, M, 3)
markers in ``model.marker_labels`` order (m), and returns a
:class:`Reconstruction`.
"""

from __future__ import annotations

from collections.abc import Callable

from ..model import Model
from . import dm, gom, som, ta
from .base import Reconstruction

__all__ = ["METHODS", "Reconstruction", "reconstruct", "method_names"]

METHODS: dict[str, Callable[..., Reconstruction]] = {
    "dm": dm.reconstruct,
    "som": som.reconstruct,
    "ta": ta.reconstruct_ta,
    "ba": ta.reconstruct_ba,
    "gom": gom.reconstruct,
}


def method_names() -> tuple[str, ...]:
    return tuple(METHODS)


def reconstruct(method: str, model: Model, markers, **options) -> Reconstruction:
    """Run the named method; ``options`` go to methods that take them (GOM)."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    if method == "gom":
        return gom.reconstruct(model, markers, gom.GomOptions(**options))
    return METHODS[method](model, markers)
