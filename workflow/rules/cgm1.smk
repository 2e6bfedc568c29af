# Does GOM on CGM1 beat Plug-in Gait's own frame-by-frame CGM1? (bonepose.studies.cgm1): the
# Vicon sample's CGM1 model, GOM's reconstruction of its movement trial as the truth, both
# methods on the same simulated trials of each artefact model. The list is in common.smk.
rule cgm1_study:
    """GOM on CGM1 against Plug-in Gait's frame-by-frame CGM1: per-trial records, the means with 95% bootstrap CIs, the paired tests and the figure."""
    input:
        static=config["realdata"]["pig"]["static"],
        trial=config["realdata"]["pig"]["trial"],
        marker_map=config["realdata"]["pig"]["marker_map"],
        vsk=config["realdata"]["pig"]["vsk"],
    output:
        records="results/cgm1_study/records.csv",
        table=report("results/tables/cgm1_study.csv", caption="../report/cgm1_study_table.rst", category="CGM1"),
        tests=report("results/tables/cgm1_study_vs_pig.csv", caption="../report/cgm1_study_tests.rst", category="CGM1"),
        figure=report("results/figures/cgm1_study.png", caption="../report/cgm1_study_figure.rst", category="CGM1"),
        figure_svg="results/figures/cgm1_study.svg",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
        cpus_per_task=1,
    log:
        log_of("cgm1_study"),
    benchmark:
        bench_of("cgm1_study")
    params:
        seed=config["seed"],
        study=CGM1_STUDY,
        truth=config["truth"],
        artefact=config["artefact"],
        rigid_fraction=BEYOND["rigid_fraction"],
        gom=config["gom"],
        code=code("cgm1_study"),
    script:
        "../scripts/cgm1_study.py"
