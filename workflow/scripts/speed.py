"""Snakemake wrapper: frames/s of every method and peer, in one process, on the same frames."""
from bonepose.io.results import read_model_markers, write_csv
from bonepose.methods.gom import GomOptions
from bonepose.model import Model
from bonepose.scripting import run
from bonepose.speed import speed_table


def main() -> None:
    p = snakemake.params
    model = Model.load(snakemake.input.model)
    trials = [read_model_markers(f, model) for f in snakemake.input.trials]
    write_csv(snakemake.output.speed, speed_table(model, trials, p.methods, p.peers, GomOptions(**p.gom), int(p.repeats)))


run(main, snakemake.log[0])
