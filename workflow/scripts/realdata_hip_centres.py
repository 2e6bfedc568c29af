"""Snakemake wrapper: both real trials by GOM with every hip-centre rule, against OpenSim IK and Plug-in Gait."""
import tempfile
from pathlib import Path

from bonepose.io.results import write_csv
from bonepose.joint_centres import HipCentre
from bonepose.labtrial import reconstruct_files
from bonepose.references import HIP_RULE_COLUMNS, hip_rule_rows, opensim_comparison, opensim_hip_centres, pig_comparison
from bonepose.scripting import log, run


def main() -> None:
    i, o = snakemake.input, snakemake.output
    rows = []
    with tempfile.TemporaryDirectory() as tmp:

        def gom(name: str, **kw):
            return reconstruct_files(out=Path(tmp) / name, side="both", **kw)

        os_in = dict(static=i.os_static, trial=i.os_trial, markers=i.os_map)
        harrington = None
        for rule in ("bell", "harrington", "hara", "functional", "given"):
            note = ""
            if rule == "given":  # OpenSim's own hip centres, in our pelvis frame from the Harrington run's pelvis
                hip = HipCentre("given", opensim_hip_centres(harrington.model, harrington.reconstruction.poses, harrington.time_s, i.os_body), source="OpenSim 4.6 scaled model")
                note = "OpenSim's scaled-model hip centres"
            else:
                hip = HipCentre(rule)
            r = gom(f"os_{rule}", hip=hip, functional_fallback="harrington" if rule == "functional" else None, **os_in)
            if rule == "functional":
                note = "; ".join(r.summary["joint_centres"]["warnings"]) or "SCoRE from the walk"
            if rule == "harrington":
                harrington = r
            table, _ = opensim_comparison(r.model, r.reconstruction.poses, r.time_s, i.os_ik, i.os_body)
            rows += hip_rule_rows("opensim_ik", rule, r.model, table, note)
            log.info("subject01 with %s hip centres", rule)
        pig_in = dict(static=i.pig_static, trial=i.pig_trial, markers=i.pig_map, vsk=i.pig_vsk)
        for rule in ("bell", "harrington", "hara"):
            r = gom(f"pig_{rule}", hip=HipCentre(rule), **pig_in)
            table, _ = pig_comparison(r.model, r.reconstruction.poses, r.time_s, i.pig_trial)
            rows += hip_rule_rows("plugin_gait", rule, r.model, table)
            log.info("Plug-in Gait sample with %s hip centres", rule)
    write_csv(o.table, {c: [row[c] for row in rows] for c in HIP_RULE_COLUMNS})


run(main, snakemake.log[0])
