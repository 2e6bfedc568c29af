"""Snakemake wrapper: the default experiment at every seed of seed_study -> the spread table, the orderings, the summary."""
from bonepose.io.atomic import atomic_write_text
from bonepose.io.results import write_csv
from bonepose.methods.gom import GomOptions
from bonepose.model import Model
from bonepose.registry import paper_methods
from bonepose.robustness import seed_cells, seed_orderings, seed_study, seed_summary
from bonepose.scripting import log, run
from bonepose.settings import ArtefactSettings, SimulationSettings
from bonepose.simulation import load_truth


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
