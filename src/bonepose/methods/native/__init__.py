"""The compiled kernels in C (``kernels.c``): GOM's iteration and SOM's fit, loaded through ctypes.

The same algorithms, step for step, as the Numba kernels
(:mod:`bonepose.methods.gom.kernel`, :mod:`bonepose.methods.som_kernel`),
which stay as the fallback. What the C library changes is the start-up: it
loads in milliseconds, where Numba's import and first use of its cache cost
about a second in every process (every ``bonepose reconstruct``, every
workflow job). ctypes releases the GIL during a call, so threads solve chunks
side by side (:func:`bonepose.methods.gom.reconstruct_parallel`).

The library is built by the C compiler (``$CC``, else ``cc``) once per
source, compiler and architecture, into ``__pycache__`` beside this module (or
``$BONEPOSE_CACHE_DIR``, or ``~/.cache/bonepose`` where the package is
read-only); ``make env`` builds it (``python -m bonepose.methods.warm``). A process
that finds no library builds it, saying so (about a second). Where no
compiler is found or the build fails, :func:`library` is None and the
solver takes Numba's kernel, else numpy's. ``BONEPOSE_NATIVE=0`` turns the
C kernels off.

Compiled with ``-O3 -ffp-contract=off``: no fused multiply-adds, so every
operation rounds as in the Numba kernel, and the two give the same bits (a
test pins it). GOM's iteration solves several frames at once, one per lane
of a vector (each lane doing the one-frame kernel's operations in its
order): two at a time for the architecture's baseline, and, on x86-64, four
at a time in a second copy compiled for AVX2, which the library takes where
the CPU has AVX2 (:func:`lanes`). The two copies are compiled side by side
and linked into one library, so one build serves a cluster whose machines
differ. Measured alternately in one process on the paper's 940 frames,
against the one-frame C kernel of before: 1.5x two at a time, 2.4x four at
a time with AVX2 (eight at a time was slower: 0.6x).
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import DTypeLike, NDArray

from bonepose._shared.cachedir import cache_dir

__all__ = [
    "library",
    "available",
    "compiled_backend",
    "library_path",
    "build",
    "build_single",
    "load",
    "lanes",
    "lane_counts",
    "solve_frames",
    "segment_fits",
    "BUILD_SECONDS",
]

SOURCE = Path(__file__).with_name("kernels.c")
FLAGS = ("-O3", "-ffp-contract=off", "-fno-math-errno", "-fPIC", "-std=c99")
#: The second copy of GOM's iteration on x86-64: four frames at a time, for CPUs with AVX2.
AVX2_FLAGS = ("-mavx2", "-DBP_LANES=4", "-DBP_VARIANT_ONLY")
ABI_VERSION = 2
#: About how long the build takes (s), for the message that announces it.
BUILD_SECONDS = 4

_log = logging.getLogger(__name__)
_lib: ctypes.CDLL | None = None
_tried = False

_i64 = ctypes.c_int64
_ptr = ctypes.c_void_p
_dbl = ctypes.c_double


def _compiler() -> str | None:
    cc = os.environ.get("CC") or "cc"
    return shutil.which(cc.split()[0]) and cc


def _keyed_path(source: Path, stem: str, flags: tuple[str, ...], cc: str | None) -> Path:
    """Where the library ``stem`` built from ``source`` by this compiler, these flags and architecture is kept."""
    key = hashlib.sha256()
    for part in (
        source.read_bytes(),
        (cc or _compiler() or "").encode(),
        " ".join(flags).encode(),
        platform.machine().encode(),
        sys.platform.encode(),
    ):
        key.update(part)
        key.update(b"\0")
    suffix = ".dll" if sys.platform == "win32" else ".dylib" if sys.platform == "darwin" else ".so"
    return cache_dir(source.parent) / f"{stem}-{key.hexdigest()[:16]}{suffix}"


def library_path(cc: str | None = None) -> Path:
    """Where the library for this source, compiler and architecture is (or would be) kept."""
    return _keyed_path(SOURCE, "bonepose_kernels", FLAGS + AVX2_FLAGS, cc)


def _built(
    out: Path, stem: str, source: Path, compile_into: Callable[[Path], bool], what: str, announce: bool
) -> Path | None:
    """``out``, built by ``compile_into`` if it is not there (atomically: concurrent builds are safe); None on failure.
    Older builds of ``stem`` in the source's own cache folder go (they are of older sources)."""
    if out.exists():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    if announce:
        _log.info("compiling %s (once, about %d s; later runs load them)", what, BUILD_SECONDS)
    fd, tmp = tempfile.mkstemp(prefix=out.stem + ".", suffix=out.suffix + ".tmp", dir=out.parent)
    os.close(fd)
    try:
        if not compile_into(Path(tmp)):
            return None
        os.replace(tmp, out)
        if out.parent == source.parent / "__pycache__":
            for stale in out.parent.glob(f"{stem}-*"):
                if stale != out and not stale.name.endswith(".tmp"):
                    stale.unlink(missing_ok=True)
        return out
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def build(announce: bool = True) -> Path | None:
    """Build the library if it is not there (atomically: concurrent builds are safe); its path, or None without a compiler."""
    cc = _compiler()
    if cc is None:
        _log.debug("no C compiler (%s): the C kernels are not built", os.environ.get("CC") or "cc")
        return None
    return _built(
        library_path(cc),
        "bonepose_kernels",
        SOURCE,
        lambda tmp: _compile(cc.split(), tmp),
        "the solver's C kernels",
        announce,
    )


