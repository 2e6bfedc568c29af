"""``bonepose``: the command line.

``bonepose reconstruct`` takes a researcher's own static and movement trials
(TRC or C3D) and a marker map, and writes the poses, the joint angles, an
OpenSim motion file, a Rerun recording and a summary. Errors in the input
are one line on stderr (``bonepose: error: <file>: <where>: <what was expected>``)
and exit status 1, with nothing written; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import logging
import math
import signal
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

from bonepose.calibration.hip_centre import (
    ANKLE_AXES,
    DEFAULT_HIP_CENTRE,
    HIP_CENTRE_METHODS,
    KNEE_AXES,
    REGRESSIONS,
    HipCentre,
)
from bonepose.exceptions import InputError
from bonepose.io.shipped import shipped_maps
from bonepose.lab.limits import MAX_CHUNK_FRAMES, MAX_FILL_FRAMES, MAX_ITER_LIMIT
from bonepose.methods.gom.options import WEIGHTINGS, GomOptions, Weighting
from bonepose.methods.registry import method_names
from bonepose.model import SIDES

__all__ = ["main", "build_parser"]


def _whole(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: a whole number in [lo, hi]."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"expected a whole number from {lo} to {hi}, got {v}")
        return v

    return parse


class _Parser(argparse.ArgumentParser):
    """argparse with bonepose's one-line error."""

    def error(self, message: str) -> NoReturn:
        self.exit(1, f"bonepose: error: command line: {message}\n")  # bad input; 2 is kept for a bug


