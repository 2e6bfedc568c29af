"""Snakemake wrapper: several methods on one artefact model's simulated trials, per-trial error records."""
from bonepose.experiment import beyond_records, load_truth
from bonepose.io.results import write_csv
from bonepose.model import Model
from bonepose.scripting import log, run


def main() -> None:
    p = snakemake.params
    model = Model.load(snakemake.input.model)
    truth = load_truth(model, snakemake.input.truth.rsplit("/", 1)[0])
    cfg = {"seed": int(p.seed), "trials": int(p.trials), "artefact": dict(p.artefact)}
    for method, out in zip(p.methods, snakemake.output.errors):
        write_csv(out, beyond_records(model, truth, cfg, method, dict(p.gom)))
        log.info("%s: %d trials of %s artefact", method, cfg["trials"], cfg["artefact"]["model"])


run(main, snakemake.log[0])
