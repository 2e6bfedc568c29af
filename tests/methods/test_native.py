"""The C kernels (bonepose.methods.native): Numba's algorithms bit for bit, built once, and never required."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bonepose.methods import gom, native, som_kernel
from bonepose.methods.gom import GomOptions, kernel
from bonepose.methods.gom.solver import kernel_arguments
from bonepose.model import HingeJoint

ROOT = Path(__file__).resolve().parents[2]
RES = ROOT / "resources" / "opensim_subject01"

pytestmark = pytest.mark.skipif(
    not (native.available() and kernel.compiled()), reason="needs both the C kernels (a C compiler) and Numba"
)

#: The copies of GOM's C iteration this CPU runs: two frames at a time, and four with AVX2.
LANES = native.lane_counts() if native.available() else (2,)


def _kernel_args(model, markers):
    q0, w, _ = gom.start(model, markers, GomOptions(backend="numpy"))
    return kernel_arguments(gom.Problem(model), markers, q0, w)


def _subject01(feet: str | None):
    from bonepose.calibration.static import calibrate
    from bonepose.io.markermap import load_markermap
    from bonepose.io.trc import read_trc

    m = calibrate(
        read_trc(RES / "subject01_static.trc"),
        load_markermap(ROOT / "src/bonepose/data/markermaps/opensim_gait2354.yaml"),
        ("right", "left"),
        feet=feet,
    )
    return m, read_trc(RES / "subject01_walk1.trc").select(list(m.marker_labels))


@pytest.mark.parametrize("lanes", LANES)
@pytest.mark.parametrize("feet", [None, "ball", "hinge"])
def test_gom_kernel_gives_numbas_bits_on_both_legs(feet, lanes):
    """subject01's walk on both legs (5 segments), with ball feet (7) and with hinge ankles (the generic path): C's bits are Numba's."""
    model, markers = _subject01(feet)
    args = _kernel_args(model, markers)
    for u, v in zip(kernel.solve_frames(*args), native.solve_frames(*args, lanes=lanes), strict=True):
        np.testing.assert_array_equal(u, v)


@pytest.mark.parametrize("lanes", LANES)
@pytest.mark.parametrize("max_iter", [50, 3, 1, 0])
def test_frames_solved_side_by_side_keep_their_own_bits(model, trials, lanes, max_iter):
    """Frames share the vector lanes but not their results: any number of frames (fewer than the lanes, not a multiple of them),
    frames that stop early (a start that is not finite, the iteration cap) beside frames that go on, markers missing in one
    lane and seen in the next, a frame whose markers are all missing. Each frame gets Numba's one-frame bits, and the same bits
    alone as among the others."""
    markers = np.concatenate([t.markers for t in trials[:2]])[:23].copy()
    markers[3:9, 1] = np.nan  # in some lanes and not in others
    markers[11] = np.nan  # nothing seen
    markers[4:6, 5:9] = np.nan
    args = list(_kernel_args(model, markers))
    args[2] = args[2].copy()
    args[2][[2, 7, 8, 15]] = np.nan  # starts that are not finite
    args[12] = max_iter
    whole = native.solve_frames(*args, lanes=lanes)
    for u, v in zip(kernel.solve_frames(*args), whole, strict=True):
        np.testing.assert_array_equal(u, v)
    for n in (1, 2, 3, 5):
        part = [a[:n] if i < 4 else a for i, a in enumerate(args)]
        for u, v in zip(native.solve_frames(*part, lanes=lanes), whole, strict=True):
            np.testing.assert_array_equal(u, v[:n])
    assert whole[3].max() <= max_iter and not whole[2][[2, 7, 8, 15]].any() and not whole[3][[2, 7, 8, 15]].any()
    assert whole[2][[0, 1, 3, 4, 11]].all() == (max_iter == 50)  # frame 11 sees nothing: its cost is 0 at once


@pytest.mark.parametrize("lanes", LANES)
def test_gom_kernel_gives_numbas_bits(model, trials, lanes):
    """Every output of GOM's C kernel equals Numba's exactly: a ball-joint chain, a hinge knee (one axis), missing markers,
    a start that is not finite (left as it is, 0 iterations)."""
    hinge = model.with_joint("shank_r", HingeJoint(axis=(0.3, 0.2, 0.9)))
    gappy = trials[3].markers.copy()
    gappy[10:20, 2] = np.nan
    for m, markers in (
        (model, np.concatenate([t.markers for t in trials[:4]])),
        (hinge, trials[1].markers),
        (model, gappy),
    ):
        args = _kernel_args(m, markers)
        if m is model and markers is gappy:
            args[2][5] = np.nan
        a, b = kernel.solve_frames(*args), native.solve_frames(*args, lanes=lanes)
        for name, u, v in zip(("R", "p", "converged", "iterations", "cost", "initial_cost"), a, b, strict=True):
            assert u.dtype == v.dtype and u.shape == v.shape, name
            np.testing.assert_array_equal(u, v, err_msg=name)
    assert not b[2][5] and b[3][5] == 0


