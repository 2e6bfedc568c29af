"""OpenSim's inverse kinematics solved to its optimum: analytic truths, and OpenSim 4.6's converged answer (the peers
extra) on the shipped Gait2354 subject and, with the corpus, a scaled Rajagopal model."""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import numpy as np
import pytest

from bonepose.io.trc import read_trc
from bonepose.io.trial import MarkerTrial
from bonepose.osim.ik import IKTasks, frames_in_range, solve_ik
from bonepose.osim.kinematics import marker_jacobian, marker_positions
from bonepose.osim.model import read_osim
from bonepose.osim.setup import read_ik_setup
from helpers import CORPUS, S01, needs_corpus

MODEL = S01 / "subject01_simbody.osim"
SETUP = S01 / "subject01_Setup_IK.xml"
WALK = S01 / "subject01_walk1.trc"


def _trial_from(model, q: np.ndarray, noise: float = 0.0, seed: int = 0) -> MarkerTrial:
    x = marker_positions(model, q)
    x = x + np.random.default_rng(seed).normal(scale=noise, size=x.shape)
    n = len(q)
    return MarkerTrial(tuple(model.marker_names), x, 100.0, np.arange(n) / 100.0)


def _in_units(model, res_q: np.ndarray, names: list[str]) -> np.ndarray:
    """Degrees for rotational coordinates, m for the others (OpenSim's .mot)."""
    k = [model.coordinate_names.index(n) for n in names]
    deg = np.array([model.coordinates[j].motion == "rotational" for j in k])
    return np.where(deg, np.degrees(res_q[:, k]), res_q[:, k])


def test_noise_free_markers_give_the_coordinates_back() -> None:
    """Markers made by the model at known coordinates: IK finds them (the optimum of a zero-residual problem). A
    coordinate that moves no marker (the model's toes) stays where it started, as in OpenSim."""
    model = read_osim(MODEL)
    rng = np.random.default_rng(4)
    q = np.tile(model.default_coordinates(), (5, 1))
    moves = np.abs(marker_jacobian(model, q[:1])[1]).max(axis=(0, 1, 2)) > 0
    for j, c in enumerate(model.coordinates):
        if not c.locked and moves[j]:
            lo, hi = max(c.range[0], -0.6), min(c.range[1], 0.6)
            q[:, j] = rng.uniform(lo, hi, 5)
    q[:, model.coordinate_names.index("pelvis_ty")] += 0.9
    res = solve_ik(model, _trial_from(model, q))
    assert res.converged.all()
    assert np.array_equal(res.undetermined.any(axis=0), ~moves & np.array([not c.locked for c in model.coordinates]))
    assert np.isnan(res.q[:, ~moves & ~np.array([c.locked for c in model.coordinates])]).all()  # the toes: no marker
    assert np.abs(res.q - q)[:, moves].max() < 1e-9
    assert res.marker_rms_m.max() < 1e-10


def test_locked_clamped_tasks_and_missing_markers() -> None:
    model = read_osim(MODEL)
    q = np.tile(model.default_coordinates(), (3, 1))
    q[:, model.coordinate_names.index("pelvis_ty")] = 0.95
    knee = model.coordinate_names.index("knee_angle_r")
    lo = model.coordinates[knee].range[0]
    trial = _trial_from(model, q, noise=0.003)
    trial.positions[1, 5] = np.nan  # a marker missing in one frame
    # a target beyond the clamped knee's range: held at the bound, and said
    hyper = q.copy()
    hyper[:, knee] = lo - 0.3
    far = _trial_from(model, hyper)
    clamped = model.coordinates[knee].clamped
    res = solve_ik(model, far)
    if clamped:
        assert np.allclose(res.q[:, knee], lo) and res.at_bound[:, knee].all()
    res = solve_ik(model, trial)
    assert res.markers_used[1] == res.markers_used[0] - 1 and res.converged.all()
    # a coordinate task pulls its coordinate toward its value; a larger weight pulls harder
    hip = "hip_rotation_r"
    j = model.coordinate_names.index(hip)
    weak = solve_ik(model, trial, IKTasks(coordinates={hip: (0.01, 0.5)}))
    strong = solve_ik(model, trial, IKTasks(coordinates={hip: (100.0, 0.5)}))
    assert abs(res.q[0, j]) < abs(weak.q[0, j] - 0.0) + 0.5
    assert abs(strong.q[0, j] - 0.5) < abs(weak.q[0, j] - 0.5)
    # weight 0 drops a marker
    dropped = solve_ik(model, trial, IKTasks(marker_weights={model.marker_names[0]: 0.0}))
    assert model.marker_names[0] not in dropped.markers


def test_frames_in_range_are_openims_nearest() -> None:
    t = np.round(np.arange(151) / 60.0, 3)  # a TRC's rounded times
    f = frames_in_range(t, (0.5, 2.5))
    assert f[0] == 30 and f[-1] == 150 and len(f) == 121
    assert len(frames_in_range(t, (-np.inf, np.inf))) == 151


