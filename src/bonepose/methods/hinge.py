"""``gom_hinge``: GOM with hinge knees, the paper's "more anatomical joint models".

:func:`reconstruct_hinge` is GOM with each knee a hinge about the thigh's ISB Z
(flexion) axis, the frames aligned at zero flexion. Where the true knee
is a ball, this model is wrong by construction, and the comparison shows
what a wrong joint model costs.

It returns a :class:`~bonepose.methods.base.Reconstruction` of the model it
was given, so every measure applies unchanged.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bonepose.methods import gom
from bonepose.methods.base import Reconstruction
from bonepose.model import HingeJoint, Model

Array = NDArray[np.float64]

__all__ = ["hinge_model", "reconstruct_hinge"]


def hinge_model(model: Model) -> Model:
    """The model with every knee (a shank's joint) a hinge about the thigh's ISB Z axis."""
    out = model
    for s in model.segments:
        if s.kind == "shank":
            out = out.with_joint(s.name, HingeJoint(axis=(0.0, 0.0, 1.0)))
    return out


def reconstruct_hinge(model: Model, markers: Array, options: gom.GomOptions = gom.GomOptions()) -> Reconstruction:
    """GOM with hinge knees (see the module)."""
    rec = gom.reconstruct(hinge_model(model), markers, options)
    rec.method = "gom_hinge"
    return rec
