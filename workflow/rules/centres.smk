# How a hip-centre error spreads through each method (bonepose.studies.centres): the
# reconstruction model's hip centre moved from the truth's, DM, SOM, GOM, GOM with
# SCoRE's centre and gom_sc on the same trials, per artefact model (a wildcard).
# The paper's own outputs do not depend on it. The lists are in common.smk.
rule centre_study_records:
    """Every study method on this artefact model's trials under every displacement: per-trial records."""
    input:
        model=rules.calibrate.output.model,
        poses=rules.truth.output.poses,
        markers=rules.truth.output.markers,
        meta=rules.truth.output.meta,
    output:
        records="results/centre_study/{artefact}/records.csv",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
        cpus_per_task=1,
    log:
        log_of("centre_study/{artefact}"),
    benchmark:
        bench_of("centre_study/{artefact}")
    params:
        seed=config["seed"],
        trials=CENTRES.get("trials"),
        offsets_m=CENTRES.get("offsets_m"),
        artefact=config["artefact"],
        model=lambda wc: wc.artefact,
        rigid_fraction=BEYOND["rigid_fraction"],
        gom=config["gom"],
        code=code("centre_study_records"),
    script:
        "../scripts/centre_study_records.py"


rule centre_study_tables:
    """One artefact model's means with 95% bootstrap CIs, the paired tests against GOM, and its figure."""
    input:
        records="results/centre_study/{artefact}/records.csv",
    output:
        table=report("results/tables/centre_study_{artefact}.csv", caption="../report/centre_study_table.rst", category="Joint centres", subcategory="{artefact}"),
        tests=report("results/tables/centre_study_{artefact}_vs_gom.csv", caption="../report/centre_study_tests.rst", category="Joint centres", subcategory="{artefact}"),
        figure=report("results/figures/centre_study_{artefact}.png", caption="../report/centre_study_figure.rst", category="Joint centres", subcategory="{artefact}"),
        figure_svg="results/figures/centre_study_{artefact}.svg",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        log_of("centre_study/tables_{artefact}"),
    benchmark:
        bench_of("centre_study/tables_{artefact}")
    params:
        seed=config["seed"],
        side=REPORT_SIDE,
        offsets_m=CENTRES.get("offsets_m"),
        code=code("centre_study_tables"),
    script:
        "../scripts/centre_study_tables.py"


rule centre_study_report:
    """SCoRE's error against the artefact's amplitude, and the study's answers in words."""
    input:
        model=rules.calibrate.output.model,
        poses=rules.truth.output.poses,
        markers=rules.truth.output.markers,
        meta=rules.truth.output.meta,
        tables=expand("results/tables/centre_study_{artefact}.csv", artefact=CENTRE_ARTEFACTS),
        tests=expand("results/tables/centre_study_{artefact}_vs_gom.csv", artefact=CENTRE_ARTEFACTS),
    output:
        sweep=report("results/tables/centre_study_score_sweep.csv", caption="../report/centre_study_sweep.rst", category="Joint centres"),
        summary=report("results/centre_study/joint_centre_error.md", caption="../report/centre_study_summary.rst", category="Joint centres"),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
        cpus_per_task=1,
    log:
        log_of("centre_study/report"),
    benchmark:
        bench_of("centre_study/report")
    params:
        seed=config["seed"],
        trials=CENTRES.get("trials"),
        artefacts=CENTRE_ARTEFACTS,
        offsets_m=CENTRES.get("offsets_m"),
        scales=CENTRES.get("score_scales"),
        artefact=config["artefact"],
        side=REPORT_SIDE,
        code=code("centre_study_report"),
    script:
        "../scripts/centre_study_report.py"
