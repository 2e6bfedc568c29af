"""Writers that run beside the solve, in a child process forked before it.

A short trial's kinematics figure and recording cost more than its solve:
mostly the imports of matplotlib and rerun, then the drawing. A
:class:`SideJob` forks a child at once; the child imports what its writer
needs while the parent reads, calibrates and solves, then takes its work
(a module-level function by name, and its arguments, pickled) through a pipe, runs
it, and reports back. The parent goes on with the other outputs and
:meth:`SideJob.wait` raises the child's error as its own. On two cores the
figure, the recording and the rest are written side by side, and each
process holds only its own libraries (peak memory is the largest of them).

Where ``os.fork`` is missing (Windows), with ``fork=False`` or with
``BONEPOSE_SIDE_JOBS=0``, a side job runs its work in the calling process at
:meth:`SideJob.submit`: the same function on the same arguments, so the
same bytes.

The child ignores Ctrl-C (the parent catches it and stops the child), dies
with its parent on Linux (a SIGKILLed run leaves no writer behind), and
ends by ``os._exit``, so it never runs the parent's clean-up or flushes its
buffers. Fork only from a process without threads of its own (the command
line): a child forked while another thread holds a lock can hang.
"""

from __future__ import annotations

import ctypes
import importlib
import os
import pickle
import signal
import sys
import threading
import traceback
from collections.abc import Callable
from typing import Any

__all__ = ["SideJob", "side_jobs_enabled"]

_PR_SET_PDEATHSIG = 1


def side_jobs_enabled() -> bool:
    """Whether side jobs fork (``os.fork`` exists and ``BONEPOSE_SIDE_JOBS`` is not ``0``)."""
    return hasattr(os, "fork") and os.environ.get("BONEPOSE_SIDE_JOBS", "1") != "0"


def _resolve(target: str) -> Callable[..., Any]:
    module, _, name = target.partition(":")
    return getattr(importlib.import_module(module), name)


def _read_all(fd: int) -> bytes:
    chunks: list[bytes] = []
    while True:
        b = os.read(fd, 1 << 20)
        if not b:
            return b"".join(chunks)
        chunks.append(b)


def _write_all(fd: int, data: bytes) -> None:
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view) :]
    except BrokenPipeError:  # the child died; wait() reports it
        pass
    finally:
        os.close(fd)


def _die_with_parent() -> None:
    """Linux: SIGKILL this process when its parent dies (a SIGKILLed run leaves no writer behind)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass


def _child(imports: tuple[str, ...], work_fd: int, done_fd: int, parent: int) -> None:
    _die_with_parent()
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    status = 0
    try:
        for name in imports:
            importlib.import_module(name)
        data = _read_all(work_fd)
        if data:
            target, args, kwargs = pickle.loads(data)
            _resolve(target)(*args, **kwargs)
        reply = b""
    except BaseException as e:  # noqa: BLE001 - every failure goes back to the parent
        status = 1
        e.add_note("raised in a side job's process:\n" + "".join(traceback.format_exception(e)))
        try:
            reply = pickle.dumps(e)
            pickle.loads(reply)
        except Exception:  # noqa: BLE001 - an exception that does not survive pickling goes back as its text
            reply = pickle.dumps(RuntimeError(f"{type(e).__name__}: {e}"))
    try:
        _write_all(done_fd, reply)
    finally:
        os._exit(status)


class SideJob:
    """One writer in a child process forked now, which first imports ``imports`` (module names).

    Use: ``job = SideJob("figure", ("matplotlib.pyplot",))``; later
    ``job.submit("package.module:function", *args)``; then ``job.wait()`` before the outputs are
    committed, or ``job.cancel()`` when the run stops.

    Examples
    --------
    >>> job = SideJob("a note", ("json",))
    >>> job.submit("bonepose._shared.atomic:atomic_write_text", tmp + "note.txt", "from the side job")
    >>> job.wait()
    >>> open(tmp + "note.txt").read()
    'from the side job'
    """

    def __init__(self, name: str, imports: tuple[str, ...] = (), *, fork: bool = True) -> None:
        self.name = name
        self.pid: int | None = None
        self._writer: threading.Thread | None = None
        self._done_fd: int | None = None
        self._work_fd: int | None = None
        self._finished = False
        if not (fork and side_jobs_enabled()):
            return
        work_r, work_w = os.pipe()
        done_r, done_w = os.pipe()
        for stream in (sys.stdout, sys.stderr):
            stream.flush()
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:  # the child
            os.close(work_w)
            os.close(done_r)
            _child(imports, work_r, done_w, parent)
        os.close(work_r)
        os.close(done_w)
        self.pid, self._work_fd, self._done_fd = pid, work_w, done_r

    def submit(self, target: str, *args: Any, **kwargs: Any) -> None:
        """Give the child its work: the function ``target`` (``"module:name"``, imported there, not here) on the arguments (picklable)."""
        if self.pid is None:
            _resolve(target)(*args, **kwargs)
            self._finished = True
            return
        assert self._work_fd is not None and self._writer is None, "a side job takes one piece of work"
        data = pickle.dumps((target, args, kwargs), protocol=pickle.HIGHEST_PROTOCOL)
        fd, self._work_fd = self._work_fd, None
        # the child reads once its imports are done: write from a thread so that the parent goes on
        self._writer = threading.Thread(target=_write_all, args=(fd, data), daemon=True)
        self._writer.start()

    def wait(self) -> None:
        """Wait for the child; raise its error (an InputError or OSError as it was raised there)."""
        if self.pid is None or self._finished:
            self._finished = True
            return
        if self._work_fd is not None:  # never given work: the child ends on the closed pipe
            os.close(self._work_fd)
            self._work_fd = None
        assert self._done_fd is not None
        reply = _read_all(self._done_fd)
        os.close(self._done_fd)
        self._done_fd = None
        if self._writer is not None:
            self._writer.join()
        _, status = os.waitpid(self.pid, 0)
        self._finished = True
        if reply:
            raise pickle.loads(reply)
        if status:
            raise RuntimeError(f"the {self.name}'s writer process ended abnormally (wait status {status})")

    def cancel(self) -> None:
        """Stop the child (if it still runs) and reap it."""
        if self.pid is None or self._finished:
            return
        self._finished = True
        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        os.waitpid(self.pid, 0)
        for fd in (self._work_fd, self._done_fd):
            if fd is not None:
                os.close(fd)
        self._work_fd = self._done_fd = None
        if self._writer is not None:
            self._writer.join()
