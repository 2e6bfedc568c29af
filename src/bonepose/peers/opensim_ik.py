"""OpenSim 4.6's own inverse kinematics on a model and an IK setup: the reference bonepose's IK is held to.

OpenSim's IK stops at its ``accuracy`` (1e-5 by default), short of its optimum by up to a degree on real data; at
1e-9 it is converged (1e-9 and 1e-11 agree to 2e-4°). :func:`opensim_ik` runs OpenSim's ``InverseKinematicsTool`` on
a setup file with the model, the marker file, the accuracy and the output given explicitly (a setup's own paths are
often another machine's), and reads the result back. ``python -m bonepose.peers.opensim_ik`` writes it as a ``.mot``.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError
from bonepose.io.mot import read_mot
from bonepose.peers.deps import require

__all__ = ["CONVERGED_ACCURACY", "OpenSimIK", "opensim_ik"]

#: The accuracy at which OpenSim 4.6's IK is converged on the corpus (1e-9 and 1e-11 agree to 2e-4°).
CONVERGED_ACCURACY = 1e-9


@dataclass(frozen=True)
class OpenSimIK:
    """OpenSim's result: ``time_s`` (N,), ``values`` {column: (N,)} as its ``.mot`` holds them (rotational
    coordinates in degrees, the others in the model's units), ``seconds`` the tool's run (model loading included)."""

    time_s: NDArray[np.float64]
    values: dict[str, NDArray[np.float64]]
    seconds: float


def opensim_ik(
    setup: Path, model: Path, markers: Path, *, accuracy: float = CONVERGED_ACCURACY, out: Path | None = None
) -> OpenSimIK:
    """OpenSim 4.6's IK of ``markers`` (a TRC) on ``model`` with ``setup``'s tasks and time range, at ``accuracy``."""
    osim = require("opensim")
    if not (math.isfinite(accuracy) and accuracy > 0):
        raise InputError(None, "accuracy", f"{accuracy}: expected a positive number")
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "ik.mot" if out is None else Path(out)
        tool = osim.InverseKinematicsTool(str(Path(setup).resolve()))
        started = time.perf_counter()
        om = osim.Model(str(Path(model).resolve()))  # kept alive: the tool holds it by pointer
        tool.setModel(om)
        tool.setMarkerDataFileName(str(Path(markers).resolve()))
        tool.set_accuracy(float(accuracy))
        tool.setOutputMotionFileName(str(target.resolve()))
        tool.set_report_errors(False)
        tool.set_report_marker_locations(False)
        tool.run()
        seconds = time.perf_counter() - started
        del tool, om
        t, values = read_mot(target)
    return OpenSimIK(time_s=t, values=values, seconds=seconds)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m bonepose.peers.opensim_ik", description=__doc__)
    ap.add_argument("--setup", type=Path, required=True)
    ap.add_argument("--model", type=Path, required=True)
    ap.add_argument("--markers", type=Path, required=True)
    ap.add_argument("--accuracy", type=float, default=CONVERGED_ACCURACY)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    r = opensim_ik(a.setup, a.model, a.markers, accuracy=a.accuracy, out=a.out)
    print(f"{a.out}: {len(r.time_s)} frames in {r.seconds:.2f} s (accuracy {a.accuracy:g})")


if __name__ == "__main__":
    main()
