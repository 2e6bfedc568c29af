"""OpenSim IK's kernel in C (``ik.c``), loaded through ctypes: the Numba kernel's iteration (:mod:`.kernel`), operation
for operation, without Numba's import and cache load in every process (about 0.6 s of a ``bonepose reconstruct
--osim``).

Built once by the C compiler into the package's cache, as GOM's C kernels are
(:func:`bonepose.methods.native.build_single`); ``make env`` builds it. Without a compiler, or with
``BONEPOSE_NATIVE=0``, :func:`available` is False and the IK takes the Numba kernel, else numpy's.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose.methods.native import build_single, load
from bonepose.osim.flat import FlatModel

__all__ = ["SOURCE", "available", "library", "track"]

SOURCE = Path(__file__).with_name("ik.c")
ABI_VERSION = 1

_lib: ctypes.CDLL | None = None
_tried = False

_I64 = ctypes.c_int64
_P = ctypes.c_void_p

_INTS = ("j_parent", "j_child", "j_ax0", "ax_rot", "ax_coord", "ax_fun", "f_kind", "f_off", "f_n", "b_joint",
         "m_body", "c_dep", "c_ind", "c_fun", "free_", "free_of", "task_k")  # fmt: skip
_FLOATS = ("j_pR", "j_pp", "j_cR", "j_cp", "ax_dir", "f_scale", "fp", "m_loc", "c_scale", "w", "qfix", "lo", "hi",
           "task_w", "task_v")  # fmt: skip
_SIZES = ("nj", "na", "nb", "nm", "nc", "nf", "nq", "nt")


class _Model(ctypes.Structure):
    _fields_ = [(n, _I64) for n in _SIZES] + [(n, _P) for n in _INTS] + [(n, _P) for n in _FLOATS]


def library() -> ctypes.CDLL | None:
    """The loaded library, built first if needed; None where it cannot be had or ``BONEPOSE_NATIVE=0``."""
    global _lib, _tried
    if _tried:
        return _lib
    _tried = True
    lib = load(lambda: build_single(SOURCE, "bonepose_ik", "OpenSim IK's C kernel"), "bp_ik_abi_version", ABI_VERSION,
               "OpenSim IK's C kernel")  # fmt: skip
    if lib is None:
        return None
    lib.bp_ik_track.restype = ctypes.c_int
    model_ptr: type = ctypes.POINTER(_Model)
    lib.bp_ik_track.argtypes = [model_ptr, _I64, _P, _P, _I64] + [ctypes.c_double] * 6 + [_P] * 4
    _lib = lib
    return lib


def available() -> bool:
    """True where the C kernel runs (built or buildable here, not turned off)."""
    return library() is not None


def track(
    fm: FlatModel,
    problem: dict[str, NDArray],
    obs: NDArray[np.float64],
    x0: NDArray[np.float64],
    *,
    max_iter: int,
    step_tol: float,
    mu0: float,
    mu_down: float,
    newton_step: float,
    jump: float,
    cost_noise: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """The C kernel over the frames of ``obs`` (N, M, 3); ``problem`` holds ``free_``, ``free_of``, ``task_k`` (int)
    and ``w``, ``qfix``, ``lo``, ``hi``, ``task_w``, ``task_v`` (float). Returns (x (N, nf), the model's markers
    (N, M, 3), iterations (N,), converged (N,))."""
    lib = library()
    assert lib is not None
    keep: list[NDArray] = []  # the arrays the structure points into, alive through the call

    def ptr(a: NDArray, dtype: type) -> int:
        c: NDArray = np.ascontiguousarray(a, dtype=dtype)
        keep.append(c)
        return c.ctypes.data

    source = {**{f: getattr(fm, f) for f in FlatModel.__dataclass_fields__}, **problem}
    n_frames, nm = obs.shape[0], obs.shape[1]
    nf = len(problem["free_"])
    sizes = {
        "nj": len(fm.j_parent),
        "na": len(fm.ax_rot),
        "nb": len(fm.b_joint),
        "nm": nm,
        "nc": len(fm.c_dep),
        "nf": nf,
        "nq": len(problem["qfix"]),
        "nt": len(problem["task_k"]),
    }
    m = _Model(
        **sizes,
        **{n: ptr(source[n], np.int64) for n in _INTS},
        **{n: ptr(source[n], np.float64) for n in _FLOATS},
    )
    out_x = np.empty((n_frames, nf))
    out_xm = np.empty((n_frames, nm, 3))
    out_iter = np.zeros(n_frames, dtype=np.int64)
    out_conv = np.zeros(n_frames, dtype=np.int64)
    status = lib.bp_ik_track(
        ctypes.byref(m), n_frames, ptr(obs, np.float64), ptr(x0, np.float64), max_iter,
        step_tol, mu0, mu_down, newton_step, jump, cost_noise,
        out_x.ctypes.data, out_xm.ctypes.data, out_iter.ctypes.data, out_conv.ctypes.data,
    )  # fmt: skip
    if status != 0:
        raise MemoryError("the IK's C kernel could not allocate its scratch arrays")
    return out_x, out_xm, out_iter, out_conv
