"""Snakemake wrapper: several methods on one artefact model's simulated trials, per-trial error records."""

from bonepose._workflow.scripting import log, run
from bonepose.experiment.settings import ArtefactSettings, SimulationSettings
from bonepose.experiment.simulation import load_truth, score_trials
from bonepose.io.tables import write_csv
from bonepose.methods.gom import GomOptions
from bonepose.model import Model
from bonepose.studies.beyond import long_records


def main() -> None:
    i, p = snakemake.input, snakemake.params
    model = Model.load(i.model)
    truth = load_truth(model, i.poses, i.markers, i.meta)
    artefact = ArtefactSettings(**p.artefact).with_model(p.model, float(p.rigid_fraction)).scaled(float(p.scale))
    sim = SimulationSettings(seed=int(p.seed), trials=int(p.trials), artefact=artefact)
    for method, out in zip(p.methods, snakemake.output.errors, strict=True):
        write_csv(out, long_records(score_trials(model, truth, sim, method, GomOptions(**p.gom))))
        log.info("%s: %d trials of %s artefact", method, sim.trials, artefact.model)


run(main, snakemake.log[0])
