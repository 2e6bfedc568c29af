"""Build OpenSim IK's kernels ahead of the first run: ``python -m bonepose.osim.warm`` (``make env`` runs it).

The C kernel (:mod:`bonepose.osim.native`) is built by the C compiler on first use, and the Numba kernel
(:mod:`bonepose.osim.kernel`) compiled on first use (about :data:`bonepose.osim.ik.COMPILE_SECONDS` s), each
cached on disk. This solves three frames of a two-body model with a spline,
a coupler and a coordinate task, which compiles every path of the kernel, and prints how long it took.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bonepose.io.trial import MarkerTrial
from bonepose.osim import native
from bonepose.osim.ik import IKTasks, numba_available, solve_ik
from bonepose.osim.kinematics import marker_positions
from bonepose.osim.model import read_osim

__all__ = ["warm", "main"]


_MODEL = """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><Model name="warm"><Ground name="ground"/>
<BodySet name="bodyset"><objects><Body name="a"/><Body name="b"/></objects></BodySet>
<JointSet name="jointset"><objects>
<FreeJoint name="ja"><socket_parent_frame>/ground</socket_parent_frame><socket_child_frame>/bodyset/a</socket_child_frame>
<coordinates><Coordinate name="rx"/><Coordinate name="ry"/><Coordinate name="rz"/><Coordinate name="tx"/>
<Coordinate name="ty"><default_value>1</default_value></Coordinate><Coordinate name="tz"/></coordinates></FreeJoint>
<CustomJoint name="jb"><socket_parent_frame>/bodyset/a</socket_parent_frame><socket_child_frame>/bodyset/b</socket_child_frame>
<coordinates><Coordinate name="k"><range>-2 2</range><clamped>true</clamped></Coordinate><Coordinate name="kb"/></coordinates>
<SpatialTransform>
<TransformAxis name="rotation1"><coordinates>k</coordinates><axis>0 0 1</axis><LinearFunction><coefficients>1 0</coefficients></LinearFunction></TransformAxis>
<TransformAxis name="rotation2"><coordinates>kb</coordinates><axis>1 0 0</axis><PolynomialFunction><coefficients>0.1 1 0</coefficients></PolynomialFunction></TransformAxis>
<TransformAxis name="rotation3"><coordinates></coordinates><axis>0 1 0</axis><Constant><value>0</value></Constant></TransformAxis>
<TransformAxis name="translation1"><coordinates>k</coordinates><axis>1 0 0</axis><MultiplierFunction><function><SimmSpline><x>-2 -1 0 1 2</x><y>0 0.01 0 0.02 0.01</y></SimmSpline></function><scale>1.1</scale></MultiplierFunction></TransformAxis>
<TransformAxis name="translation2"><coordinates>k</coordinates><axis>0 1 0</axis><PiecewiseLinearFunction><x>-2 0 2</x><y>-0.4 -0.4 -0.38</y></PiecewiseLinearFunction></TransformAxis>
<TransformAxis name="translation3"><coordinates></coordinates><axis>0 0 1</axis><Constant><value>0</value></Constant></TransformAxis>
</SpatialTransform></CustomJoint></objects></JointSet>
<ConstraintSet name="constraintset"><objects><CoordinateCouplerConstraint name="c"><coupled_coordinates_function>
<SimmSpline><x>-2 0 2</x><y>-0.5 0 0.4</y></SimmSpline></coupled_coordinates_function>
<independent_coordinate_names>k</independent_coordinate_names><dependent_coordinate_name>kb</dependent_coordinate_name>
</CoordinateCouplerConstraint></objects></ConstraintSet>
<MarkerSet name="markerset"><objects>
<Marker name="a1"><socket_parent_frame>/bodyset/a</socket_parent_frame><location>0.1 0 0</location></Marker>
<Marker name="a2"><socket_parent_frame>/bodyset/a</socket_parent_frame><location>0 0.1 0</location></Marker>
<Marker name="a3"><socket_parent_frame>/bodyset/a</socket_parent_frame><location>0 0 0.1</location></Marker>
<Marker name="b1"><socket_parent_frame>/bodyset/b</socket_parent_frame><location>0.05 -0.2 0</location></Marker>
<Marker name="b2"><socket_parent_frame>/bodyset/b</socket_parent_frame><location>0 -0.3 0.05</location></Marker>
</objects></MarkerSet></Model></OpenSimDocument>
"""


def warm() -> float:
    """Build or compile (or load from the caches) the C and the Numba kernels; return the seconds it took (0 with
    neither)."""
    backends = [b for b, ok in (("c", native.available()), ("numba", numba_available())) if ok]
    if not backends:
        return 0.0
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "warm.osim"
        path.write_text(_MODEL, encoding="utf-8")
        model = read_osim(path)
    q = np.tile(model.default_coordinates(), (3, 1))
    q[:, model.coordinate_names.index("k")] = [0.2, 0.25, 0.3]
    x = marker_positions(model, model.couple(q)) + 1e-3
    trial = MarkerTrial(tuple(model.marker_names), x, 100.0, np.arange(3) / 100.0)
    for backend in backends:
        solve_ik(model, trial, IKTasks(coordinates={"k": (0.1, 0.2)}), backend=backend)
    return time.perf_counter() - t0


def main() -> int:
    seconds = warm()
    if seconds:
        print(f"bonepose: OpenSim IK's kernels are built ({seconds:.1f} s); runs load them from the cache")
    return 0


if __name__ == "__main__":
    sys.exit(main())