def _against_opensim(setup: Path, model_path: Path, trc: Path, frames: int | None) -> None:
    pytest.importorskip("opensim", reason="the peers extra is not installed")
    from bonepose.peers.opensim_ik import opensim_ik

    su = read_ik_setup(setup)
    model = read_osim(model_path)
    trial = read_trc(trc)
    idx = frames_in_range(trial.time_s, su.time_range or (-np.inf, np.inf))
    if frames is not None:  # a shorter range, the same for both
        idx = idx[:frames]
    t0, t1 = float(trial.time_s[idx[0]]), float(trial.time_s[idx[-1]])
    text = setup.read_text(encoding="utf-8")

    text = re.sub(r"<time_range>[^<]*</time_range>", f"<time_range>{t0} {t1}</time_range>", text)
    with tempfile.TemporaryDirectory() as tmp:
        s = Path(tmp) / "setup.xml"
        s.write_text(text, encoding="utf-8")
        ref = opensim_ik(s, model_path, trc)
        default = opensim_ik(s, model_path, trc, accuracy=1e-5)
    res = solve_ik(model, trial, su.tasks, frames=idx)
    assert np.allclose(ref.time_s, trial.time_s[idx], atol=1e-3)
    names = [n for n in model.coordinate_names if n in ref.values]
    ours = _in_units(model, res.q, names)
    theirs = np.stack([ref.values[n] for n in names], axis=1)
    rot = np.array([model.coordinates[model.coordinate_names.index(n)].motion != "translational" for n in names])
    diff = np.abs(ours - theirs)
    assert diff[:, rot].mean(axis=0).max() <= 0.01 and diff[:, rot].max() <= 0.1, diff[:, rot].max()
    assert diff[:, ~rot].max() <= 1e-4  # m
    # the marker cost is never above OpenSim's at its default accuracy
    q_default = np.stack([default.values[n] for n in names], axis=1)
    qd = np.tile(model.default_coordinates(), (len(idx), 1))
    for j, n in enumerate(names):
        k = model.coordinate_names.index(n)
        qd[:, k] = np.radians(q_default[:, j]) if model.coordinates[k].motion == "rotational" else q_default[:, j]
    x = marker_positions(model, model.couple(qd))
    used = [model.marker_names.index(m) for m in res.markers]
    obs = trial.select(res.markers)[idx]
    w = np.array([su.tasks.marker_weights.get(m, 1.0) for m in res.markers])
    sq_default = np.nansum(w * ((x[:, used] - obs) ** 2).sum(axis=2), axis=1)
    assert np.all(res.marker_sq_m2 <= sq_default * (1 + 1e-9))


def test_the_shipped_subject_as_opensim_46_solves_it() -> None:
    """Gait2354 subject01 with its own setup (subtalar and mtp held by tasks), 20 frames."""
    _against_opensim(SETUP, MODEL, WALK, frames=20)


@pytest.mark.slow
@needs_corpus
def test_a_rajagopal_subject_as_opensim_46_solves_it() -> None:
    """The corpus's first scaled Rajagopal model (walker knees, patellofemoral couplers, arms), its own setup."""
    d = CORPUS / "opensim_schreiber2019" / "2014001"
    _against_opensim(
        d / "ik" / "C4_05" / "C4_05_ikSetup.xml",
        d / "scaling" / "2014001_scaledModelAdjusted.osim",
        d / "dynamic" / "2014001_C4_05.trc",
        frames=20,
    )


def test_the_c_and_numba_kernels_give_the_same_bits_and_numpy_the_same_optimum() -> None:
    """The compiled kernels do the same operations in the same order (no fused multiply-adds in the C); the numpy
    path is another algorithm (batched, from the default pose) to the same optimum."""
    from bonepose.osim import native
    from bonepose.osim.ik import numba_available

    model = read_osim(MODEL)
    trial = read_trc(WALK)
    frames = np.arange(30, 45)
    su = read_ik_setup(SETUP)
    ref = solve_ik(model, trial, su.tasks, frames=frames, numpy=True)
    got = {b: solve_ik(model, trial, su.tasks, frames=frames, backend=b) for b in ("c", "numba")
           if (native.available() if b == "c" else numba_available())}  # fmt: skip
    if not got:
        pytest.skip("neither a C compiler nor Numba here")
    for b, r in got.items():
        assert np.abs(r.q - ref.q).max() < 1e-8, b
        assert r.converged.all() and np.allclose(r.marker_rms_m, ref.marker_rms_m, rtol=0, atol=1e-12)
    if len(got) == 2:
        assert np.array_equal(got["c"].q, got["numba"].q)


def test_warm_builds_the_kernels() -> None:
    """``make env``'s step: every available kernel solves the warm-up model (from the caches here: a second)."""
    from bonepose.osim import native
    from bonepose.osim.ik import numba_available
    from bonepose.osim.warm import main, warm

    seconds = warm()
    assert (seconds > 0) == (native.available() or numba_available())
    assert main() == 0
