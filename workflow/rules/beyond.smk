# Beyond the paper: GOM against its variants (gom_ks, gom_irls, gom_hinge) and
# the classic methods, under three artefact models (a wildcard), with
# bootstrap CIs and paired tests, and an amplitude sweep. The paper's own
# outputs do not depend on any of it. The lists are in common.smk.
rule beyond_errors:
    """Every beyond method on this artefact model's trials: per-trial error records."""
    input:
        model=rules.calibrate.output.model,
        poses=rules.truth.output.poses,
        markers=rules.truth.output.markers,
        meta=rules.truth.output.meta,
    output:
        errors=expand("results/beyond/{{artefact}}/errors/{method}.csv", method=BEYOND_METHODS),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
        cpus_per_task=1,
    log:
        log_of("beyond/{artefact}"),
    benchmark:
        bench_of("beyond/{artefact}")
    params:
        methods=BEYOND_METHODS,
        seed=config["seed"],
        trials=BEYOND["trials"],
        artefact=config["artefact"],
        model=lambda wc: wc.artefact,
        rigid_fraction=BEYOND["rigid_fraction"],
        scale=1.0,
        gom=config["gom"],
        code=code("beyond_errors"),
    script:
        "../scripts/beyond_errors.py"


rule beyond_sweep:
    """Every beyond method under the sinusoid with its amplitude limits scaled."""
    input:
        model=rules.calibrate.output.model,
        poses=rules.truth.output.poses,
        markers=rules.truth.output.markers,
        meta=rules.truth.output.meta,
    output:
        errors=expand("results/beyond/sweep/{{scale}}/errors/{method}.csv", method=BEYOND_METHODS),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
        cpus_per_task=1,
    log:
        log_of("beyond/sweep_{scale}"),
    benchmark:
        bench_of("beyond/sweep_{scale}")
    params:
        methods=BEYOND_METHODS,
        seed=config["seed"],
        trials=BEYOND["sweep_trials"],
        artefact=config["artefact"],
        model="sinusoid",
        rigid_fraction=config["artefact"]["rigid_fraction"],
        scale=lambda wc: float(wc.scale),
        gom=config["gom"],
        code=code("beyond_errors"),
    script:
        "../scripts/beyond_errors.py"


rule beyond_tables:
    """One artefact model's ensemble table with 95% bootstrap CIs, the paired tests against GOM, and its bar figure."""
    input:
        errors=expand("results/beyond/{{artefact}}/errors/{method}.csv", method=BEYOND_METHODS),
    output:
        table=report("results/tables/beyond_{artefact}.csv", caption="../report/beyond_table.rst", category="Beyond the paper", subcategory="{artefact}"),
        tests=report("results/tables/beyond_{artefact}_vs_gom.csv", caption="../report/beyond_tests.rst", category="Beyond the paper", subcategory="{artefact}"),
        figure=report("results/figures/beyond_{artefact}_angle_errors.png", caption="../report/beyond_figure.rst", category="Beyond the paper", subcategory="{artefact}"),
        figure_svg="results/figures/beyond_{artefact}_angle_errors.svg",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        log_of("beyond/tables_{artefact}"),
    benchmark:
        bench_of("beyond/tables_{artefact}")
    params:
        methods=BEYOND_METHODS,
        seed=config["seed"],
        side=REPORT_SIDE,
        code=code("beyond_tables"),
    script:
        "../scripts/beyond_tables.py"


rule beyond_report:
    """'Does anything beat GOM?' in plain words, and the amplitude-sweep figure."""
    input:
        unpack(lambda wc: {f"sweep_{s}": expand("results/beyond/sweep/{scale}/errors/{method}.csv", scale=s, method=BEYOND_METHODS) for s in BEYOND_SCALES}),
        tests=expand("results/tables/beyond_{artefact}_vs_gom.csv", artefact=BEYOND_ARTEFACTS),
    output:
        summary=report("results/beyond/does_anything_beat_gom.md", caption="../report/beyond_summary.rst", category="Beyond the paper"),
        sweep=report("results/figures/beyond_amplitude_sweep.png", caption="../report/beyond_sweep.rst", category="Beyond the paper"),
        sweep_svg="results/figures/beyond_amplitude_sweep.svg",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        log_of("beyond/report"),
    benchmark:
        bench_of("beyond/report")
    params:
        artefacts=BEYOND_ARTEFACTS,
        methods=BEYOND_METHODS,
        scales=BEYOND_SCALES,
        sweep_trials=BEYOND["sweep_trials"],
        side=REPORT_SIDE,
        code=code("beyond_report"),
    script:
        "../scripts/beyond_report.py"
