"""What a lab trial's run is asked for: its files, its calibration, its reconstruction, its outputs.

Each dataclass checks its own values once, when it is made, and refuses a bad
one in one line (an :class:`~bonepose.exceptions.InputError` naming the
command line's option): the command line, the library and the workflow build
the same objects, so the same name gives the same run everywhere.

- :class:`TrialInputs`: the files (:meth:`TrialInputs.checked` checks that each
  is a readable file of a sane size, and finds a shipped map by name).
- :class:`CalibrationOptions`: how a static trial becomes a model (feet, hip
  centres, knee and ankle axes, the functional fallback).
- :class:`TrialOptions`: the model and method, the solver, the preprocessing,
  the gait options, and the calibration's.
- :class:`OutputOptions`: which of the optional outputs to write, and how.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Literal

from bonepose.calibration.hip_centre import ANKLE_AXES, DEFAULT_HIP_CENTRE, KNEE_AXES, REGRESSIONS, HipCentre
from bonepose.exceptions import InputError
from bonepose.gait.progression import parse_direction
from bonepose.gait.trial import EVENT_SOURCES
from bonepose.io.inputs import MAX_TEXT_BYTES, MAX_TRIAL_BYTES, check_input_file
from bonepose.io.shipped import resolve_map
from bonepose.lab.limits import MAX_CHUNK_FRAMES, MAX_FILL_FRAMES, MAX_ITER_LIMIT
from bonepose.methods.gom.options import WEIGHTINGS, GomOptions, Weighting
from bonepose.methods.registry import method_names
from bonepose.model import SIDES

__all__ = [
    "TrialInputs",
    "CalibrationOptions",
    "TrialOptions",
    "OutputOptions",
    "FLAGS",
    "MODELS",
    "CGM1_METHODS",
    "CGM1_OPTIONS",
]


#: The models a lab trial is reconstructed on: bonepose's own, or CGM1 (Plug-in Gait, :mod:`bonepose.cgm1`).
MODELS = ("bonepose", "cgm1")
#: The methods on the CGM1 model: Plug-in Gait's own frame by frame, and GOM over its segments and joints.
CGM1_METHODS = ("pig", "gom")
#: The options CGM1 uses (it defines its own joint centres, segments, angles and outputs).
CGM1_OPTIONS = ("model", "method", "vertical", "max_iter", "foot_flat")

#: The command line's option of each field, as the errors name them.
FLAGS = {
    "model": "--model",
    "foot_flat": "--foot-flat",
    "feet": "--feet",
    "hip": "--hip-centre",
    "knee": "--knee-axis",
    "ankle": "--ankle-axis",
    "functional_fallback": "--functional-fallback",
    "functional": "--functional",
    "vsk": "--vsk",
    "method": "--method",
    "side": "--side",
    "vertical": "--vertical",
    "weighting": "--weighting",
    "max_iter": "--max-iter",
    "xtol": "xtol",
    "chunk_frames": "--chunk-frames",
    "gom_sc_centres": "--gom-sc-centres",
    "progression": "--progression",
    "events": "--events",
    "filter_hz": "--filter-hz",
    "fill_gaps": "--fill-gaps",
    "normative": "--normative",
    "calibrated": "--calibrated",
    "grf": "--grf",
    "mot_map": "--mot-map",
    "report": "--no-report",
    "record": "--no-recording",
}


def _choice(field_name: str, value: object, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise InputError(None, FLAGS[field_name], f"expected one of {', '.join(allowed)}, got {value!r}")


def _whole(field_name: str, value: object, top: int, unit: str = "") -> None:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= top:
        raise InputError(None, FLAGS[field_name], f"expected a whole number{unit} from 1 to {top}, got {value!r}")


@dataclass(frozen=True)
class CalibrationOptions:
    """How a static trial becomes a model (:func:`bonepose.lab.pipeline.calibrate_files`).

    ``hip``: the hip-centre rule (:data:`~bonepose.calibration.hip_centre.DEFAULT_HIP_CENTRE` by default);
    ``knee``/``ankle``: the axes from the markers, or ``sara`` (fitted to a functional trial, the movement
    trial where none is given); ``feet``: add a foot per side on a ball or hinge ankle;
    ``functional_fallback``: the regression used where a functional trial does not determine a hip centre.
    """

    feet: Literal["ball", "hinge"] | None = None
    hip: HipCentre = field(default_factory=lambda: HipCentre(DEFAULT_HIP_CENTRE))
    knee: str = "epicondyles"
    ankle: str = "malleoli"
    functional_fallback: str | None = None

    def __post_init__(self) -> None:
        if self.feet not in (None, "ball", "hinge"):
            raise InputError(None, "--feet", f"expected ball or hinge, got {self.feet!r}")
        _choice("knee", self.knee, KNEE_AXES)
        _choice("ankle", self.ankle, ANKLE_AXES)
        if self.ankle == "sara" and self.feet is None:
            raise InputError(
                None,
                "--ankle-axis",
                "a functional ankle axis needs the feet (--feet ball|hinge): the foot's own markers",
            )
        if self.functional_fallback is not None:
            _choice("functional_fallback", self.functional_fallback, REGRESSIONS)

    @property
    def functional_wanted(self) -> bool:
        """Whether a centre or an axis is fitted to a functional trial."""
        return self.hip.method == "functional" or self.knee == "sara" or self.ankle == "sara"

    def given(self) -> list[str]:
        """The command line's options of the fields that differ from the defaults, in field order."""
        default = CalibrationOptions()

        def key(name: str, options: CalibrationOptions) -> object:
            value = getattr(options, name)
            return (value.method, value.given_m) if isinstance(value, HipCentre) else value

        return [FLAGS[f.name] for f in fields(self) if key(f.name, self) != key(f.name, default)]


