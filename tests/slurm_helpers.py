"""A one-node SLURM cluster on localhost, for the cluster test.

Debian's slurm-wlm without systemd or cgroups: proctrack/linuxproc,
task/none, no accounting storage, every daemon bound to 127.0.0.1, all state
under a temporary folder. munged runs as the munge user. Every daemon is
stopped by its PID file when the context ends, and /etc/slurm/slurm.conf is
restored to what it was.
"""

from __future__ import annotations

import contextlib
import os
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

from helpers import SNAKEMAKE, free_port, scratch_copy, small_config, write_config

DAEMONS = ("/usr/sbin/slurmctld", "/usr/sbin/slurmd", "/usr/sbin/munged")


def slurm_missing() -> str | None:
    for exe in (*DAEMONS, "/usr/bin/sbatch", "/usr/bin/squeue", "/usr/bin/sinfo"):
        if not Path(exe).exists():
            return f"{exe} is not installed (make slurm-env)"
    if os.geteuid() != 0:
        return "the SLURM test starts daemons and needs root"
    return None


def _conf(d: Path, host: str) -> str:
    cpus = os.cpu_count() or 1
    return f"""ClusterName=bonepose
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool
SlurmctldPidFile={d}/slurmctld.pid
SlurmdPidFile={d}/slurmd.pid
SlurmctldLogFile={d}/slurmctld.log
SlurmdLogFile={d}/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
ReturnToService=2
MinJobAge=300
SchedulerType=sched/backfill
NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory=8000 State=UNKNOWN
PartitionName=local Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


def _stop(pidfile: Path) -> None:
    with contextlib.suppress(FileNotFoundError, ValueError, ProcessLookupError):
        pid = int(pidfile.read_text().strip())
        os.kill(pid, signal.SIGTERM)
        for _ in range(50):
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                return
            time.sleep(0.1)
        os.kill(pid, signal.SIGKILL)


@contextlib.contextmanager
def cluster(d: Path) -> Iterator[dict[str, str]]:
    """Start munge, slurmctld and slurmd; yield the environment for sbatch/squeue; stop them."""
    d.mkdir(parents=True, exist_ok=True)
    for sub in ("state", "spool"):
        (d / sub).mkdir(exist_ok=True)
    host = socket.gethostname().split(".")[0]
    # jobs' own srun looks for the default path, whatever SLURM_CONF the
    # daemons were given, so the config goes there for the test's lifetime
    # (an existing one is put back afterwards)
    conf = Path("/etc/slurm/slurm.conf")
    conf.parent.mkdir(parents=True, exist_ok=True)
    backup = conf.with_name("slurm.conf.bonepose-backup")
    had_conf = conf.exists()
    if had_conf:
        conf.replace(backup)
    conf.write_text(_conf(d, host))
    env = dict(os.environ, SLURM_CONF=str(conf))
    munge_pid = Path("/run/munge/munged.pid")
    subprocess.run(
        ["install", "-d", "-o", "munge", "-g", "munge", "/run/munge", "/var/lib/munge", "/var/log/munge"], check=True
    )
    if not Path("/etc/munge/munge.key").exists():
        subprocess.run(["mungekey", "-c"], check=True)
    started = []
    try:
        subprocess.run(["runuser", "-u", "munge", "--", "/usr/sbin/munged", "--force"], check=True)
        started.append(munge_pid)
        subprocess.run(["/usr/sbin/slurmctld", "-f", str(conf)], env=env, check=True)
        started.append(d / "slurmctld.pid")
        subprocess.run(["/usr/sbin/slurmd", "-f", str(conf), "-N", host], env=env, check=True)
        started.append(d / "slurmd.pid")
        deadline = time.monotonic() + 60
        while True:
            r = subprocess.run(["sinfo", "-h", "-o", "%T"], env=env, capture_output=True, text=True)
            if r.stdout.strip() == "idle":
                break
            if time.monotonic() > deadline:
                logs = "".join((d / f).read_text()[-1500:] for f in ("slurmctld.log", "slurmd.log") if (d / f).exists())
                raise RuntimeError(f"SLURM did not become idle: {r.stdout!r} {r.stderr!r}\n{logs}")
            time.sleep(0.5)
        yield env
    finally:
        for pidfile in reversed(started):
            _stop(pidfile)
        conf.unlink(missing_ok=True)
        if had_conf:
            backup.replace(conf)


#: The cohort the SLURM run reconstructs after the paper: one synthetic subject of two trials (its group job, then the
#: cohort's tables: each sbatch round trip costs about a minute on the one-node test cluster).
COHORT_EXAMPLE = ["--subjects", "1", "--trials", "2", "--no-real"]
PAPER_RC, COHORT_RC = "@@paper-exit=", "@@cohort-exit="


def exit_status(out: str, marker: str) -> int:
    return int(out.split(marker, 1)[1].split()[0]) if marker in out else -1


def reduced(d):
    """The small config without the seed and centre studies and the fidelity grid: fewer sbatch submissions, the same checks of the cluster path."""
    small_config(d)

    def edit(cfg):
        cfg["seed_study"]["enabled"] = False
        cfg["centre_study"]["enabled"] = False
        cfg["fidelity"]["enabled"] = False

    write_config(d, edit)
    return d


class _Background:
    """The SLURM run, started when collection ends (``pytest_collection_finish`` in conftest) so that its sbatch round trips
    overlap the rest of the suite; :meth:`wait` gives its output and wall time."""

    def __init__(self, root):
        self.stack = contextlib.ExitStack()
        self.stack.callback(shutil.rmtree, root, True)
        self.remote = reduced(scratch_copy(root / "slurm"))
        env = self.stack.enter_context(cluster(root / "cluster"))
        self.t0 = time.perf_counter()
        cmd = [
            str(SNAKEMAKE),
            "--workflow-profile",
            "profiles/slurm",
            "--slurm-no-account",
            "--slurm-init-seconds-before-status-checks",
            "4",
            "--resources",
            "cpus_per_task=2",
        ]
        # then the cohort workflow on a small example (COHORT_EXAMPLE), on the same cluster: a subject's jobs in one submission
        example = [sys.executable, "-m", "bonepose.cohort.example", "results/cohort_example", *COHORT_EXAMPLE]
        script = f"{shlex.join(cmd)}; echo {PAPER_RC}$?; {shlex.join(example)} && {shlex.join([*cmd, '--configfile', 'config/cohort.yaml'])}; echo {COHORT_RC}$?"
        self.proc = subprocess.Popen(
            ["bash", "-c", script],
            cwd=self.remote,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        self.stack.callback(self._kill)

    def _kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def wait(self, timeout: float = 1200) -> tuple[int, str, float]:
        out, _ = self.proc.communicate(timeout=timeout)
        return self.proc.returncode, out, time.perf_counter() - self.t0

    def close(self):
        self.stack.close()


def start_background(root):
    """Start the SLURM run in the background (conftest calls it when a slurm test is collected and SLURM is here); None without SLURM."""
    return None if slurm_missing() else _Background(root)
