"""OpenSim models flattened for the compiled IK kernels (:mod:`.kernel` in Numba, :mod:`.native` in C): the joints in
tree order with their offset frames and axes, each axis's function as a kind and its parameters, the markers on
their bodies, the couplers; every array C-contiguous float64 or int64."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from bonepose.osim.functions import Constant, Function, Linear, Multiplier, PiecewiseLinear, Polynomial, Spline
from bonepose.osim.model import GROUND, OsimModel

__all__ = ["COST_NOISE", "FlatModel", "flatten"]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]

_CONST, _LINEAR, _SPLINE, _PIECEWISE, _POLY = 0, 1, 2, 3, 4
#: The kernels' acceptance test: a cost that rises by less than this fraction of itself has not risen (its sums' rounding).
COST_NOISE = 1e-13


@dataclass(frozen=True)
class FlatModel:
    """The model as the kernel reads it (see the module); every array C-contiguous float64 or int64."""

    j_parent: IntArray  # (J,) parent body, -1 the ground
    j_child: IntArray  # (J,)
    j_pR: Array  # (J, 3, 3) parent frame on the parent body
    j_pp: Array  # (J, 3)
    j_cR: Array  # (J, 3, 3) child frame on the child body
    j_cp: Array  # (J, 3)
    j_ax0: IntArray  # (J + 1,) each joint's first axis
    ax_rot: IntArray  # (A,)
    ax_dir: Array  # (A, 3)
    ax_coord: IntArray  # (A,) -1: none
    ax_fun: IntArray  # (A,)
    f_kind: IntArray  # (F,)
    f_scale: Array  # (F,)
    f_off: IntArray  # (F,)
    f_n: IntArray  # (F,)
    fp: Array  # the functions' parameters
    b_joint: IntArray  # (B,) the joint whose child each body is
    m_body: IntArray  # (M,)
    m_loc: Array  # (M, 3)
    c_dep: IntArray  # (C,)
    c_ind: IntArray
    c_fun: IntArray
    c_scale: Array


def _flat_function(
    f: Function, kinds: list[int], scales: list[float], offs: list[int], ns: list[int], fp: list[float]
) -> int:
    scale = 1.0
    while isinstance(f, Multiplier):
        scale *= f.scale
        f = f.inner
    offs.append(len(fp))
    scales.append(scale)
    if isinstance(f, Constant):
        kinds.append(_CONST)
        ns.append(1)
        fp.append(f.c)
    elif isinstance(f, Linear):
        kinds.append(_LINEAR)
        ns.append(2)
        fp += [f.slope, f.intercept]
    elif isinstance(f, Spline):
        b, c, d = f._coef
        kinds.append(_SPLINE)
        ns.append(len(f.x))
        fp += [*f.x, *f.y, *b.tolist(), *c.tolist(), *d.tolist()]
    elif isinstance(f, PiecewiseLinear):
        kinds.append(_PIECEWISE)
        ns.append(len(f.x))
        fp += [*f.x, *f.y]
    elif isinstance(f, Polynomial):
        kinds.append(_POLY)
        ns.append(len(f.coefficients))
        fp += list(f.coefficients)
    else:  # pragma: no cover - the reader makes only these
        raise TypeError(f"no kernel form for {type(f).__name__}")
    return len(kinds) - 1


def flatten(model: OsimModel) -> FlatModel:
    """The model's arrays for the kernel."""
    bodies = {b.name: k for k, b in enumerate(model.bodies)}
    kinds: list[int] = []
    scales: list[float] = []
    offs: list[int] = []
    ns: list[int] = []
    fp: list[float] = []
    ax_rot, ax_dir, ax_coord, ax_fun, ax0 = [], [], [], [], [0]
    for j in model.joints:
        for a in j.axes:
            ax_rot.append(int(a.rotation))
            ax_dir.append(a.axis)
            ax_coord.append(-1 if a.coordinate is None else a.coordinate)
            ax_fun.append(_flat_function(a.function, kinds, scales, offs, ns, fp))
        ax0.append(len(ax_rot))
    c_fun = [_flat_function(c.function, kinds, scales, offs, ns, fp) for c in model.couplers]
    b_joint = np.full(len(model.bodies), -1, dtype=np.int64)
    for k, j in enumerate(model.joints):
        b_joint[bodies[j.child]] = k

    def ints(v: list[int] | list[bool]) -> IntArray:
        return np.ascontiguousarray(np.array(v, dtype=np.int64).reshape(-1))

    def floats(v: object, shape: tuple[int, ...]) -> Array:
        return np.ascontiguousarray(np.array(v, dtype=np.float64).reshape(shape))

    nj, na = len(model.joints), len(ax_rot)
    return FlatModel(
        j_parent=ints([-1 if j.parent == GROUND else bodies[j.parent] for j in model.joints]),
        j_child=ints([bodies[j.child] for j in model.joints]),
        j_pR=floats([j.parent_R for j in model.joints], (nj, 3, 3)),
        j_pp=floats([j.parent_p for j in model.joints], (nj, 3)),
        j_cR=floats([j.child_R for j in model.joints], (nj, 3, 3)),
        j_cp=floats([j.child_p for j in model.joints], (nj, 3)),
        j_ax0=ints(ax0),
        ax_rot=ints(ax_rot),
        ax_dir=floats(ax_dir, (na, 3)),
        ax_coord=ints(ax_coord),
        ax_fun=ints(ax_fun),
        f_kind=ints(kinds),
        f_scale=floats(scales, (len(scales),)),
        f_off=ints(offs),
        f_n=ints(ns),
        fp=floats(fp, (len(fp),)),
        b_joint=b_joint,
        m_body=ints([bodies[m.body] for m in model.markers]),
        m_loc=floats([m.location_m for m in model.markers], (len(model.markers), 3)),
        c_dep=ints([c.dependent for c in model.couplers]),
        c_ind=ints([c.independent for c in model.couplers]),
        c_fun=ints(c_fun),
        c_scale=floats([c.scale for c in model.couplers], (len(model.couplers),)),
    )
