# The cohort workflow's sheets, lists and helpers (the rules: cohort.smk).
# The cohort workflow (snakemake --configfile config/cohort.yaml): a lab's subjects and trials from two
# sample sheets. Per subject: calibrate; per trial: reconstruct, events and cycles; per subject: the cycle
# averages per condition, the report figures and the trials' recordings; then the cohort's tables.
# Every rule of one subject is in the group `cohort_subject`, so a cluster runs a subject in one job.
import os
import re
import sys
from pathlib import Path

import pandas as pd
from snakemake.utils import validate

from bonepose._workflow.codehash import code_hash
from bonepose.exceptions import InputError
from bonepose.lab.pipeline import CALIBRATION_OUTPUTS, OUTPUTS
from bonepose.cgm1.conform import CONFORM_OUTPUTS
from bonepose.cgm1.pipeline import CGM1_OUTPUTS
from bonepose.osim.pipeline import OSIM_OUTPUTS
from bonepose.cohort.sheets import load_sheets
from bonepose.lab.options import TrialOptions

COHORT = config["cohort"]
validate(COHORT, "../schemas/cohort.schema.yaml")
try:  # every file, identifier and link checked, the row and column named, before any job
    SUBJECTS, TRIAL_ROWS = load_sheets(COHORT["subjects"], COHORT["trials"])
except InputError as e:
    sys.exit(f"bonepose: error: {e}")
# the catalog's convention: both sheets against their JSON schemas too
for sheet, schema in ((COHORT["subjects"], "subjects"), (COHORT["trials"], "trials")):
    validate(pd.read_csv(sheet, sep="\t", dtype=str, keep_default_na=False), f"../schemas/{schema}.schema.yaml")

try:  # the config's reconstruction options, checked as `bonepose reconstruct` checks them, before any job
    TrialOptions(method=COHORT["method"], filter_hz=COHORT.get("filter_hz"), fill_gaps=COHORT.get("fill_gaps"))
except InputError as e:
    sys.exit(f"bonepose: error: the cohort config: {e}")

CR = COHORT["results"].rstrip("/")
# one results folder holds one cohort's run: its sheets are recorded there at the run's start, and a run of other sheets
# into it is refused (their outputs would stand beside this one's)
OWNER = Path(CR) / ".cohort_sheets"
# (relative to the results folder, so that a copy of the whole project holds the same bytes)
SHEETS = "".join(f"{os.path.relpath(Path(COHORT[k]).resolve(), Path(CR).resolve())}\n" for k in ("subjects", "trials"))
if OWNER.is_file() and OWNER.read_text(encoding="utf-8") != SHEETS:
    sys.exit(
        f"bonepose: error: {CR}: results: it holds the run of other sheets ({OWNER.read_text(encoding='utf-8').split(chr(10))[0]} ...); "
        "give the cohort another results folder, or remove this one"
    )


onstart:
    OWNER.parent.mkdir(parents=True, exist_ok=True)
    OWNER.write_text(SHEETS, encoding="utf-8")

SUBJECT = {s.subject: s for s in SUBJECTS}
TRIALS_OF = {s: [t for t in TRIAL_ROWS if t.subject == s] for s in SUBJECT}
TRIAL = {(t.subject, t.trial): t for t in TRIAL_ROWS}
CONDITIONS_OF = {s: list(dict.fromkeys(t.condition for t in ts)) for s, ts in TRIALS_OF.items()}
# what a trial's reconstruction writes: `bonepose reconstruct`'s outputs without the recording (the subject's
# record job writes it, rerun's import costing more than a trial) and the report figure (the subject's are
# drawn per condition), and with the markers it reconstructed from, which the recording shows
TRIAL_FILES = [f for f in OUTPUTS if f != "recording.rrd" and not f.startswith("kinematics.")] + ["markers.parquet"]
SUBJECT_TABLES = ["cycles_by_condition.csv", "spatiotemporal.csv", "kinematics.csv"]
# the trials of subjects on `model: cgm1`, also through Plug-in Gait frame by frame (<trial>/cgm1/), and those with a
# `reference`, compared with its Nexus outputs (<trial>/conformance/, and the cohort's conformance table and figure)
CGM1_TRIALS = [t for t in TRIAL_ROWS if SUBJECT[t.subject].model == "cgm1"]
REFERENCED = [t for t in TRIAL_ROWS if t.reference is not None and t.reference.suffix.lower() == ".c3d"]
# the trials of subjects with their own OpenSim model (`osim`), also solved by OpenSim's IK on it (<trial>/osim/), and
# those with a `reference` .mot, compared with it (<trial>/osim/osim_conformance.csv, and the cohort's table)
OSIM_TRIALS = [t for t in TRIAL_ROWS if SUBJECT[t.subject].osim is not None]
OSIM_REFERENCED = [t for t in OSIM_TRIALS if t.reference is not None and t.reference.suffix.lower() in (".mot", ".sto")]
COHORT_TABLES = ["spatiotemporal.csv", "kinematics.csv", "trials.csv"]


def cohort_code(script: str) -> str:
    """Hash of the bonepose sources that the script imports: a change to the library reruns its jobs."""
    return code_hash(Path(workflow.basedir) / "workflow" / "scripts" / f"{script}.py")


def trial_outputs(subject: str) -> list[str]:
    return [f"{CR}/{subject}/{t.trial}/{f}" for t in TRIALS_OF[subject] for f in TRIAL_FILES]


def optional(path) -> list[str]:
    return [str(path)] if path is not None else []


COHORT_OUT = (
    [f"{CR}/{s}/{t.trial}/{f}" for s in SUBJECT for t in TRIALS_OF[s] for f in [*TRIAL_FILES, "recording.rrd"]]
    + [f"{CR}/{s}/{f}" for s in SUBJECT for f in SUBJECT_TABLES]
    + [f"{CR}/{s}/kinematics_{c}.{ext}" for s in SUBJECT for c in CONDITIONS_OF[s] for ext in ("png", "svg")]
    + [f"{CR}/tables/{f}" for f in COHORT_TABLES]
    + [f"{CR}/{t.subject}/{t.trial}/cgm1/{f}" for t in CGM1_TRIALS for f in CGM1_OUTPUTS]
    + [f"{CR}/{t.subject}/{t.trial}/conformance/{f}" for t in REFERENCED for f in CONFORM_OUTPUTS]
    + ([f"{CR}/tables/conformance.csv", f"{CR}/figures/conformance.png", f"{CR}/figures/conformance.svg"] if REFERENCED else [])
    + [f"{CR}/{t.subject}/{t.trial}/osim/{f}" for t in OSIM_TRIALS for f in OSIM_OUTPUTS]
    + [f"{CR}/{t.subject}/{t.trial}/osim/osim_conformance.csv" for t in OSIM_REFERENCED]
    + ([f"{CR}/tables/osim_conformance.csv"] if OSIM_REFERENCED else [])
)
