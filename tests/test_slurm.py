"""The workflow on a real one-node SLURM cluster, through snakemake-executor-plugin-slurm,
gives the same bytes as a local run of the same config."""

from __future__ import annotations

import os
import subprocess
import time

import pytest

from helpers import SNAKEMAKE, same_outputs, scratch_copy, small_config
from slurm_helpers import cluster, slurm_missing

pytestmark = [pytest.mark.slurm, pytest.mark.slow]


def _reduced(d):
    small_config(d)
    return d


def test_slurm_run_equals_the_local_run(tmp_path):
    why = slurm_missing()
    if why:
        pytest.skip(why)
    local = _reduced(scratch_copy(tmp_path / "local"))
    t0 = time.perf_counter()
    r = subprocess.run([str(SNAKEMAKE), "--workflow-profile", "profiles/local", "--cores", "2", "-q"], cwd=local, capture_output=True, text=True, timeout=600)
    t_local = time.perf_counter() - t0
    assert r.returncode == 0, r.stderr[-2000:]
    remote = _reduced(scratch_copy(tmp_path / "slurm"))
    with cluster(tmp_path / "cluster") as env:
        t0 = time.perf_counter()
        r = subprocess.run(
            [str(SNAKEMAKE), "--workflow-profile", "profiles/slurm", "--slurm-no-account", "--slurm-init-seconds-before-status-checks", "4", "--resources", "cpus_per_task=2"],
            cwd=remote,
            env=env,
            capture_output=True,
            text=True,
            timeout=1200,
        )
        t_slurm = time.perf_counter() - t0
        out = r.stdout + r.stderr
        assert r.returncode == 0, out[-3000:]
        submitted = out.count("has been submitted with SLURM jobid")
        # every job but the local target went through sbatch, the 4 simulate jobs as one group job
        assert submitted == out.count("Finished jobid") - out.count("localrule ") - 3 and submitted >= 12, out[-2000:]
        assert "slurm_logs/group_simulate" in out, out[-2000:]
    from conftest import SUMMARY

    SUMMARY.append(f"SLURM: {submitted} sbatch submissions in {t_slurm:.1f} s; local: {t_local:.1f} s; overhead {(t_slurm - t_local) / submitted:.1f} s per submission")
    SUMMARY += [f"  {ln.strip()}" for ln in out.splitlines() if "has been submitted with SLURM jobid" in ln or ln.strip().startswith("Finished jobid")]
    same_outputs(local / "results", remote / "results", at_least=60)
    assert not os.path.exists("/etc/slurm/slurm.conf") or "bonepose" not in open("/etc/slurm/slurm.conf").read()
