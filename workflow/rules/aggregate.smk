rule aggregate:
    """Ensemble mean and SD over trials: the result tables."""
    input:
        unpack(by_method("results/errors/{method}/{trial}.csv", ALL_METHODS)),
    output:
        angle_errors=report("results/tables/joint_angle_errors.csv", caption="../report/joint_angle_errors.rst", category="Tables"),
        dislocation=report("results/tables/joint_dislocation.csv", caption="../report/joint_dislocation.rst", category="Tables"),
        centres=report("results/tables/joint_centre_errors.csv", caption="../report/joint_centre_errors.rst", category="Tables"),
        paper=report("results/tables/paper_comparison.csv", caption="../report/paper_comparison.rst", category="Tables"),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        log_of("aggregate"),
    benchmark:
        bench_of("aggregate")
    params:
        methods=ALL_METHODS,
        seed=config["seed"],
        side=REPORT_SIDE,
        code=code("aggregate"),
    script:
        "../scripts/aggregate.py"


rule convergence:
    """Per method: frames, frames flagged and mean iterations, from the poses' per-frame flags."""
    input:
        unpack(by_method("results/reconstructions/{method}/{trial}.parquet", ALL_METHODS)),
    output:
        convergence=report("results/tables/convergence.csv", caption="../report/convergence.rst", category="Tables"),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        log_of("convergence"),
    benchmark:
        bench_of("convergence")
    params:
        methods=ALL_METHODS,
        code=code("convergence"),
    script:
        "../scripts/convergence.py"
