"""Snakemake wrapper: one simulated trial's measured markers and its artefact draw."""
import json

from bonepose._atomic import atomic_write_text
from bonepose.experiment import load_truth, simulate_trial
from bonepose.io.results import write_markers
from bonepose.model import Model
from bonepose.scripting import log, run


def main() -> None:
    model = Model.load(snakemake.input.model)
    truth = load_truth(model, snakemake.input.meta.rsplit("/", 1)[0])
    p = snakemake.params
    cfg = {"seed": p.seed, "trials": p.trials, "artefact": p.artefact}
    trial = simulate_trial(model, truth, cfg, int(p.index))
    write_markers(snakemake.output.markers, model.marker_labels, trial.markers, truth.time_s)
    a = trial.artefact
    doc = {
        "trial_index": int(p.index),
        "seed": int(p.seed),
        "markers": list(model.marker_labels),
        **a.to_dict(),
    }
    atomic_write_text(snakemake.output.artefact, json.dumps(doc, indent=1) + "\n")
    log.info("trial %d: max |artefact| %.4f m", p.index, float(abs(trial.markers - truth.markers).max()))


run(main, snakemake.log[0])
