"""The batched callables of the methods that solve one trial at a time: ``f(model, trials, options) -> [Reconstruction]``.

The registry (:mod:`bonepose.methods.registry`) names these for DM, SOM, TA, BA
and ``gom_hinge``; GOM, ``gom_ks`` and ``gom_irls`` batch their trials
themselves.
"""

from __future__ import annotations

from numpy.typing import NDArray

from bonepose.methods import dm as dm_method
from bonepose.methods import hinge as hinge_method
from bonepose.methods import som as som_method
from bonepose.methods import ta as ta_method
from bonepose.methods.base import Reconstruction
from bonepose.methods.gom import GomOptions
from bonepose.model import Model

__all__ = ["dm", "som", "ta", "ba", "gom_hinge"]


def dm(model: Model, trials: list[NDArray], options: None = None) -> list[Reconstruction]:
    return [dm_method.reconstruct(model, m) for m in trials]


def som(model: Model, trials: list[NDArray], options: None = None) -> list[Reconstruction]:
    return [som_method.reconstruct(model, m) for m in trials]


def ta(model: Model, trials: list[NDArray], options: None = None) -> list[Reconstruction]:
    return [ta_method.reconstruct_ta(model, m) for m in trials]


def ba(model: Model, trials: list[NDArray], options: None = None) -> list[Reconstruction]:
    return [ta_method.reconstruct_ba(model, m) for m in trials]


def gom_hinge(model: Model, trials: list[NDArray], options: GomOptions = GomOptions()) -> list[Reconstruction]:
    return [hinge_method.reconstruct_hinge(model, m, options) for m in trials]
