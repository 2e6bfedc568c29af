# Real trials: GOM on both legs, beside OpenSim IK (subject01) and Plug-in Gait (Vicon C3D).
# Each writes what `bonepose reconstruct` writes, and its comparison table and figure.
RD = config["realdata"]
# What `bonepose reconstruct` writes (bonepose.lab.pipeline.OUTPUTS; tests/gait/test_trial.py keeps them equal):
# the files the rules below name one by one, the gait tables, and the report figure, which only the
# gait stage draws (report=False elsewhere: it is most of a short trial's run time).
GAIT_FILES = ["markers_quality.csv", "events.csv", "cycles.csv", "cycles_mean.csv", "spatiotemporal.csv"]
REPORT_FILES = ["kinematics.png", "kinematics.svg"]
LAB_FILES = ["poses.parquet", "angles.csv", "angles.mot", "recording.rrd", "summary.json", "model.json"] + GAIT_FILES + REPORT_FILES


rule realdata_opensim:
    """subject01's walk by GOM (both legs) against OpenSim IK: angles and joint centres."""
    input:
        static=RD["opensim"]["static"],
        trial=RD["opensim"]["trial"],
        marker_map=RD["opensim"]["marker_map"],
        ik=RD["opensim"]["ik_reference"],
        body=RD["opensim"]["body_poses"],
    output:
        poses="results/realdata/subject01/poses.parquet",
        angles="results/realdata/subject01/angles.csv",
        mot="results/realdata/subject01/angles.mot",
        rrd="results/realdata/subject01/recording.rrd",
        summary="results/realdata/subject01/summary.json",
        model="results/realdata/subject01/model.json",
        gait=expand("results/realdata/subject01/{f}", f=GAIT_FILES),
        table=report("results/tables/realdata_opensim.csv", caption="../report/realdata_opensim.rst", category="Real data"),
        figure=report("results/figures/realdata_opensim.png", caption="../report/realdata_opensim_fig.rst", category="Real data"),
        figure_svg="results/figures/realdata_opensim.svg",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
        cpus_per_task=1,
    log:
        log_of("realdata_opensim"),
    benchmark:
        bench_of("realdata_opensim")
    params:
        gom=config["gom"],
        code=code("realdata_opensim"),
    script:
        "../scripts/realdata_opensim.py"


rule realdata_pig:
    """The Vicon movement trial by GOM (both legs) against the Plug-in Gait angles stored in it."""
    input:
        static=RD["pig"]["static"],
        trial=RD["pig"]["trial"],
        marker_map=RD["pig"]["marker_map"],
        vsk=RD["pig"]["vsk"],
    output:
        poses="results/realdata/pig/poses.parquet",
        angles="results/realdata/pig/angles.csv",
        mot="results/realdata/pig/angles.mot",
        rrd="results/realdata/pig/recording.rrd",
        summary="results/realdata/pig/summary.json",
        model="results/realdata/pig/model.json",
        gait=expand("results/realdata/pig/{f}", f=GAIT_FILES),
        table=report("results/tables/realdata_pig.csv", caption="../report/realdata_pig.rst", category="Real data"),
        figure=report("results/figures/realdata_pig.png", caption="../report/realdata_pig_fig.rst", category="Real data"),
        figure_svg="results/figures/realdata_pig.svg",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
        cpus_per_task=1,
    log:
        log_of("realdata_pig"),
    benchmark:
        bench_of("realdata_pig")
    params:
        gom=config["gom"],
        code=code("realdata_pig"),
    script:
        "../scripts/realdata_pig.py"


rule realdata_hip_centres:
    """Both real trials by GOM with each hip-centre rule (Bell, Harrington, Hara, SCoRE, and OpenSim's own), against the references."""
    input:
        os_static=RD["opensim"]["static"],
        os_trial=RD["opensim"]["trial"],
        os_map=RD["opensim"]["marker_map"],
        os_ik=RD["opensim"]["ik_reference"],
        os_body=RD["opensim"]["body_poses"],
        pig_static=RD["pig"]["static"],
        pig_trial=RD["pig"]["trial"],
        pig_map=RD["pig"]["marker_map"],
        pig_vsk=RD["pig"]["vsk"],
    output:
        table=report("results/tables/realdata_hip_centres.csv", caption="../report/realdata_hip_centres.rst", category="Real data"),
    threads: 1
    resources:
        mem_mb=3000,
        runtime=20,
        cpus_per_task=1,
    log:
        log_of("realdata_hip_centres"),
    benchmark:
        bench_of("realdata_hip_centres")
    params:
        gom=config["gom"],
        code=code("realdata_hip_centres"),
    script:
        "../scripts/realdata_hip_centres.py"


rule realdata_cgm1:
    """The Vicon trial through CGM1 frame by frame and by GOM (bonepose reconstruct --model cgm1 --method pig|gom), against the Plug-in Gait output stored in it."""
    input:
        static=RD["pig"]["static"],
        trial=RD["pig"]["trial"],
        marker_map=RD["pig"]["marker_map"],
        vsk=RD["pig"]["vsk"],
    output:
        angles=expand("results/realdata/cgm1/{method}/angles.csv", method=["pig", "gom"]),
        c3d=expand("results/realdata/cgm1/{method}/angles.c3d", method=["pig", "gom"]),
        summary=expand("results/realdata/cgm1/{method}/summary.json", method=["pig", "gom"]),
        table=report("results/tables/realdata_cgm1.csv", caption="../report/realdata_cgm1.rst", category="Real data"),
        figure=report("results/figures/realdata_cgm1.png", caption="../report/realdata_cgm1_fig.rst", category="Real data"),
        figure_svg="results/figures/realdata_cgm1.svg",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        log_of("realdata_cgm1"),
    benchmark:
        bench_of("realdata_cgm1")
    params:
        max_iter=config["gom"]["max_iter"],
        code=code("realdata_cgm1"),
    script:
        "../scripts/realdata_cgm1.py"


# What a gait lab reads from a trial (bonepose.gait): subject01 with its feet and its force
# plates (the GRF file), and the Vicon sample with its C3D's own plates.
GAIT_TRIALS = ["subject01", "pig"]


rule realdata_gait:
    """Both real trials' gait outputs (events, cycles, spatio-temporal, the kinematics report), and the markers' events against the force plates'."""
    input:
        os_static=RD["opensim"]["static"],
        os_trial=RD["opensim"]["trial"],
        os_map=RD["opensim"]["marker_map"],
        os_grf=RD["opensim"]["grf"],
        pig_static=RD["pig"]["static"],
        pig_trial=RD["pig"]["trial"],
        pig_map=RD["pig"]["marker_map"],
        pig_vsk=RD["pig"]["vsk"],
    output:
        trials=expand("results/realdata/gait/{trial}/{f}", trial=GAIT_TRIALS, f=LAB_FILES),
        table=report("results/tables/realdata_events.csv", caption="../report/realdata_events.rst", category="Real data"),
        figures=[report(f"results/figures/kinematics_{t}.png", caption="../report/kinematics.rst", category="Real data") for t in GAIT_TRIALS],
        figures_svg=expand("results/figures/kinematics_{trial}.svg", trial=GAIT_TRIALS),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
        cpus_per_task=1,
    log:
        log_of("realdata_gait"),
    benchmark:
        bench_of("realdata_gait")
    params:
        filter_hz=RD.get("filter_hz"),
        fill_gaps=RD.get("fill_gaps"),
        gom=config["gom"],
        code=code("realdata_gait"),
    script:
        "../scripts/realdata_gait.py"