def test_som_fit_gives_numbas_bits(model, trials):
    """SOM's QCP in C equals Numba's exactly, also for a collinear cluster (NaN where its fit is undefined, in both alike)."""
    y = np.concatenate([t.markers for t in trials[:3]])
    counts = np.array([len(s.markers) for s in model.segments], dtype=np.int64)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    local = np.ascontiguousarray(model.marker_local).copy()
    for loc in (local, np.concatenate([np.linspace(0, 1, counts[0])[:, None] * [[1.0, 2.0, 3.0]], local[counts[0] :]])):
        a = som_kernel.segment_fits(np.ascontiguousarray(y), np.ascontiguousarray(loc), first, counts)
        b = native.segment_fits(y, loc, first, counts)
        for u, v in zip(a, b, strict=True):
            np.testing.assert_array_equal(u, v)  # NaN where NaN
    assert np.isfinite(b[2][:, 1:]).all()


def test_reconstruct_is_the_same_by_either_kernel(model, trials):
    """Through the whole of gom.reconstruct (start, weights, solve): backend c and backend numba, the same poses and flags."""
    a = gom.reconstruct(model, trials[2].markers, GomOptions(backend="c"))
    b = gom.reconstruct(model, trials[2].markers, GomOptions(backend="numba"))
    np.testing.assert_array_equal(a.poses.R, b.poses.R)
    np.testing.assert_array_equal(a.poses.p, b.poses.p)
    np.testing.assert_array_equal(a.iterations, b.iterations)


def _python(code: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={**os.environ, **env},
        timeout=300,
        check=False,
    )


@pytest.mark.slow  # a compile (or a whole CLI run on a long trial): the slow tier
def test_a_first_use_builds_the_library_once_and_says_so(tmp_path):
    """An empty cache: the first process builds the library (saying so on the log), leaves one file and no partial one;
    the next loads it silently. Two processes racing on an empty cache both get a working library."""
    code = (
        "import logging; logging.basicConfig(level=logging.INFO, format='%(message)s')\n"
        "from bonepose.methods import native\nassert native.available()\nprint(native.library_path())"
    )
    first = _python(code, BONEPOSE_CACHE_DIR=str(tmp_path / "a"))
    assert first.returncode == 0, first.stderr
    assert "compiling the solver's C kernels (once" in first.stderr
    assert [p.name for p in (tmp_path / "a").iterdir()] == [Path(first.stdout.strip()).name]
    second = _python(code, BONEPOSE_CACHE_DIR=str(tmp_path / "a"))
    assert second.returncode == 0 and "compiling" not in second.stderr
    racers = [
        subprocess.Popen(
            [sys.executable, "-c", code],
            env={**os.environ, "BONEPOSE_CACHE_DIR": str(tmp_path / "b")},
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        for _ in range(2)
    ]
    assert all(p.wait(timeout=300) == 0 for p in racers)
    assert len(list((tmp_path / "b").iterdir())) == 1


@pytest.mark.parametrize(
    "env",
    [{"CC": "/nonexistent/cc"}, {"CC": "false"}, {"BONEPOSE_NATIVE": "0"}],
    ids=["no compiler", "failing compiler", "turned off"],
)
def test_without_the_library_gom_runs_on_numba(tmp_path, env):
    """No compiler, a compiler that fails, or BONEPOSE_NATIVE=0: no library, no error, and GOM's answer is Numba's."""
    code = (
        "import numpy as np, bonepose.methods.warm as w\nfrom bonepose.methods import native\nassert not native.available()\n"
        "from bonepose.methods.gom import solver\nassert solver.compiled_kernel('auto').__module__ == 'bonepose.methods.gom.kernel'\n"
        "try:\n    solver.compiled_kernel('c')\nexcept RuntimeError as e:\n    print(e)\n"
    )
    r = _python(code, BONEPOSE_CACHE_DIR=str(tmp_path), **env)
    assert r.returncode == 0, r.stderr
    assert "the C GOM backend is not available" in r.stdout
    assert not any(tmp_path.iterdir())


def test_the_tables_alone_import_no_numba_rerun_matplotlib_or_pandas(tmp_path):
    """With the C kernels, a whole `bonepose reconstruct --no-report --no-recording` imports none of Numba, rerun, matplotlib and pandas
    (each costs about a second to import, Numba another to first use)."""
    out = tmp_path / "out"
    code = (
        "import sys\nfrom bonepose.cli import main\n"
        f"rc = main(['reconstruct', '--static', {str(RES / 'subject01_static.trc')!r}, '--trial', {str(RES / 'subject01_walk1.trc')!r}, "
        f"'--markers', {str(ROOT / 'src/bonepose/data/markermaps/opensim_gait2354.yaml')!r}, '--no-report', '--no-recording', '--out', {str(out)!r}])\n"
        "assert rc == 0, rc\nprint(sorted(m for m in sys.modules if m.split('.')[0] in ('numba', 'llvmlite', 'rerun', 'matplotlib', 'pandas')))"
    )
    r = _python(code, BONEPOSE_SIDE_JOBS="0")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"
    assert (out / "angles.csv").exists() and not (out / "recording.rrd").exists()
