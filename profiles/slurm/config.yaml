# Run the workflow on a SLURM cluster through snakemake-executor-plugin-slurm:
#   snakemake --workflow-profile profiles/slurm
# Fill in your account and partition below (or leave them out to use the
# cluster's defaults). Per-rule mem_mb, runtime (minutes) and cpus_per_task are
# declared in workflow/rules/*.smk.
executor: slurm
jobs: 100
rerun-incomplete: true
latency-wait: 30
default-resources:
  mem_mb: 1000
  runtime: 10
  # slurm_account: "my_lab_account"
  # slurm_partition: "my_partition"
# The short per-trial simulate jobs are batched, 4 to a SLURM job. A batch asks for
# the sum of its members' cpus_per_task unless a resource limit makes Snakemake stack
# them in series, so the limit below must not exceed your largest node's CPUs (it is
# also the most CPUs all running jobs may hold at once). The one-node test cluster
# overrides it with --resources cpus_per_task=2.
group-components:
  - simulate=4
resources:
  - cpus_per_task=32
# sacct needs SLURM's accounting storage, which small clusters often lack; squeue works everywhere.
slurm-status-command: squeue
seconds-between-status-checks: 5
