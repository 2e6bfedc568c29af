"""Snakemake wrapper: one simulated trial's measured markers and its artefact draw."""

from bonepose._workflow.scripting import log, run
from bonepose.experiment.settings import ArtefactSettings, SimulationSettings
from bonepose.experiment.simulation import load_truth, save_artefact, simulate_trial
from bonepose.io.poses import write_markers
from bonepose.model import Model


def main() -> None:
    i, p = snakemake.input, snakemake.params
    model = Model.load(i.model)
    truth = load_truth(model, i.poses, i.markers, i.meta)
    sim = SimulationSettings(seed=int(p.seed), trials=int(p.trials), artefact=ArtefactSettings(**p.artefact))
    trial = simulate_trial(model, truth, sim, int(p.index))
    write_markers(snakemake.output.markers, model.marker_labels, trial.markers, truth.time_s)
    save_artefact(snakemake.output.artefact, trial, sim, model.marker_labels)
    log.info("trial %d: max |artefact| %.4f m", p.index, float(abs(trial.markers - truth.markers).max()))


run(main, snakemake.log[0])
