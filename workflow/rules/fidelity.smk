# Which reading of the paper's simulation reproduces its dislocations (bonepose.studies.fidelity): a grid of
# readings on the reproduction's model and true motion. The list is in common.smk.
rule fidelity:
    """DM's and SOM's dislocations under every reading of the grid, DM's under every marker triplet, and the figure."""
    input:
        model=rules.calibrate.output.model,
        poses=rules.truth.output.poses,
        meta=rules.truth.output.meta,
    output:
        table=report("results/tables/fidelity.csv", caption="../report/fidelity_table.rst", category="Fidelity"),
        triplets=report("results/tables/fidelity_dm_triplets.csv", caption="../report/fidelity_triplets.rst", category="Fidelity"),
        figure=report("results/figures/fidelity.png", caption="../report/fidelity_figure.rst", category="Fidelity"),
        figure_svg="results/figures/fidelity.svg",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
        cpus_per_task=1,
    log:
        log_of("fidelity"),
    benchmark:
        bench_of("fidelity")
    params:
        seed=config["seed"],
        fidelity=FIDELITY,
        artefact=config["artefact"],
        code=code("fidelity"),
    script:
        "../scripts/fidelity.py"
