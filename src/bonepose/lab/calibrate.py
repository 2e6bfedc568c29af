"""The functional calibration, which needs a method as well as the calibration.

A first model from the static trial, each cluster's rigid fit (SOM) over a
moving trial, SCoRE's hip centres and SARA's knee and ankle axes from the
fits (:mod:`bonepose.calibration.functional`), and the static calibrated
again with them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bonepose.calibration.functional import MAX_SENSITIVITY_M, MIN_AXIS_RATIO, FunctionalResult, functional_centres
from bonepose.calibration.hip_centre import DEFAULT_HIP_CENTRE, HipCentre
from bonepose.calibration.static import JointAxis, calibrate, static_positions
from bonepose.exceptions import InputError
from bonepose.io.markermap import MarkerMap
from bonepose.io.trial import MarkerTrial
from bonepose.methods.checks import check_determined
from bonepose.methods.run import reconstruct
from bonepose.model import SIDE_SUFFIX, Model

Array = NDArray[np.float64]

__all__ = ["calibrate_functional", "first_rule"]


def first_rule(hip: HipCentre, markermap: MarkerMap) -> HipCentre:
    """The rule of the first model: ``hip``'s, or for a functional hip the default regression
    (:data:`~bonepose.calibration.hip_centre.DEFAULT_HIP_CENTRE`) where the pelvis has the landmarks it needs (a
    sacrum or both PSIS), else Bell's."""
    if hip.method != "functional":
        return hip
    pl = markermap.pelvis.landmarks
    depth = "sacrum" in pl or ("psis_r" in pl and "psis_l" in pl)
    return HipCentre(DEFAULT_HIP_CENTRE) if depth else HipCentre("bell")


def calibrate_functional(
    static: MarkerTrial,
    markermap: MarkerMap,
    sides: tuple[str, ...],
    movement: MarkerTrial,
    *,
    hip: HipCentre | None = None,
    knee: str = "epicondyles",
    fallback: HipCentre | None = None,
    feet: str | None = None,
    ankle: str = "malleoli",
) -> tuple[Model, FunctionalResult, list[str]]:
    """A model whose hip centres come from SCoRE (``hip`` functional, the default) or from ``hip``'s rule,
    with ``knee="sara"`` whose knee axes and centres come from SARA, and with ``ankle="sara"`` (and ``feet``)
    whose ankle axes and centres do.

    A first model (:func:`first_rule`) gives each cluster's rigid fit over
    ``movement``; the fits are moved to the static pose and the static is
    calibrated again with them. A hip whose centre the movement does not
    determine (:attr:`CentreFit.determined`) raises an :class:`InputError`,
    or, with ``fallback``, takes that rule's centre and a warning. A SARA
    axis the movement does not determine (:attr:`AxisFit.determined`) is
    refused likewise, or with ``fallback`` the anatomical axis (epicondyles,
    malleoli) is kept with a warning.

    Returns the model, the fits and the warnings.
    """
    hip = hip if hip is not None else HipCentre("functional")
    if ankle == "sara" and feet is None:
        raise InputError(
            None, "--ankle-axis", "a functional ankle axis needs the feet (--feet ball|hinge): the foot's own markers"
        )
    rule = first_rule(hip, markermap)
    first = calibrate(static, markermap, sides, hip=rule, feet=feet)
    check_determined(first, static.source)
    labels = list(first.marker_labels)
    missing = [m for m in labels if m not in movement.labels]
    if missing:
        raise InputError(movement.source, "markers", f"the functional trial lacks {', '.join(missing[:5])}")
    poses = reconstruct("som", first, movement.positions[:, [movement.labels.index(m) for m in labels]]).poses
    fits = functional_centres(
        first,
        poses,
        hips=hip.method == "functional",
        knees=knee == "sara",
        ankles=ankle == "sara",
        source=movement.source,
    )
    warnings: list[str] = []
    for (joint, side), why in fits.unfit.items():
        hint = "use a marker set with three markers per segment"
        _refuse_or_warn(
            movement.source, joint, side, f"the {side} {joint} cannot be fitted: {why}", hint, fallback, warnings
        )
    given = _hip_centres(static, markermap, sides, first, fits, hip, fallback, feet, movement.source, warnings)
    axes = _axes(static, first, labels, fits, fallback, movement.source, warnings)
    model = calibrate(
        static,
        markermap,
        sides,
        hip=HipCentre("given", given, source=movement.source),
        knee_axes=axes["knee"] or None,
        ankle_axes=axes["ankle"] or None,
        feet=feet,
    )
    check_determined(model, static.source)
    model.meta["hip_joint_centre"] = (
        rule.label()
        if hip.method != "functional"
        else "SCoRE (Ehrig et al. 2006)"
        + (f", with {fallback.label()} where undetermined" if warnings and fallback else "")
    )
    model.meta["functional"] = {"trial": movement.source, **fits.summary()}
    return model, fits, warnings


