# Real trials: GOM on both legs, beside OpenSim IK (subject01) and Plug-in Gait (Vicon C3D).
REALDATA = (
    [
        "results/tables/realdata_opensim.csv",
        "results/figures/realdata_opensim.png",
        "results/tables/realdata_pig.csv",
        "results/figures/realdata_pig.png",
    ]
    if config.get("realdata", {}).get("enabled", False)
    else []
)


rule realdata_opensim:
    """subject01's walk by GOM (both legs) against OpenSim IK: angles and joint centres."""
    input:
        static=config["realdata"]["opensim"]["static"],
        trial=config["realdata"]["opensim"]["trial"],
        marker_map=config["realdata"]["opensim"]["marker_map"],
        ik=config["realdata"]["opensim"]["ik_reference"],
        body=config["realdata"]["opensim"]["body_poses"],
    output:
        poses="results/realdata/subject01/poses.parquet",
        rrd="results/realdata/subject01/recording.rrd",
        summary="results/realdata/subject01/summary.json",
        table=report("results/tables/realdata_opensim.csv", caption="../report/realdata_opensim.rst", category="Real data"),
        figure=report("results/figures/realdata_opensim.png", caption="../report/realdata_opensim_fig.rst", category="Real data"),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
        cpus_per_task=1,
    log:
        "results/logs/realdata_opensim.log",
    params:
        code=code("realdata_opensim"),
    script:
        "../scripts/realdata_opensim.py"


rule realdata_pig:
    """The Vicon movement trial by GOM (both legs) against the Plug-in Gait angles stored in it."""
    input:
        static=config["realdata"]["pig"]["static"],
        trial=config["realdata"]["pig"]["trial"],
        marker_map=config["realdata"]["pig"]["marker_map"],
        vsk=config["realdata"]["pig"]["vsk"],
    output:
        poses="results/realdata/pig/poses.parquet",
        rrd="results/realdata/pig/recording.rrd",
        summary="results/realdata/pig/summary.json",
        table=report("results/tables/realdata_pig.csv", caption="../report/realdata_pig.rst", category="Real data"),
        figure=report("results/figures/realdata_pig.png", caption="../report/realdata_pig_fig.rst", category="Real data"),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
        cpus_per_task=1,
    log:
        "results/logs/realdata_pig.log",
    params:
        code=code("realdata_pig"),
    script:
        "../scripts/realdata_pig.py"
