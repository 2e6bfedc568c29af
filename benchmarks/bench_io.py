"""Benchmark: long trials through the readers and the CLI, time and peak memory.

Builds subject01's walk repeated to 200,000 frames as a TRC (277 MB), then, each
in a process of its own, measures the TRC reader alone and `bonepose reconstruct`
on it (both legs, GOM), and the CLI on a trial just under 10 MB: wall time and peak
resident memory (max RSS from getrusage). Writes results/bench/io.csv and the rows
trc_200k_read_s, trc_200k_read_peak_mb, cli_200k_s, cli_200k_peak_mb,
cli_10mb_peak_mb of results/bench/summary.csv. Never part of the tests.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "bench"
S01 = ROOT / "resources" / "opensim_subject01"
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_workflow import update_summary  # noqa: E402


def long_trc(path: Path, frames: int) -> None:
    from bonepose.io.trc import read_trc, write_trc
    from bonepose.io.trial import MarkerTrial

    t = read_trc(S01 / "subject01_walk1.trc")
    reps = frames // t.n_frames + 1
    pos = np.tile(t.positions, (reps, 1, 1))[:frames]
    write_trc(path, MarkerTrial(t.labels, pos, t.rate_hz, np.arange(frames) / t.rate_hz))


_WRAP = """
import resource, subprocess, sys, time
t0 = time.perf_counter()
r = subprocess.run(sys.argv[1:], capture_output=True, text=True)
dt = time.perf_counter() - t0
if r.returncode:
    sys.stderr.write(r.stderr[-2000:])
    sys.exit(r.returncode)
print(dt, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0)
"""


def measure(cmd: list[str]) -> tuple[float, float]:
    """Wall time (s) and peak RSS (MB) of one process, measured by a fresh parent of its own."""
    r = subprocess.run([sys.executable, "-c", _WRAP, *cmd], capture_output=True, text=True)
    if r.returncode:
        sys.exit(f"failed: {' '.join(cmd)}\n{r.stderr[-2000:]}")
    dt, mb = r.stdout.split()
    return float(dt), float(mb)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=200_000)
    a = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    py = sys.executable
    cli = str(Path(py).with_name("bonepose"))
    rows: dict[str, tuple[float, str]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        big, small = Path(tmp) / "long.trc", Path(tmp) / "small.trc"
        long_trc(big, a.frames)
        long_trc(small, 7000)  # just under 10 MB
        read = [py, "-c", f"from bonepose.io.trc import read_trc; read_trc({str(big)!r})"]
        run = [
            cli,
            "reconstruct",
            "--static",
            str(S01 / "subject01_static.trc"),
            "--markers",
            str(ROOT / "src" / "bonepose" / "data" / "markermaps" / "opensim_gait2354.yaml"),
        ]
        t_read, m_read = measure(read)
        t_small, m_small = measure([*run, "--trial", str(small), "--out", str(Path(tmp) / "o_small")])
        t_cli, m_cli = measure([*run, "--trial", str(big), "--out", str(Path(tmp) / "o_big")])
        size_mb, small_mb = big.stat().st_size / 1e6, small.stat().st_size / 1e6
    rows = {
        "trc_200k_read_s": (t_read, "s"),
        "trc_200k_read_peak_mb": (m_read, "MB"),
        "cli_200k_s": (t_cli, "s"),
        "cli_200k_peak_mb": (m_cli, "MB"),
        "cli_10mb_peak_mb": (m_small, "MB"),
    }
    with open(OUT / "io.csv", "w") as f:
        f.write("what,frames,file_mb,wall_s,peak_mb\n")
        f.write(f"trc_read,{a.frames},{size_mb:.1f},{t_read:.2f},{m_read:.0f}\n")
        f.write(f"cli_reconstruct,{a.frames},{size_mb:.1f},{t_cli:.2f},{m_cli:.0f}\n")
        f.write(f"cli_reconstruct,7000,{small_mb:.1f},{t_small:.2f},{m_small:.0f}\n")
    update_summary(OUT / "summary.csv", rows)
    print(f"TRC reader, {a.frames} frames ({size_mb:.0f} MB): {t_read:.1f} s, peak {m_read:.0f} MB")
    print(f"bonepose reconstruct on it: {t_cli:.1f} s, peak {m_cli:.0f} MB")
    print(f"bonepose reconstruct, 7,000 frames ({small_mb:.1f} MB): {t_small:.1f} s, peak {m_small:.0f} MB")


if __name__ == "__main__":
    main()