class Terminated(Exception):
    """SIGTERM, raised where the run is so that its clean-up runs."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise Terminated()


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="bonepose", description="Bone poses from skin markers by global optimisation under joint constraints."
    )
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser(
        "reconstruct",
        help="reconstruct a movement trial from a static calibration trial",
        description=(
            "Calibrate a pelvis-thigh-shank(-foot) model from a static trial, reconstruct a movement trial, and write to --out: "
            "poses.parquet (segment poses, per-frame flags), angles.csv (pelvis, hip, knee, ankle and foot progression, deg), "
            "angles.mot (the same in an OpenSim model's names and signs, Gait2354 unless --mot-map), recording.rrd (Rerun: markers, skeleton, "
            "angles, marker residuals), summary.json (residuals, convergence, flagged, undetermined and outlying frames, missing markers, the static pose, "
            "events, cycles, spatio-temporal; JSON), markers_quality.csv (each marker's residual, outliers, gaps, fills), events.csv (heel strikes and "
            "toe offs by source), cycles.csv and cycles_mean.csv (the angles per gait cycle, 0-100%%, and their mean and SD), spatiotemporal.csv, and "
            "kinematics.png/.svg (the gait lab's report figure)."
        ),
    )
    r.add_argument("--static", type=Path, help="static (standing) trial, .trc or .c3d (not with --osim)")
    r.add_argument("--trial", required=True, type=Path, help="movement trial, .trc or .c3d")
    r.add_argument(
        "--markers",
        type=Path,
        help=f"marker map: a YAML file, or the name of one bonepose ships ({', '.join(shipped_maps('marker map'))}); "
        "not with --osim",
    )
    r.add_argument(
        "--osim",
        type=Path,
        help="a lab's own scaled OpenSim 4 model (.osim): solve OpenSim's inverse kinematics on it to its optimum, "
        "with --ik-setup's tasks and time range (else every model marker the trial holds, weight 1); writes ik.mot, "
        "marker_errors.csv, summary.json. No --static or --markers: the model holds its markers",
    )
    r.add_argument(
        "--ik-setup",
        type=Path,
        help="with --osim: an OpenSim IK setup (.xml): marker weights, coordinate tasks, time range",
    )
    r.add_argument(
        "--model",
        default="bonepose",
        choices=["bonepose", "cgm1"],
        help="bonepose (default: ISB frames, Grood & Suntay angles, the methods) or cgm1 (Plug-in Gait's own model and angles, by GOM or frame by frame (--method pig); a Plug-in Gait map, and the subject's measurements from --vsk or the static C3D's PROCESSING group; writes angles.csv, angles.c3d, summary.json)",
    )
    r.add_argument(
        "--method",
        default="gom",
        choices=[*method_names(), "pig"],
        help="reconstruction method (default gom; gom_ks, gom_irls, gom_hinge and the self-calibrated gom_sc are GOM's variants beyond the paper). "
        "With --model cgm1: gom (GOM over CGM1's segments and joints) or pig (frame by frame, as Plug-in Gait computes it)",
    )
    r.add_argument("--side", choices=SIDES, help="which legs to model (default both)")
    r.add_argument(
        "--feet", choices=["ball", "hinge"], help="add a foot on each side (the map needs one) on a ball or hinge ankle"
    )
    r.add_argument(
        "--vsk",
        type=Path,
        help="Vicon .vsk: the subject's measurements (knee and ankle widths for maps without medial markers; with "
        "--model cgm1 every Plug-in Gait measurement, else read from the static C3D's PROCESSING group)",
    )
    r.add_argument(
        "--foot-flat",
        action="store_true",
        help="with --model cgm1: Plug-in Gait's foot flat, the static's heel taken at the toe's height (the soles level)",
    )
    r.add_argument("--vertical", choices=["Z", "Y"], help="the lab's vertical axis in C3D files (default Z; TRC is Y)")
    r.add_argument(
        "--weighting",
        choices=WEIGHTINGS,
        help="GOM weights W_i = I/e_i (default trial_mean); with --osim, trial_mean weighs each body's markers by GOM's "
        "rule instead of the setup's weights (the default there: OpenSim's own answer)",
    )
    r.add_argument(
        "--max-iter",
        type=_whole(1, MAX_ITER_LIMIT),
        default=50,
        help="GOM's iteration cap per frame; a frame that reaches it is flagged (default 50)",
    )
    r.add_argument(
        "--chunk-frames",
        type=_whole(1, MAX_CHUNK_FRAMES),
        default=5000,
        help="GOM solves this many frames at a time, with progress (default 5000)",
    )
    r.add_argument(
        "--hip-centre",
        default=DEFAULT_HIP_CENTRE,
        choices=HIP_CENTRE_METHODS,
        help="hip joint centres: harrington (Harrington et al. 2007, the default; needs PSIS or sacrum), bell (Bell et al. 1990), hara (Hara et al. 2016, from leg length), "
        "functional (SCoRE from --functional, or from the trial itself), given (--hip-given-right/-left)",
    )
    r.add_argument(
        "--hip-given-right",
        type=_point,
        metavar="X,Y,Z",
        help="with --hip-centre given: the right hip centre in the pelvis's anatomical frame (m; X anterior, Y superior, Z right)",
    )
    r.add_argument(
        "--hip-given-left",
        type=_point,
        metavar="X,Y,Z",
        help="with --hip-centre given: the left hip centre, likewise (its Z is negative)",
    )
    r.add_argument(
        "--knee-axis",
        default="epicondyles",
        choices=KNEE_AXES,
        help="the knee's flexion axis and centre: epicondyles (default) or sara (functional, from --functional or the trial)",
    )
    r.add_argument(
        "--ankle-axis",
        default="malleoli",
        choices=ANKLE_AXES,
        help="with --feet: the ankle's axis and centre: malleoli (default) or sara (functional, from --functional or the trial)",
    )
    r.add_argument(
        "--functional",
        type=Path,
        help="a functional trial (.trc or .c3d; a hip star-arc, knee or ankle flexions) for --hip-centre functional and --knee-axis/--ankle-axis sara",
    )
    r.add_argument(
        "--functional-fallback",
        choices=REGRESSIONS,
        help="when the functional trial does not determine a hip centre, use this regression with a warning, and where it does not determine a SARA axis the anatomical one (default: refuse with an error)",
    )
    r.add_argument(
        "--progression",
        default="auto",
        metavar="auto|+x|-x|+z|-z",
        help="the direction of progression for the pelvis angles, the foot progression and the events: auto (the lab axis nearest the pelvis's travel, or its facing on a treadmill; the default) or a lab axis (bonepose's Y-up lab)",
    )
    r.add_argument(
        "--grf",
        type=Path,
        help="an OpenSim GRF .mot (forces and centres of pressure) for force-plate events; a C3D trial's own force plates are read without it",
    )
    r.add_argument(
        "--events",
        default="auto",
        choices=["auto", "markers", "force_plate", "c3d"],
        help="the events the gait cycles are cut from: auto (the C3D's EVENT section when it has both sides' heel strikes, else the markers'; the default), markers (Zeni et al. 2008), force_plate, c3d",
    )
    shown = r.add_mutually_exclusive_group()
    shown.add_argument(
        "--quiet",
        action="store_true",
        help="no progress lines, only warnings and errors (the default when stderr is not a terminal)",
    )
    shown.add_argument(
        "--progress", action="store_true", help="progress lines even when stderr is not a terminal (a CI log)"
    )
    r.add_argument(
        "--filter-hz",
        type=float,
        metavar="HZ",
        help="low-pass the movement trial's markers at HZ first: Butterworth, order 4, forward and backward (zero lag; -6 dB at HZ). Off by default",
    )
    r.add_argument(
        "--fill-gaps",
        type=_whole(1, MAX_FILL_FRAMES),
        metavar="N",
        help="fill each marker's gaps of at most N frames by cubic spline first, each filled sample flagged. Off by default",
    )
    r.add_argument(
        "--no-report",
        action="store_true",
        help="do not draw the kinematics report figure (kinematics.png/.svg), which is most of a short trial's run time",
    )
    r.add_argument(
        "--no-recording",
        action="store_true",
        help="do not write the Rerun recording (recording.rrd); with --no-report, the tables alone, without importing rerun or matplotlib",
    )
    r.add_argument(
        "--normative",
        type=Path,
        help="a normative band for the kinematics report, a CSV with joint, component, percent, mean_deg, sd_deg (bonepose ships none)",
    )
    r.add_argument(
        "--mot-map",
        type=Path,
        help="a YAML map of angles.mot's columns for an OpenSim model other than Gait2354, or the name of a shipped one "
        f"({', '.join(shipped_maps('mot map'))}; src/bonepose/data/motmaps/gait2354.yaml is the template)",
    )
    r.add_argument(
        "--gom-sc-centres",
        type=_joint_kinds,
        metavar="hip[,knee[,ankle]]",
        help="with --method gom_sc: the centres it estimates (default hip; the knee and ankle along their axes)",
    )
    r.add_argument("--out", required=True, type=str, help="output folder (created)")
    _conform_parser(sub)
    return ap


def _conform_parser(sub: argparse._SubParsersAction) -> None:
    c = sub.add_parser(
        "conform",
        help="check bonepose's Plug-in Gait against Nexus's outputs in a lab's own C3D files",
        description=(
            "Calibrate bonepose's CGM1 (Plug-in Gait) on --static, compute each --trial's angles frame by frame (--model cgm1 "
            "--method pig), and compare them with the Plug-in Gait outputs Nexus stored in the trial (LHipAngles, "
            "LHipAnglesV or LViconHipAngles ...). Writes to --out: conformance.csv (per trial, output, side and component: "
            "frames, mean and max |difference|, signed mean, r), conformance_trials.csv, calibration.csv (the calibration "
            "against the values Nexus stored in the static), summary.json; prints a one-line verdict. Exit 0: every output "
            "within mean 0.001 and max 0.01 deg; 3: one is not; 1: a bad input."
        ),
    )
    c.add_argument("--static", required=True, type=Path, help="the static trial Nexus calibrated on (.c3d)")
    c.add_argument(
        "--trial", required=True, type=Path, action="append", help="a movement trial with Nexus's outputs (repeat it)"
    )
    c.add_argument(
        "--markers",
        type=Path,
        help="marker map (default: Plug-in Gait's, adapted to the static's labels: PSIS or SACR, KAD, medial malleoli)",
    )
    c.add_argument("--vsk", type=Path, help="the subject's .vsk (default: the static C3D's PROCESSING group)")
    c.add_argument("--foot-flat", action="store_true", help="Plug-in Gait's foot flat, as the lab calibrated")
    c.add_argument("--vertical", choices=["Z", "Y"], help="the lab's vertical axis (default Z)")
    c.add_argument("--out", required=True, type=Path, help="folder for the tables")


def conform_command(a: argparse.Namespace) -> int:
    """``bonepose conform``: the tables, and the verdict on stdout; 0 when every output is within the tolerance, else 3."""
    from bonepose.cgm1.conform import conform_files  # CGM1's modules, for this command only

    result = conform_files(
        static=a.static,
        trials=a.trial,
        out=a.out,
        markers=a.markers,
        vsk=a.vsk,
        foot_flat=a.foot_flat,
        vertical=a.vertical,
    )
    for note in result.notes:
        logging.warning("note: %s", note)
    print(result.verdict())
    return 0 if result.within else 3


def _point(text: str) -> tuple[float, float, float]:
    """X,Y,Z in metres."""
    try:
        x = tuple(float(v) for v in text.split(","))
    except ValueError:
        x = ()
    if len(x) != 3 or not all(math.isfinite(v) for v in x):
        raise argparse.ArgumentTypeError(f"expected three numbers X,Y,Z in metres, got {text!r}")
    return (x[0], x[1], x[2])


def _joint_kinds(text: str) -> tuple[str, ...]:
    """hip[,knee[,ankle]]: the joints whose centres gom_sc estimates."""
    kinds = tuple(k.strip() for k in text.split(",") if k.strip())
    if not kinds or any(k not in ("hip", "knee", "ankle") for k in kinds) or len(set(kinds)) != len(kinds):
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of hip, knee and ankle, got {text!r}")
    return kinds


_POINT_OPTIONS = ("--hip-given-right", "--hip-given-left")


def _join_points(argv: list[str]) -> list[str]:
    """``--hip-given-right -0.08,-0.1,0.09`` as ``--hip-given-right=-0.08,...``: argparse takes a leading minus for an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] in _POINT_OPTIONS and i + 1 < len(argv) and "," in argv[i + 1]:
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def _hip(a: argparse.Namespace) -> HipCentre:
    given = {side: p for side, p in (("right", a.hip_given_right), ("left", a.hip_given_left)) if p is not None}
    if given and a.hip_centre != "given":
        raise InputError(None, "--hip-given-right/--hip-given-left", "used only with --hip-centre given")
    return HipCentre(a.hip_centre, given, source="--hip-given")


