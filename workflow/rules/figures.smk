rule figures:
    """The equivalents of the paper's Figs 1-3 (PNG and SVG)."""
    input:
        unpack(by_method("results/angles/{method}/{trial}.csv", ALL_METHODS, TRIALS[:1])),
        angle_errors=rules.aggregate.output.angle_errors,
        dislocation=rules.aggregate.output.dislocation,
        centres=rules.aggregate.output.centres,
        truth_angles=rules.truth.output.angles,
    output:
        fig1_png=report("results/figures/fig1_typical_trial.png", caption="../report/fig1.rst", category="Figures"),
        fig1_svg="results/figures/fig1_typical_trial.svg",
        fig2_png=report("results/figures/fig2_angle_errors.png", caption="../report/fig2.rst", category="Figures"),
        fig2_svg="results/figures/fig2_angle_errors.svg",
        fig3_png=report("results/figures/fig3_joint_centres.png", caption="../report/fig3.rst", category="Figures"),
        fig3_svg="results/figures/fig3_joint_centres.svg",
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
        cpus_per_task=1,
    log:
        log_of("figures"),
    benchmark:
        bench_of("figures")
    params:
        methods=ALL_METHODS,
        typical=TRIALS[0],
        n_trials=len(TRIALS),
        side=REPORT_SIDE,
        code=code("figures"),
    script:
        "../scripts/figures.py"
