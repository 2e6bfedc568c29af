# Config validation, the trial list, the code hash and the output lists.
from pathlib import Path

from snakemake.utils import validate

validate(config, "../schemas/config.schema.yaml")

from bonepose.codehash import code_hash
from bonepose.experiment import trial_names  # a light import

TRIALS = trial_names(int(config["trials"]))
METHODS = list(config["methods"])
# The peers (OpenSim IK, biorbd) are reconstructions like the methods once run.
PEERS = list(config.get("peers", []))
ALL_METHODS = METHODS + PEERS
TABLE_NAMES = ["joint_angle_errors", "joint_dislocation", "joint_centre_errors", "paper_comparison", "convergence"]
TABLES = expand("results/tables/{name}.csv", name=TABLE_NAMES)
# frames/s per method and peer; a measurement, so not regression-checked
PEER_TABLES = ["results/tables/speed.csv", "results/tables/peer_agreement.csv"] if PEERS else []
if PEERS and "gom" not in METHODS:
    raise ValueError("config.yaml: peers are compared with GOM, so methods must include gom")
FIGURE_NAMES = ["fig1_typical_trial", "fig2_angle_errors", "fig3_joint_centres"]
RECORDINGS = expand("results/recordings/{trial}.rrd", trial=TRIALS)
FIGURES = expand("results/figures/{name}.{ext}", name=FIGURE_NAMES, ext=["png", "svg"])


def code(script: str) -> str:
    """Hash of the bonepose sources that workflow/scripts/<script>.py imports.

    Used as a param, so that a change to the library reruns exactly the jobs
    whose code changed (Snakemake does not track an installed package).
    """
    return code_hash(Path(workflow.basedir) / "workflow" / "scripts" / f"{script}.py")
