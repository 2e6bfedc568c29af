"""Snakemake wrapper: frames/s of every method and peer, in one process, on the same frames."""

from bonepose._workflow.scripting import run
from bonepose.io.poses import read_model_markers
from bonepose.io.tables import write_csv
from bonepose.methods.gom import GomOptions
from bonepose.model import Model
from bonepose.studies.speed import speed_table


def main() -> None:
    p = snakemake.params
    model = Model.load(snakemake.input.model)
    trials = [read_model_markers(f, model) for f in snakemake.input.trials]
    write_csv(
        snakemake.output.speed, speed_table(model, trials, p.methods, p.peers, GomOptions(**p.gom), int(p.repeats))
    )


run(main, snakemake.log[0])
