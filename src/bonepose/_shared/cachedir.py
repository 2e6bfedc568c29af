"""Where bonepose keeps what it computes once and reuses across processes.

``$BONEPOSE_CACHE_DIR`` where it is set; else the ``__pycache__`` folder
beside the module that keeps something (as Python keeps its bytecode there),
where it can be written; else ``$XDG_CACHE_HOME/bonepose`` (by default
``~/.cache/bonepose``), for a package installed read-only. Kept there: the
compiled C kernels (:mod:`bonepose.methods.native`) and the imports each
source file makes (:mod:`bonepose._workflow.codehash`). Deleting any of it is safe:
it is computed again, once.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["cache_dir"]


def cache_dir(beside: Path) -> Path:
    """The cache folder for the module in the folder ``beside`` (created where it is ``beside``'s ``__pycache__``)."""
    if os.environ.get("BONEPOSE_CACHE_DIR"):
        return Path(os.environ["BONEPOSE_CACHE_DIR"])
    here = beside / "__pycache__"
    try:
        here.mkdir(exist_ok=True)
        if os.access(here, os.W_OK):
            return here
    except OSError:
        pass
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "bonepose"
