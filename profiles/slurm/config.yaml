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
# The rules put the short per-trial jobs in groups (simulate, record). Batching
# them with group-components (e.g. simulate=10) is not enabled yet: on the one-node
# test cluster the summed cpus_per_task of a batch exceeded the node and the group
# job never started. Until that is solved and tested, every job is submitted alone.
# sacct needs SLURM's accounting storage, which small clusters often lack; squeue works everywhere.
slurm-status-command: squeue
seconds-between-status-checks: 5
