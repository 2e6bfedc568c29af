"""Whole-process timing for the benchmarks: wall, CPU and peak memory of a command, start-up included.

Each run is started through ``/usr/bin/time`` (GNU time) and its figures are that program's: the
operating system's own accounting of the finished command and of the children it waited for, user and
system seconds summed, and the peak memory of the largest single process among them. Wall seconds are
``time.monotonic`` read around the run. GNU time matters for the memory: a process's peak counts the
pages of whatever forked it, up to its exec, so a command forked straight from this (large) Python
process would report this process's size. Without ``/usr/bin/time`` the runs are reaped with
``os.wait4``, whose peak has that floor.

:func:`runs` times one command ``n`` times after ``warmup`` uncounted runs; :func:`paired` alternates
two (A B A B ...) and takes the ratio pair by pair, so that a drift in the machine's speed during the
call moves both sides of each ratio alike. Quote medians.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import tempfile
import time
from dataclasses import dataclass

__all__ = ["Run", "Summary", "run_once", "runs", "paired", "GNU_TIME"]

GNU_TIME = "/usr/bin/time"


@dataclass(frozen=True)
class Run:
    wall_s: float
    cpu_s: float
    peak_mb: float


@dataclass(frozen=True)
class Summary:
    """Medians (and the spread) of a command's runs."""

    wall_s: float
    cpu_s: float
    peak_mb: float
    wall_min_s: float
    wall_max_s: float
    runs: int


def run_once(cmd: list[str], *, env: dict | None = None, cwd: str | None = None, timeout: float = 600) -> Run:
    """One run of ``cmd``, its output thrown away; a non-zero exit is an error."""
    gnu = os.access(GNU_TIME, os.X_OK)
    with tempfile.TemporaryFile() as errf, tempfile.NamedTemporaryFile("r", suffix=".time") as tf:
        t0 = time.monotonic()
        proc = subprocess.Popen(
            ([GNU_TIME, "-f", "%e %U %S %M", "-o", tf.name] if gnu else []) + cmd,
            stdout=subprocess.DEVNULL,
            stderr=errf,
            env=env,
            cwd=cwd,
        )
        deadline = t0 + timeout
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() > deadline:
                proc.kill()
                raise TimeoutError(f"{cmd[0]} ran longer than {timeout} s")
            time.sleep(0.002)
        wall = time.monotonic() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        errf.seek(0)
        err = errf.read().decode(errors="replace")
        figures = tf.read().split() if gnu else []
    if proc.returncode:
        raise RuntimeError(f"{' '.join(cmd)[:200]} exited {proc.returncode}:\n{err[-2000:]}")
    if gnu:
        _, user, system, peak_kb = figures[-4:]
        return Run(wall, float(user) + float(system), float(peak_kb) / 1024.0)
    return Run(wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0)


def _summary(rs: list[Run]) -> Summary:
    walls = [r.wall_s for r in rs]
    return Summary(
        statistics.median(walls),
        statistics.median(r.cpu_s for r in rs),
        statistics.median(r.peak_mb for r in rs),
        min(walls),
        max(walls),
        len(rs),
    )


def runs(cmd: list[str], n: int = 5, warmup: int = 1, **kw) -> Summary:
    """The medians of ``n`` runs of ``cmd`` after ``warmup`` runs that are not counted."""
    for _ in range(warmup):
        run_once(cmd, **kw)
    return _summary([run_once(cmd, **kw) for _ in range(n)])


def paired(a: list[str], b: list[str], n: int = 5, warmup: int = 1, **kw) -> tuple[Summary, Summary, float]:
    """``a`` and ``b`` alternated ``n`` times (after ``warmup`` of each): their medians and the median of the pairs' wall ratios a/b."""
    for _ in range(warmup):
        run_once(a, **kw)
        run_once(b, **kw)
    ra, rb = [], []
    for _ in range(n):
        ra.append(run_once(a, **kw))
        rb.append(run_once(b, **kw))
    return _summary(ra), _summary(rb), statistics.median(x.wall_s / y.wall_s for x, y in zip(ra, rb, strict=True))
