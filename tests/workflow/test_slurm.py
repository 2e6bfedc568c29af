"""The workflow on a real one-node SLURM cluster, through snakemake-executor-plugin-slurm,
gives the same bytes as a local run of the same config."""

from __future__ import annotations

import os
import subprocess
import time

import pytest

from helpers import SNAKEMAKE, SUMMARY, cohort_run, same_outputs, same_tree, scratch_copy
from slurm_helpers import COHORT_RC, PAPER_RC, exit_status, reduced, slurm_missing

pytestmark = [pytest.mark.slurm, pytest.mark.slow]


def test_slurm_run_equals_the_local_run(tmp_path, slurm_background):
    why = slurm_missing()
    if why:
        pytest.skip(why)
    local = reduced(scratch_copy(tmp_path / "local"))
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
    assert rc == 0 and exit_status(everything, PAPER_RC) == 0, everything[-3000:]
    submitted = out.count("has been submitted with SLURM jobid")
    # every job but the local target went through sbatch: the 4 simulate jobs as one group job, and each of the 5 methods'
    # reconstruct and errors jobs as one
    assert submitted == out.count("Finished jobid") - out.count("localrule ") - 3 - 5 and submitted >= 12, out[-2000:]
    assert "slurm_logs/group_simulate" in out and "slurm_logs/group_method" in out, out[-2000:]
    SUMMARY.append(
        f"SLURM: {submitted} sbatch submissions in {t_slurm:.1f} s; local: {t_local:.1f} s; overhead {(t_slurm - t_local) / submitted:.1f} s per submission"
    )
    SUMMARY.extend(
        [
            f"  {ln.strip()}"
            for ln in out.splitlines()
            if "has been submitted with SLURM jobid" in ln or ln.strip().startswith("Finished jobid")
        ]
    )
    same_outputs(local / "results", remote / "results", at_least=60)
    # the cohort: each subject's calibrate, reconstruct, record and summary jobs as one submission, the tables as another
    assert exit_status(everything, COHORT_RC) == 0, cohort_out[-3000:]
    cohort_submitted = cohort_out.count("has been submitted with SLURM jobid")
    assert cohort_submitted == 1 + 1 and "slurm_logs/group_cohort_subject" in cohort_out, cohort_out[-3000:]
    SUMMARY.append(f"SLURM, the cohort: {cohort_submitted} sbatch submissions")
    r = cohort_run(local, "--cores", "2", "-q", subjects=1, trials=2, real=False)
    assert r.returncode == 0, r.stderr[-2000:]
    same_tree(local / "results" / "cohort", remote / "results" / "cohort", at_least=25)
    bg.close()  # stops the cluster: it leaves no configuration behind
    assert not os.path.exists("/etc/slurm/slurm.conf") or "bonepose" not in open("/etc/slurm/slurm.conf").read()
