"""The one table of reconstruction methods, and of the peers shown beside them.

Every place that lists, runs or draws methods reads :data:`REGISTRY`: the
CLI's choices, the workflow's config schema (a test holds its enums equal
to this table), the figures' colours and line styles, the recordings'
colours and dislocation lines, the paper's tables and orderings.

A method is run as ``spec.runner()(model, trials, options)`` with
``trials`` a list of (N_k, M, 3) marker arrays in ``model.marker_labels``
order (m) and ``options`` a :class:`~bonepose.methods.gom.GomOptions` for
the GOM family (``spec.options == "gom"``), else None; it returns one
:class:`~bonepose.methods.base.Reconstruction` per trial. The table names
each batched callable by its module and function, imported on first use,
so that reading the table (the figures, the recordings, the schema test)
loads no solver. The peers (OpenSim IK, biorbd) have no callable here:
they need the trial's times and optional packages, and are run by
:func:`bonepose.peers.reconstruct_peer`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

__all__ = [
    "MethodSpec",
    "Family",
    "REGISTRY",
    "spec",
    "names",
    "method_names",
    "peer_names",
    "paper_methods",
    "OTHER_RGB",
]

Family = Literal["paper", "beyond", "peer"]

#: The recording's colour of a source without one of its own.
OTHER_RGB = (148, 103, 189)


@dataclass(frozen=True)
class MethodSpec:
    """One row of the registry.

    Attributes
    ----------
    name : str
        The registry name (config, CLI, file paths).
    family : {"paper", "beyond", "peer"}
        The paper's five methods, GOM's variants beyond it, or a peer.
    label : str
        The name shown in figures and tables.
    colour : str
        Matplotlib colour of its lines and bars.
    rgb : (3,) int
        Its colour in the Rerun recordings.
    line_style : str or tuple, optional
        Its line style in Fig. 1 (None: not drawn there).
    line_width : float
        Its line width in Fig. 1.
    per_segment : bool
        It needs every segment's own frame from its cluster (three
        non-collinear markers per segment).
    linked : bool
        Its joints hold by construction (no dislocation); the recordings draw
        dislocation lines for the others.
    options : {"gom"} or None
        ``"gom"``: it takes :class:`~bonepose.methods.gom.GomOptions` (the
        GOM family); None: it takes no options.
    run : str or None
        Its batched callable as ``module:function`` (see the module); None
        for the peers.
    outliers : {"drop", "keep"}
        Its policy on outlying marker samples (:func:`bonepose.methods.quality.drop_outliers`): ``"drop"``
        solves a trial with outliers again without them, wherever the method is run by name (the library's
        :func:`bonepose.methods.reconstruct`, the command line, the cohort); ``"keep"`` fits every marker (the
        robust and per-segment methods, and the paper's experiment, which asks for it).
    """

    name: str
    family: Family
    label: str
    colour: str
    rgb: tuple[int, int, int]
    line_style: str | tuple | None
    line_width: float
    per_segment: bool
    linked: bool
    options: Literal["gom"] | None
    run: str | None
    outliers: Literal["drop", "keep"] = "keep"

    def runner(self) -> Callable[..., Any]:
        """The batched callable, imported now."""
        if self.run is None:
            raise ValueError(f"{self.name} is a peer: run it with bonepose.peers.reconstruct_peer")
        module, _, fn = self.run.partition(":")
        return getattr(importlib.import_module(module), fn)


_G: Literal["gom"] = "gom"
_M = "bonepose.methods.batched:"
REGISTRY: dict[str, MethodSpec] = {
    s.name: s
    for s in (
        MethodSpec("dm", "paper", "DM", "tab:red", (214, 39, 40), ":", 1.4, True, False, None, _M + "dm"),
        MethodSpec("som", "paper", "SOM", "tab:blue", (31, 119, 180), "--", 1.2, True, False, None, _M + "som"),
        MethodSpec("ta", "paper", "TA", "tab:green", (44, 160, 44), "-.", 1.0, True, True, None, _M + "ta"),
        MethodSpec(
            "ba", "paper", "BA", "tab:olive", (188, 189, 34), (0, (5, 1, 1, 1, 1, 1)), 1.0, True, True, None, _M + "ba"
        ),
        MethodSpec(
            "gom",
            "paper",
            "GOM",
            "tab:orange",
            (255, 127, 14),
            "-",
            1.0,
            False,
            True,
            _G,
            "bonepose.methods.gom:reconstruct_many",
            outliers="drop",
        ),
        MethodSpec(
            "gom_ks",
            "beyond",
            "GOM_KS",
            "gold",
            OTHER_RGB,
            None,
            1.0,
            False,
            True,
            _G,
            "bonepose.methods.smoother:smoothed_many",
        ),
        MethodSpec(
            "gom_irls",
            "beyond",
            "GOM_IRLS",
            "tab:gray",
            OTHER_RGB,
            None,
            1.0,
            False,
            True,
            _G,
            "bonepose.methods.irls:irls_many",
        ),
        MethodSpec(
            "gom_hinge", "beyond", "GOM_HINGE", "darkkhaki", OTHER_RGB, None, 1.0, False, True, _G, _M + "gom_hinge"
        ),
        MethodSpec(
            "gom_sc",
            "beyond",
            "GOM_SC",
            "teal",
            (0, 128, 128),
            None,
            1.0,
            False,
            True,
            _G,
            "bonepose.methods.selfcal:gom_sc_many",
        ),
        MethodSpec(
            "opensim_ik", "peer", "OPENSIM_IK", "tab:purple", (117, 112, 179), None, 1.0, False, True, None, None
        ),
        MethodSpec(
            "opensim_ik_w", "peer", "OPENSIM_IK_W", "tab:pink", (227, 119, 194), None, 1.0, False, True, None, None
        ),
        MethodSpec("biorbd_lsq", "peer", "BIORBD_LSQ", "tab:brown", (140, 86, 75), None, 1.0, False, True, None, None),
        MethodSpec("biorbd_ekf", "peer", "BIORBD_EKF", "tab:cyan", (23, 190, 207), None, 1.0, False, True, None, None),
    )
}


def spec(name: str) -> MethodSpec:
    """The registry row of ``name``; a ValueError naming the choices for an unknown one."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown method {name!r}; expected one of {', '.join(REGISTRY)}") from None


def names(*families: Family) -> tuple[str, ...]:
    """The registry's names, of the given families (all without one), in table order."""
    return tuple(n for n, s in REGISTRY.items() if not families or s.family in families)


def method_names() -> tuple[str, ...]:
    """Everything bonepose runs itself: the paper's methods and GOM's variants."""
    return names("paper", "beyond")


def peer_names() -> tuple[str, ...]:
    return names("peer")


def paper_methods() -> tuple[str, ...]:
    return names("paper")
