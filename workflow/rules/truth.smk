rule truth:
    """Walking trial -> the true motion: GOM on the real gait cycle, low-passed, resampled, applied to the model."""
    input:
        model=rules.calibrate.output.model,
        walk=config["data"]["walk"],
    output:
        poses="results/truth/poses.parquet",
        markers="results/truth/markers.parquet",
        angles="results/truth/angles.csv",
        meta="results/truth/truth.json",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
        cpus_per_task=1,
    log:
        log_of("truth"),
    benchmark:
        bench_of("truth")
    params:
        data=config["data"],
        truth=config["truth"],
        gom=config["gom"],
        code=code("truth"),
    script:
        "../scripts/truth.py"
