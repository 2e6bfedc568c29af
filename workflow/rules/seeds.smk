# How much the paper's numbers move with the seed: the default experiment (the
# paper's methods, config's trials and artefact) at each seed of seed_study.
# The paper's own outputs do not depend on it.
rule seed_study:
    """The paper's tables at every seed: each cell's spread across seeds, and per seed the paper's orderings."""
    input:
        model=rules.calibrate.output.model,
        poses=rules.truth.output.poses,
        markers=rules.truth.output.markers,
        meta=rules.truth.output.meta,
    output:
        cells=report("results/tables/seed_robustness.csv", caption="../report/seed_robustness.rst", category="Seeds"),
        orderings=report("results/tables/seed_orderings.csv", caption="../report/seed_orderings.rst", category="Seeds"),
        summary=report("results/seeds/seed_robustness.md", caption="../report/seed_summary.rst", category="Seeds"),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
        cpus_per_task=1,
    log:
        log_of("seed_study"),
    benchmark:
        bench_of("seed_study")
    params:
        seeds=SEED_STUDY.get("seeds", []),
        trials=config["trials"],
        artefact=config["artefact"],
        gom=config["gom"],
        side=REPORT_SIDE,
        code=code("seed_study"),
    script:
        "../scripts/seed_study.py"
