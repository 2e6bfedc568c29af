"""The peers' reconstructions: OpenSim IK and biorbd, on our model and our trials.

Each function takes the calibrated :class:`~bonepose.model.Model`, (N, M, 3)
markers in ``model.marker_labels`` order (m) with their times (s), and
returns a :class:`~bonepose.methods.base.Reconstruction` in our pose schema,
so the same measures, tables and figures apply. ``cost`` is Eq. (3) with
GOM's weights (from the GOM options it is given) at the peer's solution, so that it can be set
beside GOM's own; ``extra["solve_s"]`` holds the solver's wall time
without start-up (model building, file reading), for the speed table.

- ``opensim_ik``: OpenSim 4.6's ``InverseKinematicsSolver``, which is what
  ``InverseKinematicsTool.run`` drives: the trial is written as a TRC, read
  by a ``MarkersReference``, assembled at the first frame and tracked frame
  by frame (each frame starts from the previous one). Equal marker weights,
  the tool's default accuracy (1e-5).
- ``opensim_ik_w``: the same with the marker weights set to GOM's
  ``W_i = 1/e_i``, and accuracy 1e-9, so it minimises GOM's objective.
- ``biorbd_lsq``: ``biorbd.InverseKinematics(...).solve()``, per-frame
  ``scipy.optimize.least_squares`` with biorbd's analytic Jacobian.
- ``biorbd_ekf``: ``biorbd.KalmanReconsMarkers`` at the trial's rate,
  one filter step per frame.
"""

from __future__ import annotations

import contextlib
import io
import locale
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bonepose.exceptions import InputError
from bonepose.io.trc import write_trc
from bonepose.io.trial import MarkerTrial
from bonepose.methods import gom
from bonepose.methods.base import Reconstruction
from bonepose.model import Model
from bonepose.peers import models
from bonepose.peers.deps import require
from bonepose.so3 import finite_points

Array = NDArray[np.float64]

__all__ = ["PEERS", "reconstruct_peer", "require"]

#: OpenSim's default IK accuracy, and the one used to match GOM's objective.
OPENSIM_DEFAULT_ACCURACY = 1e-5
OPENSIM_MATCHED_ACCURACY = 1e-9


def _result(
    name: str,
    model: Model,
    v: Array,
    layout: str,
    markers: Array,
    solve_s: float,
    options: gom.GomOptions,
    converged: Array | None = None,
) -> Reconstruction:
    q = models.from_vector(model, v, layout)
    poses = model.forward(q)
    _, w, e = gom.start(model, markers, options)
    cost = gom.Problem(model).objective(q, markers, w)
    valid = np.all(np.isfinite(poses.p), axis=(1, 2)) & np.all(np.isfinite(poses.R), axis=(1, 2, 3))
    return Reconstruction(
        method=name,
        poses=poses,
        valid=valid,
        converged=valid.copy() if converged is None else converged & valid,
        iterations=np.zeros(len(v), dtype=np.int64),
        cost=cost,
        initial_cost=cost.copy(),
        markers_used=finite_points(markers).sum(axis=1),
        extra={"som_residual": e, "weights": w, "solve_s": np.array([solve_s])},
    )


def _opensim(
    model: Model,
    markers: Array,
    time_s: Array,
    weights: Array | None,
    accuracy: float,
    name: str,
    options: gom.GomOptions,
) -> Reconstruction:
    osim = require("opensim")

    om = models.build_osim(model)
    labels = model.marker_labels
    rate = 1.0 / float(np.median(np.diff(time_s))) if len(time_s) > 1 else 1.0
    with tempfile.TemporaryDirectory(prefix="bonepose-opensim-") as tmp:
        trc = Path(tmp) / "trial.trc"
        write_trc(
            trc, MarkerTrial(labels=labels, positions=markers, rate_hz=rate, time_s=time_s, source=str(trc)), units="m"
        )
        ws = osim.SetMarkerWeights()
        for k, label in enumerate(labels):
            ws.cloneAndAppend(osim.MarkerWeight(label, 1.0 if weights is None else float(weights[k])))
        mref = osim.MarkersReference(str(trc), ws)
        state = om.initSystem()
        solver = osim.InverseKinematicsSolver(om, mref, osim.SimTKArrayCoordinateReference(), float("inf"))
        solver.setAccuracy(accuracy)
        cs = om.getCoordinateSet()
        coords = [cs.get(i) for i in range(cs.getSize())]
        order = [c.getName() for c in coords]
        if order != models.opensim_coordinate_names(model):
            raise RuntimeError(f"OpenSim coordinate order {order} is not the generated one")
        v = np.empty((len(time_s), len(coords)))
        t0 = time.perf_counter()
        state.setTime(float(time_s[0]))
        solver.assemble(state)
        for k, tk in enumerate(time_s):
            state.setTime(float(tk))
            solver.track(state)
            v[k] = [c.getValue(state) for c in coords]
        solve_s = time.perf_counter() - t0
    return _result(name, model, v, "opensim", markers, solve_s, options)


