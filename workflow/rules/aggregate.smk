rule aggregate:
    """Ensemble mean and SD over trials: the result tables."""
    input:
        errors=expand("results/errors/{method}/{trial}.csv", method=ALL_METHODS, trial=TRIALS),
    output:
        angle_errors=report("results/tables/joint_angle_errors.csv", caption="../report/joint_angle_errors.rst", category="Tables"),
        dislocation=report("results/tables/joint_dislocation.csv", caption="../report/joint_dislocation.rst", category="Tables"),
        centres=report("results/tables/joint_centre_errors.csv", caption="../report/joint_centre_errors.rst", category="Tables"),
        paper=report("results/tables/paper_comparison.csv", caption="../report/paper_comparison.rst", category="Tables"),
        convergence=report("results/tables/convergence.csv", caption="../report/convergence.rst", category="Tables"),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        "results/logs/aggregate.log",
    params:
        methods=ALL_METHODS,
        seed=config["seed"],
        trials=TRIALS,
        side="left" if config["data"]["side"] == "left" else "right",
        code=code("aggregate"),
    script:
        "../scripts/aggregate.py"