def build_single(source: Path, stem: str, what: str, announce: bool = True) -> Path | None:
    """Build (once, cached as :func:`build` caches GOM's) the one-source library ``stem`` from ``source`` with
    :data:`FLAGS`; its path, or None without a compiler or where the build fails."""
    cc = _compiler()
    if cc is None:
        return None

    def compile_into(tmp: Path) -> bool:
        r = subprocess.run(
            [*cc.split(), *FLAGS, "-shared", "-o", str(tmp), str(source), "-lm"],
            capture_output=True,
            text=True,
            check=False,
        )
        if r.returncode != 0:
            _log.debug("building %s failed: %s", what, r.stderr.strip()[:500])
        return r.returncode == 0

    return _built(_keyed_path(source, stem, FLAGS, cc), stem, source, compile_into, what, announce)


def _x86_64() -> bool:
    return platform.machine().lower() in ("x86_64", "amd64")


def _compile(cc: list[str], out: Path) -> bool:
    """Compile and link the library into ``out``: on x86-64 the baseline object and the AVX2 copy side by side."""

    def failed(r: subprocess.CompletedProcess | subprocess.Popen, err: str) -> bool:
        if r.returncode != 0:
            _log.debug("building the C kernels failed: %s", err.strip()[:500])
        return r.returncode != 0

    if _x86_64():
        with tempfile.TemporaryDirectory(prefix=out.stem + ".", dir=out.parent) as d:
            base, wide = Path(d) / "base.o", Path(d) / "avx2.o"
            jobs = [
                [*cc, *FLAGS, "-DBP_WITH_AVX2", "-c", str(SOURCE), "-o", str(base)],
                [*cc, *FLAGS, *AVX2_FLAGS, "-c", str(SOURCE), "-o", str(wide)],
            ]
            procs = [subprocess.Popen(j, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) for j in jobs]
            errs = [pr.communicate()[1] for pr in procs]
            if not any(failed(pr, e) for pr, e in zip(procs, errs, strict=True)):
                r = subprocess.run(
                    [*cc, "-shared", "-o", str(out), str(base), str(wide), "-lm"],
                    capture_output=True,
                    text=True,
                    check=False,
                )
                return not failed(r, r.stderr)
            _log.debug("the AVX2 copy of the C kernels could not be built: building the baseline alone")
    r = subprocess.run(
        [*cc, *FLAGS, "-shared", "-o", str(out), str(SOURCE), "-lm"], capture_output=True, text=True, check=False
    )
    return not failed(r, r.stderr)


def load(build_library: Callable[[], Path | None], abi_symbol: str, abi: int, what: str) -> ctypes.CDLL | None:
    """The library ``build_library`` builds (or finds), loaded, if its ``abi_symbol()`` returns ``abi``; None where
    there is no compiler, the build or the load fails, the ABI differs, or ``BONEPOSE_NATIVE=0``."""
    if os.environ.get("BONEPOSE_NATIVE", "1") == "0":
        return None
    try:
        path = build_library()
        if path is None:
            return None
        lib = ctypes.CDLL(str(path))
    except OSError as e:
        _log.debug("loading %s failed: %s", what, e)
        return None
    return lib if getattr(lib, abi_symbol)() == abi else None


def library() -> ctypes.CDLL | None:
    """The loaded library, built first if needed; None where it cannot be had or ``BONEPOSE_NATIVE=0``."""
    global _lib, _tried
    if _tried:
        return _lib
    _tried = True
    lib = load(build, "bp_abi_version", ABI_VERSION, "the C kernels")
    if lib is None:
        return None
    for name in ("bp_gom_solve_frames", "bp_gom_solve_lanes2", "bp_gom_solve_lanes4"):
        if hasattr(lib, name):
            getattr(lib, name).restype = ctypes.c_int
            getattr(lib, name).argtypes = (
                [_i64, _i64, _i64] + [_ptr] * 4 + [_ptr] * 5 + [_ptr] * 3 + [_i64, _dbl, _dbl, _dbl] + [_ptr] * 4
            )
    lib.bp_som_segment_fits.restype = ctypes.c_int
    lib.bp_som_segment_fits.argtypes = [_i64, _i64, _i64] + [_ptr] * 7
    _lib = lib
    return lib


def available() -> bool:
    """True where the C kernels run (built or buildable here, not turned off)."""
    return library() is not None


