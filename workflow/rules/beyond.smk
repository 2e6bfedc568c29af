# Beyond the paper: GOM against its variants (gom_ks, gom_irls, gom_hinge) and
# the classic methods, under three artefact models (a wildcard), with
# bootstrap CIs and paired tests, and an amplitude sweep. The paper's own
# outputs do not depend on any of it.
BEYOND = config.get("beyond", {"enabled": False})
BEYOND_ON = bool(BEYOND.get("enabled", False))
BEYOND_ARTEFACTS = list(BEYOND.get("artefact_models", []))
BEYOND_METHODS = list(BEYOND.get("methods", []))
BEYOND_SCALES = [f"{float(s):g}" for s in BEYOND.get("amplitude_scales", [])]
BEYOND_OUT = (
    expand("results/tables/beyond_{artefact}.csv", artefact=BEYOND_ARTEFACTS)
    + expand("results/tables/beyond_{artefact}_vs_gom.csv", artefact=BEYOND_ARTEFACTS)
    + expand("results/figures/beyond_{artefact}_angle_errors.png", artefact=BEYOND_ARTEFACTS)
    + (["results/figures/beyond_amplitude_sweep.png"] if BEYOND_SCALES else [])
    + ["results/beyond/does_anything_beat_gom.md"]
    if BEYOND_ON
    else []
)
if BEYOND_ON and "gom" not in BEYOND_METHODS:
    raise ValueError("config.yaml: beyond.methods must include gom, the reference of the paired tests")


rule beyond_errors:
    """Every beyond method on this artefact model's trials: per-trial error records."""
    input:
        model=rules.calibrate.output.model,
        truth=rules.truth.output.poses,
    output:
        errors=expand("results/beyond/{{artefact}}/errors/{method}.csv", method=BEYOND_METHODS),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
        cpus_per_task=1,
    log:
        "results/logs/beyond/{artefact}.log",
    wildcard_constraints:
        artefact="|".join(BEYOND_ARTEFACTS) if BEYOND_ARTEFACTS else "(?!)",
    params:
        methods=BEYOND_METHODS,
        seed=config["seed"],
        trials=BEYOND.get("trials", 100),
        artefact=lambda wc: {**config["artefact"], "model": wc.artefact, "rigid_fraction": BEYOND.get("rigid_fraction", 0.7)},
        gom=config["gom"],
        code=code("beyond_errors"),
    script:
        "../scripts/beyond_errors.py"


rule beyond_sweep:
    """Every beyond method under the sinusoid with its amplitude limits scaled."""
    input:
        model=rules.calibrate.output.model,
        truth=rules.truth.output.poses,
    output:
        errors=expand("results/beyond/sweep/{{scale}}/errors/{method}.csv", method=BEYOND_METHODS),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
        cpus_per_task=1,
    log:
        "results/logs/beyond/sweep_{scale}.log",
    wildcard_constraints:
        scale="|".join(s.replace(".", r"\.") for s in BEYOND_SCALES) if BEYOND_SCALES else "(?!)",
    params:
        methods=BEYOND_METHODS,
        seed=config["seed"],
        trials=BEYOND.get("sweep_trials", 20),
        artefact=lambda wc: {
            **config["artefact"],
            "model": "sinusoid",
            "amplitude_max_m": {k: float(v) * float(wc.scale) for k, v in config["artefact"]["amplitude_max_m"].items()},
        },
        gom=config["gom"],
        code=code("beyond_errors"),
    script:
        "../scripts/beyond_errors.py"


rule beyond_tables:
    """One artefact model's ensemble table with 95% bootstrap CIs, and the paired tests against GOM."""
    input:
        errors=expand("results/beyond/{{artefact}}/errors/{method}.csv", method=BEYOND_METHODS),
    output:
        table=report("results/tables/beyond_{artefact}.csv", caption="../report/beyond_table.rst", category="Beyond the paper", subcategory="{artefact}"),
        tests=report("results/tables/beyond_{artefact}_vs_gom.csv", caption="../report/beyond_tests.rst", category="Beyond the paper", subcategory="{artefact}"),
        figure=report("results/figures/beyond_{artefact}_angle_errors.png", caption="../report/beyond_figure.rst", category="Beyond the paper", subcategory="{artefact}"),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        "results/logs/beyond/tables_{artefact}.log",
    wildcard_constraints:
        artefact="|".join(BEYOND_ARTEFACTS) if BEYOND_ARTEFACTS else "(?!)",
    params:
        methods=BEYOND_METHODS,
        seed=config["seed"],
        side="left" if config["data"]["side"] == "left" else "right",
        code=code("beyond_tables"),
    script:
        "../scripts/beyond_tables.py"


rule beyond_report:
    """'Does anything beat GOM?' in plain words, and the amplitude-sweep figure."""
    input:
        tests=expand("results/tables/beyond_{artefact}_vs_gom.csv", artefact=BEYOND_ARTEFACTS),
        sweep=expand("results/beyond/sweep/{scale}/errors/{method}.csv", scale=BEYOND_SCALES, method=BEYOND_METHODS),
    output:
        summary=report("results/beyond/does_anything_beat_gom.md", caption="../report/beyond_summary.rst", category="Beyond the paper"),
        sweep=report("results/figures/beyond_amplitude_sweep.png", caption="../report/beyond_sweep.rst", category="Beyond the paper"),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
        cpus_per_task=1,
    log:
        "results/logs/beyond/report.log",
    params:
        artefacts=BEYOND_ARTEFACTS,
        methods=BEYOND_METHODS,
        scales=BEYOND_SCALES,
        sweep_trials=BEYOND.get("sweep_trials", 20),
        side="left" if config["data"]["side"] == "left" else "right",
        code=code("beyond_report"),
    script:
        "../scripts/beyond_report.py"
