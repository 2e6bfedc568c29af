"""Snakemake wrapper: walking trial -> results/truth/ (poses, markers, angles, truth.json)."""
from pathlib import Path

from bonepose.experiment import save_truth, truth_from_config
from bonepose.model import Model
from bonepose.scripting import log, run


def main() -> None:
    model = Model.load(snakemake.input.model)
    truth = truth_from_config(model, {"data": snakemake.params.data, "truth": snakemake.params.truth})
    save_truth(truth, model, Path(snakemake.output.poses).parent)
    log.info("true motion: %d frames, gait frequency %.4f Hz", truth.time_s.size, truth.gait_frequency_hz)


run(main, snakemake.log[0])
