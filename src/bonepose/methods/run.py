"""Run any registered method by name: one trial, or several (GOM solves their frames in one batch).

Every method is run on (N, M, 3) markers in ``model.marker_labels`` order
(m) and returns a :class:`~bonepose.methods.base.Reconstruction`.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.base import Reconstruction
from bonepose.methods.gom.options import GomOptions
from bonepose.methods.quality import drop_outliers
from bonepose.methods.registry import spec
from bonepose.model import Model

__all__ = ["reconstruct", "reconstruct_trials", "Outliers"]

#: What to do with outlying marker samples: the method's registered policy (None), drop them, or keep them.
Outliers = Literal["drop", "keep"] | None


def _options(name: str, options: Any, kwargs: dict[str, Any]) -> Any:
    s = spec(name)
    if s.run is None:
        raise ValueError(f"{name} is a peer: run it with bonepose.peers.reconstruct_peer")
    if s.options is None:
        return None
    if options is None:
        return GomOptions(**kwargs)
    if kwargs:
        raise TypeError("give options as an object or as keywords, not both")
    if not isinstance(options, GomOptions):
        raise TypeError(f"{name} takes GomOptions, got {type(options).__name__}")
    return options


def reconstruct(
    method: str,
    model: Model,
    markers: NDArray[np.float64],
    options: Any = None,
    *,
    outliers: Outliers = None,
    **kwargs: Any,
) -> Reconstruction:
    """Run the named method on one trial; ``options`` (or their fields as keywords) go to methods that take them.

    ``outliers``: see :func:`reconstruct_trials`. ``bonepose reconstruct --method NAME`` gives the same poses.

    Examples
    --------
    >>> from bonepose.io import read_trc, load_markermap
    >>> from bonepose.calibration.static import calibrate
    >>> model = calibrate(read_trc("resources/opensim_subject01/subject01_static.trc"), load_markermap("src/bonepose/data/markermaps/opensim_gait2354.yaml"))
    >>> walk = read_trc("resources/opensim_subject01/subject01_walk1.trc")
    >>> markers = walk.select(list(model.marker_labels))
    >>> rec = reconstruct("gom", model, markers)
    >>> rec.poses.R.shape, bool(rec.converged.all())
    ((151, 3, 3, 3), True)
    >>> dm = reconstruct("dm", model, markers)  # any registered method by name
    """
    return reconstruct_trials(method, model, [markers], options, outliers=outliers, **kwargs)[0]


def reconstruct_trials(
    method: str,
    model: Model,
    trials: list[NDArray[np.float64]],
    options: Any = None,
    *,
    outliers: Outliers = None,
    **kwargs: Any,
) -> list[Reconstruction]:
    """Run the named method on several trials, [(N_k, M, 3) markers, ...], one result each.

    ``options`` (a GomOptions, or its fields as keywords) go to the GOM
    family; a method that takes no options ignores them, so a caller can pass
    the run's GOM options whatever the method.

    GOM solves the frames of all trials in one batch, each trial with its
    own weights, which is the same result as one trial at a time (every
    frame is its own problem) at a fraction of the per-call overhead.

    ``outliers`` is the method's registered policy when None
    (:attr:`~bonepose.methods.registry.MethodSpec.outliers`: GOM drops them), or ``"drop"`` or ``"keep"``.
    Where they are dropped (:func:`bonepose.methods.quality.drop_outliers`) each result's
    ``extra["outliers"]`` is its (N_k, M) mask of the samples dropped.
    """
    # the modules the registry's callables live in, named here so that the
    # workflow's code hash (bonepose._workflow.codehash) follows them
    from bonepose.methods import batched, gom, irls, selfcal, smoother  # noqa: F401

    opts = _options(method, options, kwargs)
    s = spec(method)
    recs: list[Reconstruction] = s.runner()(model, trials, opts)
    if (outliers or s.outliers) == "keep":
        return recs
    recs, masks = drop_outliers(model, trials, recs, lambda again: s.runner()(model, again, opts))
    for rec, mask in zip(recs, masks, strict=True):
        rec.extra["outliers"] = mask
    return recs
