rule calibrate:
    """Static trial -> calibrated pelvis-thigh-shank model (anatomical frames, joint centres, P*)."""
    input:
        static=config["data"]["static"],
        marker_map=config["data"]["marker_map"],
    output:
        model="results/calibration/model.json",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        log_of("calibrate"),
    benchmark:
        bench_of("calibrate")
    params:
        data=config["data"],
        code=code("calibrate"),
    script:
        "../scripts/calibrate.py"
