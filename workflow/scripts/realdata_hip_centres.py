"""Snakemake wrapper: both real trials by GOM with every hip-centre rule, against OpenSim IK and Plug-in Gait
(bonepose.studies.hip_rules)."""

from bonepose._workflow.scripting import run
from bonepose.io.tables import write_csv
from bonepose.lab.options import TrialOptions
from bonepose.studies.hip_rules import opensim_hip_rules, pig_hip_rules
from bonepose.studies.realdata import HIP_RULE_COLUMNS


def main() -> None:
    i, o = snakemake.input, snakemake.output
    options = TrialOptions(**snakemake.params.gom)
    rows = opensim_hip_rules(
        static=i.os_static, trial=i.os_trial, markers=i.os_map, ik=i.os_ik, body=i.os_body, options=options
    )
    rows += pig_hip_rules(static=i.pig_static, trial=i.pig_trial, markers=i.pig_map, vsk=i.pig_vsk, options=options)
    write_csv(o.table, {c: [row[c] for row in rows] for c in HIP_RULE_COLUMNS})


run(main, snakemake.log[0])
