"""Reconstruction methods, one per module, behind one registry.

Every method is called as ``METHODS[name](model, markers)`` with (N, M, 3)
markers in ``model.marker_labels`` order (m), and returns a
:class:`Reconstruction`.
"""

from __future__ import annotations

from collections.abc import Callable

from ..model import Model
from . import beyond, dm, gom, som, ta
from .base import Reconstruction

__all__ = ["METHODS", "Reconstruction", "reconstruct", "reconstruct_trials", "method_names", "check_clusters", "PER_SEGMENT"]

#: Methods that need every segment's own frame from its cluster.
PER_SEGMENT = ("dm", "som", "ta", "ba")

METHODS: dict[str, Callable[..., Reconstruction]] = {
    "dm": dm.reconstruct,
    "som": som.reconstruct,
    "ta": ta.reconstruct_ta,
    "ba": ta.reconstruct_ba,
    "gom": gom.reconstruct,
    # beyond the paper (methods/beyond.py)
    "gom_ks": beyond.reconstruct_smoothed,
    "gom_irls": beyond.reconstruct_irls,
    "gom_hinge": beyond.reconstruct_hinge,
}

#: The GOM family: they take GOM's options.
GOM_FAMILY = ("gom", "gom_ks", "gom_irls", "gom_hinge")


def method_names() -> tuple[str, ...]:
    return tuple(METHODS)


def reconstruct(method: str, model: Model, markers, **options) -> Reconstruction:
    """Run the named method; ``options`` go to methods that take them (GOM)."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    if method in GOM_FAMILY:
        return METHODS[method](model, markers, gom.GomOptions(**options))
    return METHODS[method](model, markers)


def reconstruct_trials(method: str, model: Model, trials: list, **options) -> list[Reconstruction]:
    """Run the named method on several trials, [(N_k, M, 3) markers, ...], one result each.

    GOM solves the frames of all trials in one batch, each trial with its
    own weights, which is the same result as one trial at a time (every
    frame is its own problem) at a fraction of the per-call overhead.
    """
    if method == "gom":
        return gom.reconstruct_many(model, trials, gom.GomOptions(**options))
    if method == "gom_irls":
        return beyond.irls_many(model, trials, gom.GomOptions(**options))
    if method == "gom_ks":
        return beyond.smoothed_many(model, trials, gom.GomOptions(**options))
    return [reconstruct(method, model, m, **options) for m in trials]


def check_clusters(model: Model, method: str, source: str = "marker map") -> None:
    """Refuse, by name, a segment whose cluster cannot define a frame for a per-segment method.

    DM, SOM, TA and BA need three non-collinear markers on every segment;
    GOM needs none of that, because the joints carry a poorly marked segment.
    """
    import numpy as np

    from ..errors import InputError

    if method not in PER_SEGMENT:
        return
    for s in model.segments:
        if len(s.markers) < 3:
            raise InputError(source, f"segment {s.name}", f"has {len(s.markers)} cluster markers; {method.upper()} needs 3 per segment (GOM does not: use --method gom)")
        sv = np.linalg.svd(s.marker_local - s.marker_local.mean(axis=0), compute_uv=False)
        if sv[1] < 1e-3 * sv[0]:
            raise InputError(source, f"segment {s.name}", f"its cluster markers {', '.join(s.markers)} are collinear; {method.upper()} cannot define a frame from them (GOM can)")
