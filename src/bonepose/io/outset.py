"""A set of output files that appears whole or not at all.

:class:`OutputSet` is how ``bonepose reconstruct`` writes into ``--out``:

1. :meth:`OutputSet.check` refuses, before any work, an output folder that
   cannot be written as asked: an empty path, a path below a regular file,
   a symbolic link, an output name taken by a folder or a link, and any
   output path that is one of the run's inputs.
2. :meth:`OutputSet.open` takes an exclusive lock on ``--out`` (a hidden
   lock file beside it, removed at the end), so that a concurrent run into
   the same folder stops with a clear error instead of mixing its files.
3. The files are written into a hidden staging folder beside ``--out``.
4. :meth:`OutputSet.commit` moves the set in: when ``--out`` does not exist
   or holds nothing but an earlier run's outputs, by one atomic exchange of
   the two folders (Linux ``renameat2``), else file by file; then the
   staging folder (with the earlier set) is removed. Either way ``--out``
   ends holding this run's outputs and no other run's: an earlier run's file
   that this run does not write (any name of ``family``, the names every
   bonepose run may write) is removed with the earlier set, and a file that
   is no bonepose output is left as it was.

Anything that stops the run before the commit (an error, Ctrl-C, SIGTERM,
a full disk) removes the staging folder and leaves ``--out`` as it was. A
SIGKILL cannot be caught: it leaves the staging folder behind, hidden, and
the next run into the same ``--out`` removes it.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import os
import shutil
from collections.abc import Iterable
from pathlib import Path

from bonepose.exceptions import InputError

__all__ = ["OutputSet", "normalise_out"]

_STAGING = ".{name}.bonepose-staging-{pid}"
_LOCK = ".{name}.bonepose-lock"
_RENAME_EXCHANGE = 2


def normalise_out(out: str | Path) -> Path:
    """``--out`` as given, with ``..`` and ``.`` folded lexically (``x/y/../../o`` is ``o``), never empty."""
    text = str(out)
    if not text.strip():
        raise InputError(repr(text), "--out", "expected a folder path, got an empty one")
    if "\x00" in text:
        raise InputError(repr(text), "--out", "a path cannot hold a NUL character")
    return Path(os.path.normpath(text))


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2 RENAME_EXCHANGE); False where the system cannot."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd = -100
    r = fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE)
    if r == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


class OutputSet:
    """The files ``names`` of one run, written into ``out`` together (see the module)."""

    def __init__(self, out: str | Path, names: Iterable[str], family: Iterable[str] = ()) -> None:
        self.out = normalise_out(out)
        self.names = tuple(names)
        #: every name a bonepose run may write into such a folder: an earlier run's that this one does not write goes
        self.family = frozenset(family) | set(self.names)
        self.parent = self.out.parent if str(self.out.parent) else Path(".")
        self.staging = self.parent / _STAGING.format(name=self.out.name, pid=os.getpid())
        self.lock_path = self.parent / _LOCK.format(name=self.out.name)
        self._lock_fd: int | None = None
        self._created: list[Path] = []
        self._committed = False

    # ---- before any work -------------------------------------------------
    def check(self, inputs: Iterable[str | Path | None]) -> None:
        """Refuse (InputError) an ``--out`` that cannot take the set, or that would overwrite an input."""
        out = self.out
        if out.is_symlink():
            raise InputError(out, "--out", "is a symbolic link; give a real folder")
        for anc in [out, *out.parents]:
            if anc.exists() and not anc.is_dir():
                where = "--out" if anc == out else f"--out's parent {anc}"
                raise InputError(out, where, "exists and is not a folder")
        for name in self.names:
            p = out / name
            if p.is_symlink():
                raise InputError(p, "--out", "an output file is a symbolic link; remove it first")
            if p.is_dir():
                raise InputError(p, "--out", "an output name is taken by a folder; remove or rename it")
        targets = {self._key(out / n) for n in self.names}
        for src in inputs:
            if src is not None and self._key(Path(src)) in targets:
                raise InputError(
                    src,
                    "--out",
                    f"this input would be overwritten by an output of the same name in {out}; write the outputs elsewhere",
                )

    @staticmethod
    def _key(p: Path) -> str:
        try:
            return str(p.resolve())
        except OSError:
            return str(p.absolute())

    # ---- the run ---------------------------------------------------------
    def open(self) -> Path:
        """Lock ``out``, clear stale staging folders of killed runs, and return the staging folder to write into."""
        missing = [a for a in [self.parent, *self.parent.parents] if not a.exists()]
        self.parent.mkdir(parents=True, exist_ok=True)
        self._created = missing  # innermost first: removed again if the run does not commit
        fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise InputError(
                self.out,
                "--out",
                "another bonepose run is writing into this folder; wait for it or choose another --out",
            ) from None
        if os.fstat(fd).st_ino != os.stat(self.lock_path).st_ino:  # the lock file was replaced meanwhile
            os.close(fd)
            raise InputError(
                self.out,
                "--out",
                "another bonepose run is writing into this folder; wait for it or choose another --out",
            )
        self._lock_fd = fd
        for stale in self.parent.glob(_STAGING.format(name=self.out.name, pid="*")):
            shutil.rmtree(stale, ignore_errors=True)
        self.staging.mkdir()
        return self.staging

    def commit(self) -> None:
        """Move the staged set into ``out`` (see the module)."""
        staged = {p.name for p in self.staging.iterdir()}
        missing = set(self.names) - staged
        if missing:
            raise RuntimeError(f"the output set is incomplete: {', '.join(sorted(missing))} not written")
        out = self.out
        self._committed = True
        if not out.exists():
            os.rename(self.staging, out)
            return
        held = {p.name for p in out.iterdir()}
        if held <= self.family and _exchange(self.staging, out):
            return  # the earlier set, now in the staging folder, is removed by close()
        for name in self.names:
            os.replace(self.staging / name, out / name)
        for name in sorted((held & self.family) - set(self.names)):  # an earlier run's, not this one's
            stale = out / name
            if stale.is_file() and not stale.is_symlink():
                os.replace(stale, self.staging / name)  # removed with the staging folder by close()

    def close(self) -> None:
        """Remove the staging folder (and what it holds) and release the lock; safe to call twice."""
        if self.staging.exists():
            shutil.rmtree(self.staging, ignore_errors=True)
        if self._lock_fd is not None:
            with contextlib.suppress(OSError):
                os.unlink(self.lock_path)
            os.close(self._lock_fd)
            self._lock_fd = None
        if not self._committed:
            for d in self._created:
                with contextlib.suppress(OSError):
                    d.rmdir()
            self._created = []

    def __enter__(self) -> Path:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()