def compiled_backend(backend: str, *, strict: bool = True) -> str | None:
    """Which compiled kernels serve GOM's ``backend``: ``"c"``, ``"numba"``, or None (numpy).

    ``"auto"`` takes C where it is available, else Numba where it is
    importable (Numba is not imported where C serves). Where ``backend``
    names a kernel that is not available here, ``strict`` raises
    RuntimeError, else it is None.
    """
    if backend in ("auto", "c"):
        if available():
            return "c"
        if backend == "c" and strict:
            raise RuntimeError(
                "the C GOM backend is not available (no C compiler, the build failed, or BONEPOSE_NATIVE=0)"
            )
    if backend in ("auto", "numba"):
        from bonepose.methods.jit import compiled  # Numba on first use, where the C library is not built

        if compiled():
            return "numba"
        if backend == "numba" and strict:
            raise RuntimeError("the numba GOM backend is not available (Numba not importable, or BONEPOSE_NUMBA=0)")
    return None


def _c(a: NDArray, dtype: DTypeLike) -> NDArray:
    return np.ascontiguousarray(a, dtype=dtype)


def _call(status: int) -> None:
    if status != 0:
        raise MemoryError("the C kernel could not allocate its scratch memory")


def lanes() -> int:
    """How many frames GOM's C iteration solves at a time on this CPU (4 with AVX2 on x86-64, else 2)."""
    lib = library()
    assert lib is not None, "the C kernels are not available"
    return int(lib.bp_gom_lanes())


def lane_counts() -> tuple[int, ...]:
    """The frames-at-a-time copies of GOM's C iteration that run on this CPU: (2,), or (2, 4)."""
    return (2, 4) if lanes() == 4 else (2,)


def solve_frames(
    markers: NDArray,
    weights: NDArray,
    R0: NDArray,
    p0: NDArray,
    parent: NDArray,
    jc: NDArray,
    axes: NDArray,
    naxes: NDArray,
    col: NDArray,
    anc: NDArray,
    seg_of: NDArray,
    local: NDArray,
    max_iter: int,
    xtol: float,
    gtol: float,
    noise_eps: float,
    lanes: int | None = None,
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray, NDArray]:
    """:func:`bonepose.methods.gom.kernel.solve_frames` in C: the same arguments and returns.

    ``lanes`` picks the copy (one of :func:`lane_counts`); None takes the widest this CPU runs.
    """
    lib = library()
    assert lib is not None, "the C kernels are not available"
    assert lanes is None or lanes in lane_counts(), (
        f"no copy of the C kernel solves {lanes} frames at a time on this CPU"
    )
    entry = lib.bp_gom_solve_frames if lanes is None else getattr(lib, f"bp_gom_solve_lanes{lanes}")
    y, w = _c(markers, np.float64), _c(weights, np.float64)
    N, M = y.shape[0], y.shape[1]
    parent = _c(parent, np.int64)
    S = parent.shape[0]
    R = np.array(R0, dtype=np.float64, order="C", copy=True)
    p = np.array(p0, dtype=np.float64, order="C", copy=True)
    conv = np.zeros(N, dtype=np.bool_)
    nit = np.zeros(N, dtype=np.int64)
    cost = np.empty(N)
    init = np.empty(N)
    args = [
        _c(jc, np.float64),
        _c(axes, np.float64),
        _c(naxes, np.int64),
        _c(col, np.int64),
        _c(anc, np.bool_),
        _c(seg_of, np.int64),
        _c(local, np.float64),
    ]
    _call(
        entry(
            N,
            S,
            M,
            y.ctypes.data,
            w.ctypes.data,
            R.ctypes.data,
            p.ctypes.data,
            parent.ctypes.data,
            *(a.ctypes.data for a in args),
            int(max_iter),
            float(xtol),
            float(gtol),
            float(noise_eps),
            conv.ctypes.data,
            nit.ctypes.data,
            cost.ctypes.data,
            init.ctypes.data,
        )  # fmt: skip
    )
    return R, p, conv, nit, cost, init


def segment_fits(markers: NDArray, local: NDArray, first: NDArray, count: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """:func:`bonepose.methods.som_kernel.segment_fits` in C: R (N, S, 3, 3), p (N, S, 3), e (N, S) in m²."""
    lib = library()
    assert lib is not None, "the C kernels are not available"
    y, loc = _c(markers, np.float64), _c(local, np.float64)
    first, count = _c(first, np.int64), _c(count, np.int64)
    N, M, S = y.shape[0], y.shape[1], first.shape[0]
    R = np.empty((N, S, 3, 3))
    p = np.empty((N, S, 3))
    e = np.empty((N, S))
    _call(
        lib.bp_som_segment_fits(
            N,
            S,
            M,
            y.ctypes.data,
            loc.ctypes.data,
            first.ctypes.data,
            count.ctypes.data,
            R.ctypes.data,
            p.ctypes.data,
            e.ctypes.data,
        )
    )
    return R, p, e
