rule record:
    """One trial's Rerun recording: truth, measured markers and every method, every frame."""
    input:
        model=rules.calibrate.output.model,
        truth=rules.truth.output.poses,
        truth_markers=rules.truth.output.markers,
        markers="results/trials/{trial}/markers.parquet",
        poses=expand("results/reconstructions/{method}/{{trial}}.parquet", method=ALL_METHODS),
    output:
        rrd="results/recordings/{trial}.rrd",
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
        cpus_per_task=1,
    group:
        "record"
    log:
        "results/logs/record/{trial}.log",
    wildcard_constraints:
        trial=r"trial\d+",
    params:
        methods=ALL_METHODS,
        code=code("record"),
    script:
        "../scripts/record.py"
