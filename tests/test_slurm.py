"""The workflow on a real one-node SLURM cluster, through snakemake-executor-plugin-slurm,
gives the same bytes as a local run of the same config."""

from __future__ import annotations

import contextlib
import os
import shlex
import shutil
import subprocess
import sys
import time

import pytest

from helpers import SNAKEMAKE, cohort_run, same_outputs, same_tree, scratch_copy, small_config
from slurm_helpers import cluster, slurm_missing

pytestmark = [pytest.mark.slurm, pytest.mark.slow]

#: The cohort the SLURM run reconstructs after the paper: one synthetic subject of two trials (its group job, then the
#: cohort's tables: each sbatch round trip costs about a minute on the one-node test cluster).
COHORT_EXAMPLE = ["--subjects", "1", "--trials", "2", "--no-real"]
PAPER_RC, COHORT_RC = "@@paper-exit=", "@@cohort-exit="


def _exit(out: str, marker: str) -> int:
    return int(out.split(marker, 1)[1].split()[0]) if marker in out else -1


def _reduced(d):
    """The small config without the seed and centre studies and the fidelity grid: fewer sbatch submissions, the same checks of the cluster path."""
    from helpers import write_config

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
        self.remote = _reduced(scratch_copy(root / "slurm"))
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


def test_slurm_run_equals_the_local_run(tmp_path, slurm_background):
    why = slurm_missing()
    if why:
        pytest.skip(why)
    local = _reduced(scratch_copy(tmp_path / "local"))
    t0 = time.perf_counter()
    r = subprocess.run(
        [str(SNAKEMAKE), "--workflow-profile", "profiles/local", "--cores", "2", "-q"],
        cwd=local,
        capture_output=True,
        text=True,
        timeout=600,
    )
    t_local = time.perf_counter() - t0
    assert r.returncode == 0, r.stderr[-2000:]
    bg = slurm_background
    assert bg is not None
    rc, everything, t_slurm = bg.wait()
    remote = bg.remote
    out, cohort_out = everything.split(PAPER_RC, 1) if PAPER_RC in everything else (everything, "")
    assert rc == 0 and _exit(everything, PAPER_RC) == 0, everything[-3000:]
    submitted = out.count("has been submitted with SLURM jobid")
    # every job but the local target went through sbatch: the 4 simulate jobs as one group job, and each of the 5 methods'
    # reconstruct and errors jobs as one
    assert submitted == out.count("Finished jobid") - out.count("localrule ") - 3 - 5 and submitted >= 12, out[-2000:]
    assert "slurm_logs/group_simulate" in out and "slurm_logs/group_method" in out, out[-2000:]
    from conftest import SUMMARY

    SUMMARY.append(
        f"SLURM: {submitted} sbatch submissions in {t_slurm:.1f} s; local: {t_local:.1f} s; overhead {(t_slurm - t_local) / submitted:.1f} s per submission"
    )
    SUMMARY += [
        f"  {ln.strip()}"
        for ln in out.splitlines()
        if "has been submitted with SLURM jobid" in ln or ln.strip().startswith("Finished jobid")
    ]
    same_outputs(local / "results", remote / "results", at_least=60)
    # the cohort: each subject's calibrate, reconstruct, record and summary jobs as one submission, the tables as another
    assert _exit(everything, COHORT_RC) == 0, cohort_out[-3000:]
    cohort_submitted = cohort_out.count("has been submitted with SLURM jobid")
    assert cohort_submitted == 1 + 1 and "slurm_logs/group_cohort_subject" in cohort_out, cohort_out[-3000:]
    SUMMARY.append(f"SLURM, the cohort: {cohort_submitted} sbatch submissions")
    r = cohort_run(local, "--cores", "2", "-q", subjects=1, trials=2, real=False)
    assert r.returncode == 0, r.stderr[-2000:]
    same_tree(local / "results" / "cohort", remote / "results" / "cohort", at_least=25)
    bg.close()  # stops the cluster: it leaves no configuration behind
    assert not os.path.exists("/etc/slurm/slurm.conf") or "bonepose" not in open("/etc/slurm/slurm.conf").read()