def opensim_ik(
    model: Model, markers: Array, time_s: Array, options: gom.GomOptions = gom.GomOptions()
) -> Reconstruction:
    """OpenSim IK with equal marker weights at its default accuracy."""
    return _opensim(model, markers, time_s, None, OPENSIM_DEFAULT_ACCURACY, "opensim_ik", options)


def opensim_ik_w(
    model: Model, markers: Array, time_s: Array, options: gom.GomOptions = gom.GomOptions()
) -> Reconstruction:
    """OpenSim IK with GOM's marker weights W_i = 1/e_i, tight accuracy: GOM's objective."""
    _, w, _ = gom.start(model, markers, options)
    if not np.allclose(w, w[:1]):
        raise InputError(
            None,
            "GomOptions.weighting",
            "opensim_ik_w takes one weight per marker over the trial, so it needs GOM's trial_mean or equal weighting",
        )
    return _opensim(model, markers, time_s, w[0], OPENSIM_MATCHED_ACCURACY, "opensim_ik_w", options)


def _biorbd_model(model: Model, tmp: str) -> Any:
    biorbd = require("biorbd")
    path = Path(tmp) / "model.bioMod"
    models.write_biomod(model, path)

    saved = locale.setlocale(locale.LC_ALL)
    try:
        bm = biorbd.Model(str(path))
    finally:  # biorbd's reader sets the process's locale to "C" (and with it Python's default text encoding to ASCII)
        locale.setlocale(locale.LC_ALL, saved)
    names = [bm.markerNames()[i].to_string() for i in range(bm.nbMarkers())]
    if tuple(names) != model.marker_labels:
        raise RuntimeError(f"biorbd marker order {names} is not the model's")
    return biorbd, bm


def biorbd_lsq(
    model: Model, markers: Array, time_s: Array, options: gom.GomOptions = gom.GomOptions()
) -> Reconstruction:
    """``biorbd.InverseKinematics``: per-frame least squares (its default ``solve()``)."""
    with tempfile.TemporaryDirectory(prefix="bonepose-biorbd-") as tmp:
        biorbd, bm = _biorbd_model(model, tmp)
        ik = biorbd.InverseKinematics(bm, np.ascontiguousarray(markers.transpose(2, 1, 0)))
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):  # it prints "Frame k/N" every 100 frames
            q = ik.solve()
        solve_s = time.perf_counter() - t0
        ok = np.array([bool(s.success) for s in ik.list_sol])
    return _result("biorbd_lsq", model, np.asarray(q).T, "biorbd", markers, solve_s, options, ok)


def biorbd_ekf(
    model: Model, markers: Array, time_s: Array, options: gom.GomOptions = gom.GomOptions()
) -> Reconstruction:
    """``biorbd.KalmanReconsMarkers`` at the trial's rate: one filter step per frame."""
    if not np.all(np.isfinite(markers)):
        raise InputError("trial", "markers", "biorbd_ekf is run on complete trials only (a gap was found)")
    rate = 1.0 / float(np.median(np.diff(time_s))) if len(time_s) > 1 else 1.0
    with tempfile.TemporaryDirectory(prefix="bonepose-biorbd-") as tmp:
        biorbd, bm = _biorbd_model(model, tmp)
        kal = biorbd.KalmanReconsMarkers(bm, biorbd.KalmanParam(rate))
        Q = biorbd.GeneralizedCoordinates(bm)
        Qd = biorbd.GeneralizedVelocity(bm)
        Qdd = biorbd.GeneralizedAcceleration(bm)
        flat = np.ascontiguousarray(markers.reshape(len(markers), -1))
        v = np.empty((len(markers), bm.nbQ()))
        t0 = time.perf_counter()
        for k in range(len(markers)):
            kal.reconstructFrame(bm, flat[k], Q, Qd, Qdd)
            v[k] = Q.to_array()
        solve_s = time.perf_counter() - t0
    return _result("biorbd_ekf", model, v, "biorbd", markers, solve_s, options)


PEERS: dict[str, Callable[[Model, Array, Array, gom.GomOptions], Reconstruction]] = {
    "opensim_ik": opensim_ik,
    "opensim_ik_w": opensim_ik_w,
    "biorbd_lsq": biorbd_lsq,
    "biorbd_ekf": biorbd_ekf,
}


def reconstruct_peer(
    name: str, model: Model, markers: Array, time_s: Array, options: gom.GomOptions = gom.GomOptions()
) -> Reconstruction:
    """Run the named peer on (N, M, 3) markers (m) at times ``time_s`` (s).

    ``options`` are GOM's: the peer's ``cost`` is Eq. (3) with the weights
    they give, and ``opensim_ik_w`` tracks with those weights, so that the
    peers are held against GOM's own objective.
    """
    if name not in PEERS:
        raise ValueError(f"unknown peer {name!r}; expected one of {', '.join(PEERS)}")
    models.check_supported(model)
    return PEERS[name](model, markers, time_s, options)
