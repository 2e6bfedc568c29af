rule errors:
    """One method's joint angles and error measures, per trial, against the truth."""
    input:
        model=rules.calibrate.output.model,
        truth=rules.truth.output.poses,
        poses=expand("results/reconstructions/{{method}}/{trial}.parquet", trial=TRIALS),
    output:
        angles=expand("results/angles/{{method}}/{trial}.csv", trial=TRIALS),
        errors=expand("results/errors/{{method}}/{trial}.csv", trial=TRIALS),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
        cpus_per_task=1,
    log:
        "results/logs/errors/{method}.log",
    wildcard_constraints:
        method="|".join(ALL_METHODS),
    params:
        code=code("errors"),
    script:
        "../scripts/errors.py"
