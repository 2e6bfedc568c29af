"""Hip joint centres from pelvic landmarks: the published regressions, and a centre given by the user.

Every centre is a point in the pelvis's anatomical frame (ISB: origin at
mid-ASIS, X anterior, Y superior, Z to the right), in metres, for one side
(``sign`` +1 right, −1 left: the medio-lateral coordinate's sign). The
regressions were fitted in millimetres; they are applied in millimetres here
and returned in metres.

- **Bell** et al. (1990), J Biomech 23:617–621: (−0.19, −0.30, ±0.36) × the
  inter-ASIS width PW.
- **Harrington** et al. (2007), J Biomech 40:595–602, from PW and the pelvic
  depth PD (mid-ASIS to mid-PSIS): x = −0.24 PD − 9.9, y = −0.30 PW − 10.9,
  z = ±(0.33 PW + 7.3) mm. Its leave-one-out prediction errors, (5.2, 3.6,
  3.2) mm per axis, are :data:`HARRINGTON_SD_M`.
- **Hara** et al. (2016), Sci Rep 6:37707, from the leg length LL (ASIS to
  medial malleolus): x = 11 − 0.063 LL, y = −9 − 0.078 LL,
  z = ±(8 + 0.086 LL) mm; errors (5.2, 4.4, 3.8) mm, :data:`HARA_SD_M`.
- **Given**: the user's point per side, for example the hip of an image-based
  or a scaled OpenSim model expressed in this pelvis frame.

The functional centre (SCoRE) is in :mod:`bonepose.calibration.functional`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError

Array = NDArray[np.float64]

__all__ = [
    "HIP_CENTRE_METHODS",
    "KNEE_AXES",
    "ANKLE_AXES",
    "REGRESSIONS",
    "HipCentre",
    "PelvisMeasures",
    "bell",
    "harrington",
    "hara",
    "hip_centre_local",
    "HARRINGTON_SD_M",
    "HARA_SD_M",
    "BELL_HJC",
    "DEFAULT_HIP_CENTRE",
    "PAPER_HIP_CENTRE",
]

#: Bell et al. (1990): the hip centre as a fraction of the inter-ASIS width, for the right hip.
BELL_HJC = np.array([-0.19, -0.30, 0.36])
#: Harrington et al. (2007): leave-one-out prediction errors per pelvis axis (m).
HARRINGTON_SD_M = np.array([0.0052, 0.0036, 0.0032])
#: Hara et al. (2016): leave-one-out prediction errors per pelvis axis (m).
HARA_SD_M = np.array([0.0052, 0.0044, 0.0038])

#: The regressions, by name; ``functional`` and ``given`` need more than the static's landmarks.
REGRESSIONS = ("bell", "harrington", "hara")
HIP_CENTRE_METHODS = (*REGRESSIONS, "functional", "given")
#: The hip-centre rule wherever none is given: the library's calibrate, the command line, the cohort sheets, the
#: workflow's real-data stages (Harrington et al. 2007, the regression nearest the bone in its comparisons;
#: it needs the pelvic depth, a sacrum or both PSIS markers).
DEFAULT_HIP_CENTRE = "harrington"
#: The paper's simulated experiment places its hip centres by Bell et al. (1990), as its truth does.
PAPER_HIP_CENTRE = "bell"
#: The knee's axis and centre: from the epicondyles (and widths), or functional (SARA, :mod:`bonepose.calibration.functional`).
KNEE_AXES = ("epicondyles", "sara")
#: The ankle's axis and centre: from the malleoli, or functional (SARA; it needs the feet).
ANKLE_AXES = ("malleoli", "sara")


@dataclass(frozen=True)
class PelvisMeasures:
    """What the regressions read from the static trial (m).

    ``width_m``: inter-ASIS distance. ``depth_m``: mid-ASIS to mid-PSIS (or
    to the sacrum marker), None without posterior markers. ``leg_length_m``:
    per side, ASIS to medial malleolus.
    """

    width_m: float
    depth_m: float | None
    leg_length_m: dict[str, float] = field(default_factory=dict)


def bell(width_m: float, sign: float) -> Array:
    """Bell et al. (1990), (3,) m in the pelvis frame."""
    return BELL_HJC * np.array([1.0, 1.0, sign]) * width_m


def harrington(width_m: float, depth_m: float, sign: float) -> Array:
    """Harrington et al. (2007), from the pelvic width and depth; (3,) m in the pelvis frame.

    Examples
    --------
    A pelvis 25 cm wide (between the ASISs) and 15 cm deep (ASIS to PSIS midpoints), the right hip:

    >>> harrington(0.25, 0.15, 1.0).round(4) + 0.0
    array([-0.0459, -0.0859,  0.0898])
    """
    pw, pd = 1e3 * width_m, 1e3 * depth_m
    return 1e-3 * np.array([-0.24 * pd - 9.9, -0.30 * pw - 10.9, sign * (0.33 * pw + 7.3)])


def hara(leg_length_m: float, sign: float) -> Array:
    """Hara et al. (2016), from the leg length (ASIS to medial malleolus); (3,) m in the pelvis frame."""
    ll = 1e3 * leg_length_m
    return 1e-3 * np.array([11.0 - 0.063 * ll, -9.0 - 0.078 * ll, sign * (8.0 + 0.086 * ll)])


@dataclass(frozen=True)
class HipCentre:
    """How the hip centres are placed: ``method`` (one of :data:`HIP_CENTRE_METHODS`) and, for
    ``given``, the point per side (m, pelvis frame; the sign of Z is the user's: + right).

    ``functional`` is resolved by :func:`bonepose.lab.calibrate.calibrate_functional`
    into ``given`` centres before calibration.
    """

    method: str = DEFAULT_HIP_CENTRE
    given_m: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    source: str = ""

    def __post_init__(self) -> None:
        if self.method not in HIP_CENTRE_METHODS:
            raise InputError(
                self.source or "hip centre",
                "method",
                f"expected one of {', '.join(HIP_CENTRE_METHODS)}, got {self.method!r}",
            )

    def label(self) -> str:
        return {
            "bell": "Bell et al. 1990",
            "harrington": "Harrington et al. 2007",
            "hara": "Hara et al. 2016",
            "functional": "SCoRE (Ehrig et al. 2006)",
            "given": "given",
        }[self.method]


def hip_centre_local(spec: HipCentre, measures: PelvisMeasures, side: str, sign: float, source: str) -> Array:
    """The hip centre of ``side`` in the pelvis frame (3,) m, by ``spec``; one-line errors for what is missing."""
    if spec.method == "bell":
        return bell(measures.width_m, sign)
    if spec.method == "harrington":
        if measures.depth_m is None:
            raise InputError(
                source,
                "pelvis landmarks",
                "Harrington's hip centre needs the pelvic depth: the map's pelvis has no psis_r/psis_l or sacrum landmark (use --hip-centre bell or hara)",
            )
        return harrington(measures.width_m, measures.depth_m, sign)
    if spec.method == "hara":
        if side not in measures.leg_length_m:
            raise InputError(source, f"{side} leg", "Hara's hip centre needs the leg length (ASIS to medial malleolus)")
        return hara(measures.leg_length_m[side], sign)
    if spec.method == "given":
        if side not in spec.given_m:
            raise InputError(spec.source or source, "given hip centres", f"no point for the {side} side")
        c = np.asarray(spec.given_m[side], dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise InputError(
                spec.source or source,
                f"given hip centre ({side})",
                f"expected three finite numbers (m), got {spec.given_m[side]!r}",
            )
        if float(np.dot(c, [0.0, 0.0, sign])) <= 0:
            raise InputError(
                spec.source or source,
                f"given hip centre ({side})",
                f"its Z ({c[2]:+.3f} m) puts it on the wrong side of the pelvis: Z is + to the right",
            )
        if not 0.02 <= float(np.linalg.norm(c)) <= 0.30:
            raise InputError(
                spec.source or source,
                f"given hip centre ({side})",
                f"it lies {np.linalg.norm(c):.3f} m from mid-ASIS; expected 0.02 to 0.30 m (metres, in the pelvis's anatomical frame)",
            )
        return c
    raise InputError(
        source,
        "hip centre",
        "a functional centre is resolved into given centres first (bonepose.lab.calibrate.calibrate_functional)",
    )