@dataclass(frozen=True)
class TrialOptions:
    """How a movement trial is reconstructed (:func:`bonepose.lab.run.run_trial`).

    ``model``: one of :data:`MODELS` (CGM1 takes only :data:`CGM1_OPTIONS`, and its methods are
    :data:`CGM1_METHODS`); ``method``: a registered method (:mod:`bonepose.methods.registry`), with its own policy on outlying
    markers; ``side``: the legs (None: both, or a calibrated model's); ``vertical``: a C3D's vertical axis
    (None: Z); ``weighting``, ``max_iter``, ``xtol``: GOM's (:class:`~bonepose.methods.gom.GomOptions`);
    ``chunk_frames``: GOM solves this many frames at a time; ``gom_sc_centres``: the centres ``gom_sc``
    estimates (None: the hips); ``progression``: ``auto`` or ``+x`` ...; ``events``: one of
    :data:`EVENT_SOURCES`; ``filter_hz``: a zero-lag low-pass of the markers (Hz); ``fill_gaps``: the longest
    gap filled (frames); ``calibration``: :class:`CalibrationOptions`; ``foot_flat``: CGM1's static foot levelled
    (Plug-in Gait's foot flat).
    """

    model: str = "bonepose"
    method: str = "gom"
    side: str | None = None
    vertical: str | None = None
    weighting: Weighting = GomOptions().weighting
    max_iter: int = 50
    xtol: float = 1e-12
    chunk_frames: int = 5000
    gom_sc_centres: tuple[str, ...] | None = None
    progression: str = "auto"
    events: str = "auto"
    filter_hz: float | None = None
    fill_gaps: int | None = None
    calibration: CalibrationOptions = field(default_factory=CalibrationOptions)
    foot_flat: bool = False

    def __post_init__(self) -> None:
        _choice("model", self.model, MODELS)
        if self.model == "cgm1":
            self._check_cgm1()
        elif self.method == "pig":
            raise InputError(
                None, "--method", "pig is Plug-in Gait's own frame-by-frame CGM1: use it with --model cgm1"
            )
        elif self.foot_flat:
            raise InputError(None, "--foot-flat", "is Plug-in Gait's static option: use it with --model cgm1")
        else:
            _choice("method", self.method, method_names())
        _choice("weighting", self.weighting, WEIGHTINGS)
        if self.side is not None:
            _choice("side", self.side, SIDES)
        if self.vertical not in (None, "Z", "Y"):
            raise InputError(None, "--vertical", f"expected Z or Y, got {self.vertical!r}")
        _whole("max_iter", self.max_iter, MAX_ITER_LIMIT)
        if not (isinstance(self.xtol, float) and 0 < self.xtol < 1):
            raise InputError(
                None, "xtol", f"expected a step tolerance above 0 and below 1 (m or rad), got {self.xtol!r}"
            )
        _whole("chunk_frames", self.chunk_frames, MAX_CHUNK_FRAMES)
        if self.fill_gaps is not None:
            _whole("fill_gaps", self.fill_gaps, MAX_FILL_FRAMES, " of frames")
        if self.filter_hz is not None and not (
            isinstance(self.filter_hz, (int, float))
            and not isinstance(self.filter_hz, bool)
            and 0 < self.filter_hz < float("inf")
        ):
            raise InputError(None, "--filter-hz", f"expected a cut-off in Hz above 0, got {self.filter_hz!r}")
        _choice("events", self.events, EVENT_SOURCES)
        if self.progression != "auto":
            parse_direction(self.progression)
        if self.gom_sc_centres is not None and self.method != "gom_sc":
            raise InputError(None, "--gom-sc-centres", "used only with --method gom_sc")
        if self.method == "gom_sc" and "ankle" in (self.gom_sc_centres or ()) and self.calibration.feet is None:
            raise InputError(
                None,
                "--gom-sc-centres",
                "the ankle's centre is a joint of the foot: give the feet (--feet ball) to estimate it",
            )
        if self.method == "gom_sc" and "ankle" in (self.gom_sc_centres or ()) and self.calibration.feet == "hinge":
            raise InputError(
                None,
                "--gom-sc-centres",
                "gom_sc estimates the centres of ball joints; with --feet hinge leave out the ankle",
            )

    def _check_cgm1(self) -> None:
        if self.method not in CGM1_METHODS:
            raise InputError(
                None,
                "--method",
                f"is {self.method}; with --model cgm1 expected gom (GOM over CGM1's segments and joints) or pig "
                "(frame by frame, as Plug-in Gait)",
            )
        default = TrialOptions()
        used = [
            f.name
            for f in fields(self)
            if f.name not in CGM1_OPTIONS and getattr(self, f.name) != getattr(default, f.name)
        ]
        if self.calibration != CalibrationOptions():
            used = [n for n in used if n != "calibration"] + self.calibration.given()
        if used:
            flag = FLAGS.get(used[0], used[0])
            raise InputError(
                None, flag, "is not used with --model cgm1: CGM1 defines its own joint centres, segments and angles"
            )

    @property
    def gom(self) -> GomOptions:
        """GOM's options of this run."""
        return GomOptions(weighting=self.weighting, max_iter=self.max_iter, xtol=self.xtol)

    def with_calibration(self, **changes: object) -> TrialOptions:
        """These options with the calibration's fields ``changes`` replaced."""
        return replace(self, calibration=replace(self.calibration, **changes))  # type: ignore[arg-type]


