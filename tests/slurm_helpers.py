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
import signal
import socket
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

from helpers import free_port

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