def _hip_centres(
    static: MarkerTrial,
    markermap: MarkerMap,
    sides: tuple[str, ...],
    first: Model,
    fits: FunctionalResult,
    hip: HipCentre,
    fallback: HipCentre | None,
    feet: str | None,
    source: str,
    warnings: list[str],
) -> dict[str, tuple[float, float, float]]:
    """Each side's hip centre in the pelvis frame (m): SCoRE's where determined, else the fallback rule's (or an
    InputError); the first model's where the hips are not functional."""
    given: dict[str, tuple[float, float, float]] = (
        {side: (float(c[0]), float(c[1]), float(c[2])) for side, c in first.meta["hip_joint_centres_m"].items()}
        if hip.method != "functional"
        else {}
    )
    for side, f in fits.hips.items():
        if not f.determined:
            why = (
                f"the movement does not determine the {side} hip centre (a systematic mismatch the size of the residual, {1e3 * f.residual_m:.1f} mm, "
                f"could move it {1e2 * f.sensitivity_m:.1f} cm; at most {1e2 * MAX_SENSITIVITY_M:g} cm is accepted: it needs hip motion in two planes)"
            )
            _refuse_or_warn(source, "hip", side, why, "give a hip star-arc trial with --functional", fallback, warnings)
            continue
        given[side] = (float(f.parent_m[0]), float(f.parent_m[1]), float(f.parent_m[2]))
    wanted = set(sides) if hip.method == "functional" else set()
    if wanted - set(given):  # the fallback rule's centres, for the undetermined or unfitted sides only
        assert fallback is not None
        other = calibrate(static, markermap, sides, hip=fallback, feet=feet)
        for side in sorted(wanted - set(given)):
            c = other.meta["hip_joint_centres_m"][side]
            given[side] = (float(c[0]), float(c[1]), float(c[2]))
    return given


def _axes(
    static: MarkerTrial,
    first: Model,
    labels: list[str],
    fits: FunctionalResult,
    fallback: HipCentre | None,
    source: str,
    warnings: list[str],
) -> dict[str, dict[str, JointAxis]]:
    """SARA's knee and ankle axes and centres in the static pose, per joint and side, where the movement determines
    them (else an InputError, or with ``fallback`` a warning and the anatomical axis)."""
    axes: dict[str, dict[str, JointAxis]] = {"knee": {}, "ankle": {}}
    if not (fits.knees or fits.ankles):
        return axes
    st = reconstruct("som", first, _static_markers(static, labels)).poses
    for joint, parent, joint_fits in (("knee", "thigh", fits.knees), ("ankle", "shank", fits.ankles)):
        for side, k in joint_fits.items():
            if not k.determined:
                why = (
                    f"the movement does not determine the {side} {joint}'s axis (its second-least singular value is {k.axis_ratio:.1f} times the least; "
                    f"at least {MIN_AXIS_RATIO:g} is needed: a hinge-like motion of the {joint})"
                )
                _refuse_or_warn(
                    source, joint, side, why, "give a functional trial with --functional", fallback, warnings
                )
                continue
            i = st.index(f"{parent}{SIDE_SUFFIX[side]}")
            R, p = st.R[0, i], st.p[0, i]
            axes[joint][side] = JointAxis(axis=R @ k.parent_axis, centre_m=R @ k.parent_m + p)
    return axes


#: What an undetermined functional axis falls back to, by joint.
_ANATOMICAL_AXIS = {"knee": "the epicondylar axis", "ankle": "the malleolar axis"}


def _refuse_or_warn(
    source: str, joint: str, side: str, why: str, hint: str, fallback: HipCentre | None, warnings: list[str]
) -> None:
    """An undetermined or unfitted functional fit of ``joint`` on ``side``: an InputError (``hint``, or --functional-fallback),
    or with a fallback a warning that names what is used instead (the fallback's hip centre, the anatomical axis)."""
    if fallback is None:
        raise InputError(source, f"{joint}{SIDE_SUFFIX[side]} (functional)", f"{why}: {hint}, or --functional-fallback")
    instead = f"{fallback.label()}'s centre" if joint == "hip" else _ANATOMICAL_AXIS[joint]
    warnings.append(f"{why}: {instead} used instead")


def _static_markers(static: MarkerTrial, labels: list[str]) -> Array:
    """The static's robust mean positions of ``labels``, as one frame (1, M, 3)."""

    pos = static_positions(static, labels)
    return np.array([[pos[m] for m in labels]])
