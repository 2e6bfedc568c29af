rule errors:
    """One method's (or peer's) joint angles and error measures, per trial, against the truth."""
    input:
        model=rules.calibrate.output.model,
        truth=rules.truth.output.poses,
        poses=expand("results/reconstructions/{{anymethod}}/{trial}.parquet", trial=TRIALS),
    output:
        angles=expand("results/angles/{{anymethod}}/{trial}.csv", trial=TRIALS),
        errors=expand("results/errors/{{anymethod}}/{trial}.csv", trial=TRIALS),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
        cpus_per_task=1,
    # on a cluster, each method's reconstruct and errors jobs run as one job (one start-up, not two)
    group:
        "method"
    log:
        log_of("errors/{anymethod}"),
    benchmark:
        bench_of("errors/{anymethod}")
    params:
        code=code("errors"),
    script:
        "../scripts/errors.py"
