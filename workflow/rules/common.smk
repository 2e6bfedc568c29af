# Config validation, the trial and method lists, the code hash, input functions and the output lists.
from pathlib import Path

from snakemake.utils import validate

validate(config, "../schemas/config.schema.yaml")

import sys

from bonepose._workflow.codehash import code_hash
from bonepose.exceptions import InputError
from bonepose.experiment.settings import TruthSettings
from bonepose.experiment.simulation import trial_names  # a light import

try:  # the settings a job would refuse, refused before any job (one line, not a job's traceback)
    TruthSettings(**config["truth"])
except InputError as e:
    sys.exit(f"bonepose: error: config.yaml: {e}")

TRIALS = trial_names(int(config["trials"]))
METHODS = list(config["methods"])
# The peers (OpenSim IK, biorbd) are reconstructions like the methods once run.
PEERS = list(config["peers"])
ALL_METHODS = METHODS + PEERS
if "gom_sc" in METHODS:
    sys.exit("bonepose: error: config.yaml: methods: gom_sc calibrates its own joint centres per trial, so its poses belong to a model of their own; run it in beyond.methods or the centre study, not among the paper's methods")
if PEERS and "gom" not in METHODS:
    sys.exit("bonepose: error: config.yaml: peers: they are compared with GOM, so methods must include gom")
# The side the paper's comparison, the figures and the beyond report show: the
# modelled side, and with `side: both` the right (the paper's). The tables hold
# every modelled side.
REPORT_SIDE = "left" if config["data"]["side"] == "left" else "right"

TABLE_NAMES = ["joint_angle_errors", "joint_dislocation", "joint_centre_errors", "paper_comparison", "convergence"]
TABLES = expand("results/tables/{name}.csv", name=TABLE_NAMES)
# frames/s per method and peer; a measurement, so not regression-checked
PEER_TABLES = ["results/tables/speed.csv", "results/tables/peer_agreement.csv"] if PEERS else []
FIGURE_NAMES = ["fig1_typical_trial", "fig2_angle_errors", "fig3_joint_centres"]
RECORDINGS = expand("results/recordings/{trial}.rrd", trial=TRIALS)
FIGURES = expand("results/figures/{name}.{ext}", name=FIGURE_NAMES, ext=["png", "svg"])

# Beyond the paper (beyond.smk): GOM's variants and the classic methods under
# three artefact models, and a sweep of the amplitude limit.
BEYOND = config["beyond"]
BEYOND_ON = bool(BEYOND["enabled"])
BEYOND_ARTEFACTS = list(BEYOND["artefact_models"]) if BEYOND_ON else []
BEYOND_METHODS = list(BEYOND["methods"]) if BEYOND_ON else []
BEYOND_SCALES = [f"{float(s):g}" for s in BEYOND["amplitude_scales"]] if BEYOND_ON else []
if BEYOND_ON and "gom" not in BEYOND_METHODS:
    raise ValueError("config.yaml: beyond.methods must include gom, the reference of the paired tests")
BEYOND_OUT = (
    expand("results/tables/beyond_{artefact}.csv", artefact=BEYOND_ARTEFACTS)
    + expand("results/tables/beyond_{artefact}_vs_gom.csv", artefact=BEYOND_ARTEFACTS)
    + expand("results/figures/beyond_{artefact}_angle_errors.{ext}", artefact=BEYOND_ARTEFACTS, ext=["png", "svg"])
    + (["results/beyond/does_anything_beat_gom.md", "results/figures/beyond_amplitude_sweep.png", "results/figures/beyond_amplitude_sweep.svg"] if BEYOND_ON else [])
)

# The seed study (seeds.smk): the default experiment at many seeds.
SEED_STUDY = config["seed_study"]
SEEDS_ON = bool(SEED_STUDY["enabled"])
SEEDS_OUT = (
    ["results/tables/seed_robustness.csv", "results/tables/seed_orderings.csv", "results/seeds/seed_robustness.md"] if SEEDS_ON else []
)