@dataclass(frozen=True)
class OutputOptions:
    """Which optional outputs a run writes: the kinematics report (``report``), the recording (``record``), the
    markers it reconstructed from (``keep_markers``: ``markers.parquet``, for a later recording); with
    ``side_jobs`` the figure and the recording are written by child processes (:mod:`bonepose.lab.sidejob`)."""

    report: bool = True
    record: bool = True
    keep_markers: bool = False
    side_jobs: bool = False


@dataclass(frozen=True)
class TrialInputs:
    """A lab trial's files: the movement ``trial``, the marker map ``markers`` (a path or a shipped name), and a
    ``static`` trial to calibrate on or a ``calibrated`` model (one of the two); optionally the subject's ``vsk``,
    a ``functional`` trial, a ``grf`` file of force plates, a ``mot_map`` for ``angles.mot`` and a ``normative``
    band for the report."""

    trial: Path
    markers: Path | str
    static: Path | None = None
    calibrated: Path | None = None
    vsk: Path | None = None
    functional: Path | None = None
    grf: Path | None = None
    mot_map: Path | str | None = None
    normative: Path | None = None

    def __post_init__(self) -> None:
        if (self.static is None) == (self.calibrated is None):
            raise InputError(
                None,
                "--static",
                "give a static trial to calibrate on, or a calibrated model, not both"
                if self.static is not None
                else "a static trial (or a calibrated model) is required",
            )

    def checked(self) -> TrialInputs:
        """The same inputs, each a readable file of a sane size (shipped maps found by name), or an InputError."""

        def check(path: Path | str | None, what: str, limit: int) -> Path | None:
            return check_input_file(Path(path), what, limit) if path is not None else None

        return TrialInputs(
            trial=check_input_file(Path(self.trial), "movement trial", MAX_TRIAL_BYTES),
            markers=check_input_file(resolve_map(self.markers, "marker map"), "marker map", MAX_TEXT_BYTES),
            static=check(self.static, "static trial", MAX_TRIAL_BYTES),
            calibrated=check(self.calibrated, "calibrated model", MAX_TEXT_BYTES),
            vsk=check(self.vsk, ".vsk", MAX_TEXT_BYTES),
            functional=check(self.functional, "functional trial", MAX_TRIAL_BYTES),
            grf=check(self.grf, "GRF file", MAX_TRIAL_BYTES),
            mot_map=check(resolve_map(self.mot_map, "mot map") if self.mot_map else None, "mot map", MAX_TEXT_BYTES),
            normative=check(self.normative, "normative band", MAX_TEXT_BYTES),
        )

    def paths(self) -> list[Path | None]:
        """Every input file, for :meth:`bonepose.io.outset.OutputSet.check` (an output may not overwrite one)."""
        return [
            None if p is None else Path(p)
            for p in (
                self.static,
                self.calibrated,
                self.trial,
                self.markers,
                self.vsk,
                self.functional,
                self.grf,
                self.mot_map,
                self.normative,
            )
        ]

    def check_against(self, options: TrialOptions, outputs: OutputOptions | None = None) -> None:
        """Refuse the options these inputs cannot go with (checked before any file is read)."""
        if options.model == "cgm1":
            unused = [k for k in ("calibrated", "functional", "grf", "mot_map", "normative") if getattr(self, k)]
            unused += [k for k in ("report", "record") if outputs is not None and not getattr(outputs, k)]
            if unused:
                raise InputError(
                    None,
                    FLAGS[unused[0]],
                    "is not used with --model cgm1: CGM1 defines its own joint centres, segments and angles",
                )
            return
        if self.calibrated is not None:
            given = options.calibration.given() + [FLAGS[k] for k in ("functional", "vsk") if getattr(self, k)]
            if given:
                raise InputError(
                    self.calibrated,
                    given[0],
                    "is a calibration option; the calibrated model already holds its calibration",
                )
            if options.method == "gom_sc":
                raise InputError(
                    self.calibrated,
                    "--method",
                    "gom_sc calibrates its own joint centres from the static trial's model; give the static trial",
                )
        if self.functional is not None and not options.calibration.functional_wanted:
            raise InputError(
                None,
                "--functional",
                "a functional trial is used only with --hip-centre functional, --knee-axis sara or --ankle-axis sara",
            )
        suffix = Path(self.trial).suffix.lower()
        if options.events == "c3d" and suffix != ".c3d":
            raise InputError(self.trial, "--events", "c3d events asked for, but the trial is not a C3D")
        if options.events == "force_plate" and self.grf is None and suffix != ".c3d":
            raise InputError(
                self.trial,
                "--events",
                "force_plate events asked for, but the trial is not a C3D (with its plates) and no --grf is given",
            )
        if self.normative is not None and outputs is not None and not outputs.report:
            raise InputError(None, "--normative", "is drawn in the kinematics report, which --no-report turns off")
