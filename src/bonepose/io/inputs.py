"""A user's input files: the checks every file gets before it is read (a regular, readable file within a size limit), and a trial read by its format."""

from __future__ import annotations

import logging
import os
import stat as stat_
from pathlib import Path

from bonepose.exceptions import InputError
from bonepose.io.c3d import read_c3d
from bonepose.io.trc import read_trc
from bonepose.io.trial import MarkerTrial

__all__ = ["MAX_TRIAL_BYTES", "MAX_TEXT_BYTES", "check_input_file", "read_trial"]


#: The largest trial file read (bytes): 4 GiB, some 3 million frames of 50 markers.
MAX_TRIAL_BYTES = 4 * 1024**3


#: The largest marker map or .vsk read (bytes).
MAX_TEXT_BYTES = 4 * 1024**2


def check_input_file(path: str | Path, what: str, max_bytes: int) -> Path:
    """``path`` if it is a readable regular file of at most ``max_bytes``; else an InputError naming ``what``."""
    p = Path(path)
    if not str(path).strip():
        raise InputError(repr(str(path)), what, "expected a file path, got an empty one")
    try:
        st = p.stat()
    except FileNotFoundError:
        raise InputError(p, None, "file not found") from None
    except OSError as e:
        raise InputError(p, what, f"cannot be read ({e.strerror})") from None

    if stat_.S_ISDIR(st.st_mode):
        raise InputError(p, what, "is a folder; expected a file")
    if not stat_.S_ISREG(st.st_mode):
        raise InputError(p, what, "is not a regular file (a device, pipe or socket); expected a file")
    if st.st_size > max_bytes:
        raise InputError(p, what, f"is {st.st_size / 1e6:.0f} MB; the limit for a {what} is {max_bytes / 1e6:.0f} MB")
    if not os.access(p, os.R_OK):
        raise InputError(p, what, "cannot be read (permission denied)")
    return p


def read_trial(path: str | Path, *, vertical: str | None = None) -> MarkerTrial:
    """A TRC or C3D trial by its extension (C3D is taken as Z-up unless told).

    Examples
    --------
    >>> read_trial("resources/opensim_subject01/subject01_walk1.trc").positions.shape
    (151, 41, 3)
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext == ".trc":
        trial = read_trc(p)
    elif ext == ".c3d":
        trial = read_c3d(p, vertical=vertical or "Z")
    else:
        raise InputError(p, None, f"unknown trial format {ext!r}; expected .trc or .c3d")
    infinite = trial.meta.get("infinite_samples", 0)
    if infinite:
        logging.getLogger(__name__).warning(
            "warning: %s: %d marker samples hold an infinite coordinate; they are read as gaps", p, infinite
        )
    return trial