# The centre study (centres.smk): the hip centre displaced, every method on the same trials.
CENTRES = config["centre_study"]
CENTRES_ON = bool(CENTRES["enabled"])
CENTRE_ARTEFACTS = list(CENTRES["artefact_models"]) if CENTRES_ON else []
CENTRES_OUT = (
    expand("results/tables/centre_study_{artefact}.csv", artefact=CENTRE_ARTEFACTS)
    + expand("results/tables/centre_study_{artefact}_vs_gom.csv", artefact=CENTRE_ARTEFACTS)
    + expand("results/figures/centre_study_{artefact}.{ext}", artefact=CENTRE_ARTEFACTS, ext=["png", "svg"])
    + (["results/tables/centre_study_score_sweep.csv", "results/centre_study/joint_centre_error.md"] if CENTRES_ON else [])
)

# The CGM1 study (cgm1.smk): GOM on CGM1 against Plug-in Gait's frame-by-frame CGM1.
CGM1_STUDY = config["cgm1_study"]
CGM1_ON = bool(CGM1_STUDY["enabled"])
CGM1_OUT = (
    ["results/tables/cgm1_study.csv", "results/tables/cgm1_study_vs_pig.csv", "results/figures/cgm1_study.png", "results/figures/cgm1_study.svg"]
    if CGM1_ON
    else []
)

# The fidelity stage (fidelity.smk): which reading of the paper's simulation gives its dislocations.
FIDELITY = config["fidelity"]
FIDELITY_ON = bool(FIDELITY["enabled"])
if FIDELITY_ON and int(FIDELITY["sample"]) > int(FIDELITY["trials"]):
    raise ValueError("config.yaml: fidelity.sample is the first trials of fidelity.trials, so it cannot be more")
FIDELITY_OUT = (
    ["results/tables/fidelity.csv", "results/tables/fidelity_dm_triplets.csv", "results/figures/fidelity.png", "results/figures/fidelity.svg"]
    if FIDELITY_ON
    else []
)

# Real trials (realdata.smk): GOM on both legs beside OpenSim IK and Plug-in Gait.
REALDATA_ON = bool(config["realdata"]["enabled"])
REALDATA = (
    [
        "results/tables/realdata_opensim.csv",
        "results/figures/realdata_opensim.png",
        "results/tables/realdata_pig.csv",
        "results/figures/realdata_pig.png",
        "results/tables/realdata_hip_centres.csv",
        "results/tables/realdata_cgm1.csv",
        "results/figures/realdata_cgm1.png",
        "results/tables/realdata_events.csv",
        "results/figures/kinematics_subject01.png",
        "results/figures/kinematics_pig.png",
    ]
    if REALDATA_ON
    else []
)


wildcard_constraints:
    trial=r"trial\d+",
    method="|".join(METHODS),
    peer="|".join(PEERS) if PEERS else "(?!)",  # matches nothing without peers
    anymethod="|".join(ALL_METHODS),
    artefact="|".join(sorted(set(BEYOND_ARTEFACTS) | set(CENTRE_ARTEFACTS))) or "(?!)",
    scale="|".join(s.replace(".", r"\.") for s in BEYOND_SCALES) if BEYOND_SCALES else "(?!)",


def code(script: str) -> str:
    """Hash of the bonepose sources that workflow/scripts/<script>.py imports.

    Used as a param, so that a change to the library reruns exactly the jobs
    whose code changed (Snakemake does not track an installed package).
    """
    return code_hash(Path(workflow.basedir) / "workflow" / "scripts" / f"{script}.py")


def by_method(pattern: str, methods: list[str], trials: list[str] = TRIALS, prefix: str = ""):
    """An input function: {prefix + method: [pattern for each trial]}, for `unpack()`."""
    return lambda wc: {prefix + m: expand(pattern, method=m, trial=trials) for m in methods}


def log_of(name: str) -> str:
    return f"results/logs/{name}.log"


def bench_of(name: str) -> str:
    """A job's benchmark file: in a hidden folder, since `snakemake --list-untracked` counts no benchmark file as the DAG's."""
    return f"results/.benchmarks/{name}.tsv"