#: --weighting's default for bonepose's model, GOM's own (the parser leaves it unset: an OpenSim model's default is its
#: setup's weights).
GOM_DEFAULT_WEIGHTING: Weighting = GomOptions().weighting

#: The reconstruct options an OpenSim-model run takes (the model holds the rest).
_OSIM_OPTIONS = (
    "command",
    "debug",
    "trial",
    "osim",
    "ik_setup",
    "vertical",
    "weighting",
    "out",
    "quiet",
    "progress",
    "no_report",
    "no_recording",
)


def _osim_command(a: argparse.Namespace, ap: argparse.ArgumentParser) -> None:
    from bonepose.osim.pipeline import osim_files  # the OpenSim model's modules, for its runs only

    defaults = vars(ap.parse_args(["reconstruct", "--trial", "t", "--out", "o"]))
    given = [k for k, v in vars(a).items() if k not in _OSIM_OPTIONS and v != defaults.get(k)]
    if given:
        raise InputError(
            None, "--" + given[0].replace("_", "-"), "is not used with --osim: the OpenSim model defines its own"
        )
    osim_files(
        model=a.osim, trial=a.trial, out=a.out, setup=a.ik_setup, vertical=a.vertical, weighting=a.weighting or "setup"
    )


def reconstruct_command(a: argparse.Namespace) -> None:
    if a.osim is not None:
        _osim_command(a, build_parser())
        return
    if a.ik_setup is not None:
        raise InputError(None, "--ik-setup", "is used only with --osim")
    lacking = [f for f, v in (("--static", a.static), ("--markers", a.markers)) if v is None]
    if lacking:
        raise InputError(None, "command line", f"the following arguments are required: {', '.join(lacking)}")
    # the pipeline after the parser: --help and usage errors stay instant
    from bonepose.lab.options import CalibrationOptions, OutputOptions, TrialInputs, TrialOptions
    from bonepose.lab.pipeline import reconstruct_files

    calibration = CalibrationOptions(
        feet=a.feet,
        hip=_hip(a),
        knee=a.knee_axis,
        ankle=a.ankle_axis,
        functional_fallback=a.functional_fallback,
    )
    options = TrialOptions(
        model=a.model,
        method=a.method,
        side=a.side,
        vertical=a.vertical,
        weighting=a.weighting or GOM_DEFAULT_WEIGHTING,
        max_iter=a.max_iter,
        chunk_frames=a.chunk_frames,
        gom_sc_centres=a.gom_sc_centres,
        progression=a.progression,
        events=a.events,
        filter_hz=a.filter_hz,
        fill_gaps=a.fill_gaps,
        calibration=calibration,
        foot_flat=a.foot_flat,
    )
    inputs = TrialInputs(
        trial=a.trial,
        markers=a.markers,
        static=a.static,
        vsk=a.vsk,
        functional=a.functional,
        grf=a.grf,
        mot_map=a.mot_map,
        normative=a.normative,
    )
    outputs = OutputOptions(report=not a.no_report, record=not a.no_recording, side_jobs=True)
    reconstruct_files(inputs, options, out=a.out, outputs=outputs)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status (1 bad input, the command line's included; 2 an internal error; 3 `conform`: beyond the tolerance;
    130 Ctrl-C; 143 SIGTERM)."""
    a = build_parser().parse_args(_join_points(sys.argv[1:] if argv is None else argv))
    shown = getattr(a, "progress", False) or (not getattr(a, "quiet", False) and sys.stderr.isatty())
    logging.basicConfig(
        level=logging.INFO if shown else logging.WARNING, format="%(message)s", stream=sys.stderr, force=True
    )
    where = str(getattr(a, "out", "")) or "bonepose"
    previous = (
        signal.signal(signal.SIGTERM, _on_sigterm) if threading.current_thread() is threading.main_thread() else None
    )
    try:
        if a.command == "reconstruct":
            reconstruct_command(a)
        elif a.command == "conform":
            return conform_command(a)
    except InputError as e:
        if a.debug:
            raise
        print(f"bonepose: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"bonepose: error: {where}: run: interrupted (Ctrl-C); nothing was written", file=sys.stderr)
        return 130
    except Terminated:
        print(f"bonepose: error: {where}: run: terminated (SIGTERM); nothing was written", file=sys.stderr)
        return 143
    except OSError as e:  # a full disk, a read-only folder, a file that vanished
        if a.debug:
            raise
        print(
            f"bonepose: error: {e.filename or where}: writing: {e.strerror or e}; nothing was written", file=sys.stderr
        )
        return 1
    except (MemoryError, RecursionError) as e:
        if a.debug:
            raise
        print(
            f"bonepose: error: {where}: input: too large or too deeply nested to process ({type(e).__name__})",
            file=sys.stderr,
        )
        return 1
    except Exception as e:  # a bug: still one line, and the traceback with --debug
        if a.debug:
            raise
        print(
            f"bonepose: error: {where}: internal error: {type(e).__name__}: {str(e)[:200]} (run with --debug for the traceback, and please report it)",
            file=sys.stderr,
        )
        return 2
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return 0


if __name__ == "__main__":
    sys.exit(main())
