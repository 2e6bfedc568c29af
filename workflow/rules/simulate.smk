rule simulate:
    """One simulated trial: the true markers plus the trial's own skin-movement artefact."""
    input:
        model=rules.calibrate.output.model,
        poses=rules.truth.output.poses,
        markers=rules.truth.output.markers,
        meta=rules.truth.output.meta,
    output:
        markers="results/trials/{trial}/markers.parquet",
        artefact="results/trials/{trial}/artefact.json",
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
        cpus_per_task=1,
    group:
        "simulate"
    log:
        log_of("simulate/{trial}"),
    benchmark:
        bench_of("simulate/{trial}")
    params:
        index=lambda wc: TRIALS.index(wc.trial),
        seed=config["seed"],
        trials=config["trials"],
        artefact=config["artefact"],
        code=code("simulate"),
    script:
        "../scripts/simulate.py"
