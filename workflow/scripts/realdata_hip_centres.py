"""Snakemake wrapper: both real trials by GOM with every hip-centre rule, against OpenSim IK and Plug-in Gait."""
import tempfile
from pathlib import Path

import numpy as np

from bonepose.io.results import write_csv
from bonepose.joint_centres import HipCentre
from bonepose.labtrial import reconstruct_files
from bonepose.references import HIP_RULE_COLUMNS, hip_rule_rows, opensim_comparison, opensim_hip_centres, pig_comparison
from bonepose.scripting import log, run


def _shifts(summary: dict) -> str:
    """gom_sc's estimated moves of the hip centres (mm, pelvis frame), for the table's note."""
    shift = summary["joint_centres"]["self_calibration"]["shift_mm"]
    return "gom_sc moved the centres by " + ", ".join(f"{k} {v:+.1f}" for k, v in shift.items()) + " mm"


def main() -> None:
    i, o = snakemake.input, snakemake.output
    rows = []
    with tempfile.TemporaryDirectory() as tmp:

        def gom(name: str, **kw):
            return reconstruct_files(out=Path(tmp) / name, side="both", **kw)

        os_in = dict(static=i.os_static, trial=i.os_trial, markers=i.os_map)

        def compare(rule: str, r, note: str) -> None:
            table, _ = opensim_comparison(r.model, r.reconstruction.poses, r.time_s, i.os_ik, i.os_body)
            rows.extend(hip_rule_rows("opensim_ik", rule, r.model, table, note))
            log.info("subject01 with %s hip centres", rule)

        for knee in ("epicondyles", "sara"):
            tag = "" if knee == "epicondyles" else "+sara"
            for rule in ("bell", "harrington", "hara", "functional"):
                if knee == "sara" and rule != "harrington":
                    continue
                r = gom(f"os_{rule}{tag}", hip=HipCentre(rule), knee=knee, functional_fallback="harrington" if rule == "functional" else None, **os_in)
                note = ("; ".join(r.summary["joint_centres"]["warnings"]) or "SCoRE from the walk") if rule == "functional" else ("SARA knee axes from the walk" if tag else "")
                compare(rule + tag, r, note)
                if rule == "harrington":
                    harrington = r
            # OpenSim's own hip centres, in the pelvis frame of the run that uses them: started from the Harrington
            # run's pelvis, and taken again from each run's own until they move by less than 0.1 mm
            r, moved, rounds = harrington, float("inf"), 0
            previous = None
            while moved > 1e-4 and rounds < 10:
                centres = opensim_hip_centres(r.model, r.reconstruction.poses, r.time_s, i.os_body)
                if previous is not None:
                    moved = max(float(np.max(np.abs(np.subtract(centres[s], previous[s])))) for s in centres)
                previous, rounds = centres, rounds + 1
                r = gom(f"os_given{tag}", hip=HipCentre("given", centres, source="OpenSim 4.6 scaled model"), knee=knee, **os_in)
            compare("given" + tag, r, f"OpenSim's scaled-model hip centres, self-consistent after {rounds} runs" + ("; SARA knee axes from the walk" if tag else ""))
        # the self-calibrated GOM, started from Harrington's centres with their prior
        r = gom("os_gom_sc", hip=HipCentre("harrington"), method="gom_sc", **os_in)
        compare("harrington+gom_sc", r, _shifts(r.summary))
        pig_in = dict(static=i.pig_static, trial=i.pig_trial, markers=i.pig_map, vsk=i.pig_vsk)
        for rule in ("bell", "harrington", "hara"):
            r = gom(f"pig_{rule}", hip=HipCentre(rule), **pig_in)
            table, _ = pig_comparison(r.model, r.reconstruction.poses, r.time_s, i.pig_trial)
            rows += hip_rule_rows("plugin_gait", rule, r.model, table)
            log.info("Plug-in Gait sample with %s hip centres", rule)
        r = gom("pig_gom_sc", hip=HipCentre("harrington"), method="gom_sc", **pig_in)
        table, _ = pig_comparison(r.model, r.reconstruction.poses, r.time_s, i.pig_trial)
        rows += hip_rule_rows("plugin_gait", "harrington+gom_sc", r.model, table, _shifts(r.summary))
    write_csv(o.table, {c: [row[c] for row in rows] for c in HIP_RULE_COLUMNS})


run(main, snakemake.log[0])
