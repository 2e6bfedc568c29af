"""Snakemake wrapper: the default experiment at every seed of seed_study -> the spread table, the orderings, the summary."""

from bonepose._shared.atomic import atomic_write_text
from bonepose._workflow.scripting import log, run
from bonepose.experiment.settings import ArtefactSettings, SimulationSettings
from bonepose.experiment.simulation import load_truth
from bonepose.io.tables import write_csv
from bonepose.methods.gom import GomOptions
from bonepose.methods.registry import paper_methods
from bonepose.model import Model
from bonepose.studies.seeds import seed_cells, seed_orderings, seed_study, seed_summary


def main() -> None:
    i, p, o = snakemake.input, snakemake.params, snakemake.output
    model = Model.load(i.model)
    truth = load_truth(model, i.poses, i.markers, i.meta)
    sim = SimulationSettings(seed=int(p.seeds[0]), trials=int(p.trials), artefact=ArtefactSettings(**p.artefact))
    per_seed = seed_study(model, truth, sim, [int(s) for s in p.seeds], paper_methods(), GomOptions(**p.gom))
    cells, orderings = seed_cells(per_seed), seed_orderings(per_seed, side=p.side)
    write_csv(o.cells, cells)
    write_csv(o.orderings, orderings)
    atomic_write_text(o.summary, seed_summary(cells, orderings, side=p.side))
    log.info("%d seeds x %d trials of %s artefact", len(per_seed), sim.trials, sim.artefact.model)


run(main, snakemake.log[0])
