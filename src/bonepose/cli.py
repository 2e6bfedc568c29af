"""``bonepose``: the command line.

``bonepose reconstruct`` takes a researcher's own static and movement trials
(TRC or C3D) and a marker map, and writes the poses, the joint angles, an
OpenSim motion file, a Rerun recording and a summary. Errors in the input
are one line on stderr and exit status 1; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from .exceptions import InputError
from .methods.gom.options import WEIGHTINGS
from .methods.registry import method_names

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="bonepose", description="Bone poses from skin markers by global optimisation under joint constraints.")
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser(
        "reconstruct",
        help="reconstruct a movement trial from a static calibration trial",
        description=(
            "Calibrate a pelvis-thigh-shank model from a static trial, reconstruct a movement trial, and write to --out: "
            "poses.parquet (segment poses, per-frame flags), angles.csv (Grood & Suntay hip and knee angles, deg), "
            "angles.mot (the same in OpenSim's motion format and signs), recording.rrd (Rerun: markers, skeleton, "
            "angles, marker residuals), summary.json (residuals, convergence, missing markers, time taken)."
        ),
    )
    r.add_argument("--static", required=True, type=Path, help="static (standing) trial, .trc or .c3d")
    r.add_argument("--trial", required=True, type=Path, help="movement trial, .trc or .c3d")
    r.add_argument("--markers", required=True, type=Path, help="marker map, YAML (see resources/markermaps/)")
    r.add_argument("--method", default="gom", choices=method_names(), help="reconstruction method (default gom; gom_ks, gom_irls and gom_hinge are GOM's variants beyond the paper)")
    r.add_argument("--side", default="both", choices=["right", "left", "both"], help="which legs to model (default both)")
    r.add_argument("--feet", choices=["ball", "hinge"], help="add a foot on each side (the map needs one) on a ball or hinge ankle")
    r.add_argument("--vsk", type=Path, help="Vicon .vsk: knee and ankle widths for maps without medial markers")
    r.add_argument("--vertical", choices=["Z", "Y"], help="the lab's vertical axis in C3D files (default Z; TRC is Y)")
    r.add_argument("--weighting", default="trial_mean", choices=WEIGHTINGS, help="GOM weights W_i = I/e_i (default trial_mean)")
    r.add_argument("--max-iter", type=int, default=50, help="GOM's iteration cap per frame; a frame that reaches it is flagged (default 50)")
    r.add_argument("--chunk-frames", type=int, default=5000, help="GOM solves this many frames at a time, with progress (default 5000)")
    r.add_argument("--out", required=True, type=Path, help="output folder (created)")
    return ap


def reconstruct_command(a: argparse.Namespace) -> None:
    from .labtrial import reconstruct_files

    reconstruct_files(
        static=a.static,
        trial=a.trial,
        markers=a.markers,
        out=a.out,
        method=a.method,
        side=a.side,
        feet=a.feet,
        vsk=a.vsk,
        vertical=a.vertical,
        weighting=a.weighting,
        max_iter=a.max_iter,
        chunk_frames=a.chunk_frames,
    )


def main(argv: list[str] | None = None) -> int:
    a = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stderr, force=True)
    try:
        if a.command == "reconstruct":
            reconstruct_command(a)
    except InputError as e:
        if a.debug:
            raise
        print(f"bonepose: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
