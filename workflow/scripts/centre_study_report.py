"""Snakemake wrapper: SCoRE's error against the artefact's amplitude, and the centre study's answers in words."""

import numpy as np

from bonepose._shared.atomic import atomic_write_text
from bonepose._workflow.scripting import run
from bonepose.angles import joint_angles
from bonepose.experiment.settings import ArtefactSettings, SimulationSettings
from bonepose.experiment.simulation import load_truth
from bonepose.io.tables import read_csv, write_csv
from bonepose.model import Model
from bonepose.studies.centres import score_sweep, study_report


def main() -> None:
    i, p, o = snakemake.input, snakemake.params, snakemake.output
    model = Model.load(i.model)
    truth = load_truth(model, i.poses, i.markers, i.meta)
    sim = SimulationSettings(seed=int(p.seed), trials=int(p.trials), artefact=ArtefactSettings(**p.artefact))
    sweep = score_sweep(model, truth, sim, [float(s) for s in p.scales], ci_seed=int(p.seed))
    write_csv(o.sweep, sweep)
    summaries = {a: read_csv(f) for a, f in zip(p.artefacts, i.tables, strict=True)}
    tests = {a: read_csv(f) for a, f in zip(p.artefacts, i.tests, strict=True)}
    hip = np.degrees(joint_angles(model, truth.poses)["hip" + ("_l" if p.side == "left" else "_r")])
    hip_range = tuple(float(x) for x in np.ptp(hip, axis=0))
    atomic_write_text(
        o.summary,
        study_report(
            summaries, tests, sweep, offsets_m=[float(d) for d in p.offsets_m], hip_range_deg=hip_range, side=p.side
        ),
    )


run(main, snakemake.log[0])
