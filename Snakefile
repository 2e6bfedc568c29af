# bonepose: reproduce Lu & O'Connor (1999) from config.yaml.
#   snakemake --cores all                      # the whole paper, and the stages beyond it
#   snakemake paper --cores all                # the paper's reproduction alone (its tables, Figs 1-3, recordings)
#   snakemake --report results/report.html     # the captioned HTML report
# and, with a `cohort` section (config/cohort.yaml), a lab's subjects and trials from two sample sheets:
#   snakemake --configfile config/cohort.yaml --cores all
from snakemake.utils import min_version

min_version("9.0")


configfile: "config.yaml"


# The image that Containerfile builds (`podman build -t bonepose -f Containerfile .`),
# used only where a run asks for containers (--software-deployment-method apptainer).
container: "docker://localhost/bonepose:latest"


if "cohort" in config:

    report: "workflow/report/cohort.rst"

    include: "workflow/rules/cohort_common.smk"
    include: "workflow/rules/cohort.smk"

    rule all:
        input:
            COHORT_OUT,

else:

    report: "workflow/report/workflow.rst"


    include: "workflow/rules/common.smk"
    include: "workflow/rules/calibrate.smk"
    include: "workflow/rules/truth.smk"
    include: "workflow/rules/simulate.smk"
    include: "workflow/rules/reconstruct.smk"
    include: "workflow/rules/peers.smk"
    include: "workflow/rules/errors.smk"
    include: "workflow/rules/aggregate.smk"
    include: "workflow/rules/figures.smk"
    include: "workflow/rules/record.smk"
    include: "workflow/rules/realdata.smk"
    include: "workflow/rules/beyond.smk"
    include: "workflow/rules/seeds.smk"
    include: "workflow/rules/centres.smk"
    include: "workflow/rules/cgm1.smk"
    include: "workflow/rules/fidelity.smk"


    rule all:
        input:
            TABLES,
            FIGURES,
            "results/truth/angles.csv",
            RECORDINGS,
            REALDATA,
            PEER_TABLES,
            BEYOND_OUT,
            SEEDS_OUT,
            CENTRES_OUT,
            CGM1_OUT,
            FIDELITY_OUT,

    rule paper:
        """The paper's reproduction alone: calibration, truth, the 20 trials by every method, the tables, Figs 1-3 and the recordings."""
        input:
            TABLES,
            FIGURES,
            "results/truth/angles.csv",
            RECORDINGS,
