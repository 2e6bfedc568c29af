"""Snakemake wrapper: the centre study's methods on one artefact model's trials under every displacement."""

from bonepose._workflow.scripting import log, run
from bonepose.experiment.settings import ArtefactSettings, SimulationSettings
from bonepose.experiment.simulation import load_truth
from bonepose.io.tables import write_csv
from bonepose.methods.gom import GomOptions
from bonepose.model import Model
from bonepose.studies.centres import conditions, study_records


def main() -> None:
    i, p = snakemake.input, snakemake.params
    model = Model.load(i.model)
    truth = load_truth(model, i.poses, i.markers, i.meta)
    artefact = ArtefactSettings(**p.artefact).with_model(p.model, float(p.rigid_fraction))
    sim = SimulationSettings(seed=int(p.seed), trials=int(p.trials), artefact=artefact)
    conds = conditions([float(d) for d in p.offsets_m])
    records = study_records(
        model,
        truth,
        sim,
        conds,
        gom_options=GomOptions(**p.gom),
        progress=lambda done, total: log.info("%s artefact: %d/%d conditions", artefact.model, done, total),
    )
    write_csv(snakemake.output.records, records)


run(main, snakemake.log[0])
