"""Support for thin entry points (workflow scripts, the CLI).

:func:`run` calls a function; an :class:`~bonepose.exceptions.InputError`
becomes one line on stderr (and in the job's log) and exit status 1,
without a traceback unless ``BONEPOSE_DEBUG=1``. Any other exception is a
bug and keeps its traceback.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

from bonepose.exceptions import InputError

__all__ = ["run", "log"]

log = logging.getLogger("bonepose")


def run(main: Callable[[], None], log_file: str | Path | None = None) -> None:
    handlers: list[logging.Handler] = [logging.StreamHandler(sys.stderr)]
    if log_file:
        Path(log_file).parent.mkdir(parents=True, exist_ok=True)
        handlers.append(logging.FileHandler(log_file, mode="w", encoding="utf-8"))
    logging.basicConfig(level=logging.INFO, format="%(message)s", handlers=handlers, force=True)
    t0 = time.perf_counter()
    try:
        main()
    except InputError as e:
        if os.environ.get("BONEPOSE_DEBUG") == "1":
            raise
        log.error("bonepose: error: %s", e)
        sys.exit(1)
    log.info("done in %.2f s", time.perf_counter() - t0)
