# One job per method, each reconstructing every trial: a job costs ~0.5 s of
# Python start-up and imports, more than reconstructing 20 trials does, so
# per-(method, trial) jobs would spend most of the workflow starting up.
rule reconstruct:
    """Every trial reconstructed by one method: poses and per-frame flags."""
    input:
        model=rules.calibrate.output.model,
        trials=expand("results/trials/{trial}/markers.parquet", trial=TRIALS),
    output:
        poses=expand("results/reconstructions/{{method}}/{trial}.parquet", trial=TRIALS),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
        cpus_per_task=1,
    # on a cluster, each method's reconstruct and errors jobs run as one job (one start-up, not two)
    group:
        "method"
    log:
        log_of("reconstruct/{method}"),
    benchmark:
        bench_of("reconstruct/{method}")
    params:
        gom=config["gom"],
        code=code("reconstruct"),
    script:
        "../scripts/reconstruct.py"
