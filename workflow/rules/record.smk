# One job records every trial: a Rerun recording takes ~0.1 s to write in a
# warm process, and a job's start-up (Python, rerun-sdk) ~0.9 s, so per-trial
# jobs would spend nine tenths of their time starting.
rule record:
    """Every trial's Rerun recording: truth, measured markers and every method, every frame."""
    input:
        unpack(by_method("results/reconstructions/{method}/{trial}.parquet", ALL_METHODS)),
        model=rules.calibrate.output.model,
        truth=rules.truth.output.poses,
        truth_markers=rules.truth.output.markers,
        markers=expand("results/trials/{trial}/markers.parquet", trial=TRIALS),
    output:
        rrd=RECORDINGS,
    threads: 1
    resources:
        mem_mb=1500,
        runtime=15,
        cpus_per_task=1,
    log:
        log_of("record"),
    benchmark:
        bench_of("record")
    params:
        methods=ALL_METHODS,
        trials=TRIALS,
        code=code("record"),
    script:
        "../scripts/record.py"
