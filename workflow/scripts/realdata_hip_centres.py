"""Snakemake wrapper: both real trials by GOM with every hip-centre rule, against OpenSim IK and Plug-in Gait."""

import tempfile
from pathlib import Path

import numpy as np

from bonepose._workflow.scripting import log, run
from bonepose.calibration.hip_centre import HipCentre
from bonepose.io.tables import write_csv
from bonepose.lab.options import CalibrationOptions, OutputOptions, TrialInputs, TrialOptions
from bonepose.lab.pipeline import reconstruct_files
from bonepose.studies.realdata import (
    HIP_RULE_COLUMNS,
    hip_rule_rows,
    opensim_comparison,
    opensim_hip_centres,
    pig_comparison,
    pig_hip_centres,
)


def _shifts(summary: dict) -> str:
    """gom_sc's estimated moves of the hip centres (mm, pelvis frame), for the table's note."""
    shift = summary["joint_centres"]["self_calibration"]["shift_mm"]
    return "gom_sc moved the centres by " + ", ".join(f"{k} {v:+.1f}" for k, v in shift.items()) + " mm"


def _given_until_still(first, centres_of, run_given):
    """A reference's own hip centres in the pelvis frame of the run that uses them: taken from ``first``'s pelvis, then
    again from each run's own, until they move by less than 0.1 mm; the last run and the number of runs."""
    r, moved, rounds, previous = first, float("inf"), 0, None
    while moved > 1e-4 and rounds < 10:
        centres = centres_of(r)
        if previous is not None:
            moved = max(float(np.max(np.abs(np.subtract(centres[s], previous[s])))) for s in centres)
        previous, rounds = centres, rounds + 1
        r = run_given(centres)
    return r, rounds


def main() -> None:
    i, o = snakemake.input, snakemake.output
    rows = []
    with tempfile.TemporaryDirectory() as tmp:

        def gom(name: str, *, hip, knee="epicondyles", functional_fallback=None, method="gom", **files):
            calibration = CalibrationOptions(hip=hip, knee=knee, functional_fallback=functional_fallback)
            options = TrialOptions(method=method, side="both", calibration=calibration, **snakemake.params.gom)
            return reconstruct_files(TrialInputs(**files), options, Path(tmp) / name, OutputOptions(report=False))

        def functional_note(r) -> str:
            return "; ".join(r.summary["joint_centres"]["warnings"]) or "SCoRE from the movement trial"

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
                r = gom(
                    f"os_{rule}{tag}",
                    hip=HipCentre(rule),
                    knee=knee,
                    functional_fallback="harrington" if rule == "functional" else None,
                    **os_in,
                )
                compare(
                    rule + tag,
                    r,
                    functional_note(r) if rule == "functional" else ("SARA knee axes from the walk" if tag else ""),
                )
                if rule == "harrington":
                    harrington = r
            r, rounds = _given_until_still(
                harrington,
                lambda r: opensim_hip_centres(r.model, r.reconstruction.poses, r.time_s, i.os_body),
                lambda c, knee=knee, tag=tag: gom(
                    f"os_given{tag}", hip=HipCentre("given", c, source="OpenSim 4.6 scaled model"), knee=knee, **os_in
                ),
            )
            compare(
                "given" + tag,
                r,
                f"OpenSim's scaled-model hip centres, self-consistent after {rounds} runs"
                + ("; SARA knee axes from the walk" if tag else ""),
            )
        # the self-calibrated GOM, started from Harrington's centres with their prior
        r = gom("os_gom_sc", hip=HipCentre("harrington"), method="gom_sc", **os_in)
        compare("harrington+gom_sc", r, _shifts(r.summary))

        pig_in = dict(static=i.pig_static, trial=i.pig_trial, markers=i.pig_map, vsk=i.pig_vsk)

        def pig(rule: str, r, note: str = "") -> None:
            table, _ = pig_comparison(r.model, r.reconstruction.poses, r.time_s, i.pig_trial)
            rows.extend(hip_rule_rows("plugin_gait", rule, r.model, table, note))
            log.info("Plug-in Gait sample with %s hip centres", rule)

        for rule in ("bell", "harrington", "hara", "functional"):
            r = gom(
                f"pig_{rule}",
                hip=HipCentre(rule),
                functional_fallback="harrington" if rule == "functional" else None,
                **pig_in,
            )
            pig(rule, r, functional_note(r) if rule == "functional" else "")
            if rule == "harrington":
                harrington = r
        r, rounds = _given_until_still(
            harrington,
            lambda r: pig_hip_centres(r.reconstruction.poses, i.pig_trial),
            lambda c: gom("pig_given", hip=HipCentre("given", c, source="Plug-in Gait (RFEP, LFEP)"), **pig_in),
        )
        pig("given", r, f"Plug-in Gait's own hip centres (RFEP, LFEP), self-consistent after {rounds} runs")
        r = gom("pig_gom_sc", hip=HipCentre("harrington"), method="gom_sc", **pig_in)
        pig("harrington+gom_sc", r, _shifts(r.summary))
    write_csv(o.table, {c: [row[c] for row in rows] for c in HIP_RULE_COLUMNS})


run(main, snakemake.log[0])
