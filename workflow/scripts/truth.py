"""Snakemake wrapper: walking trial -> results/truth/ (poses, markers, angles, truth.json)."""

from pathlib import Path

from bonepose._workflow.scripting import log, run
from bonepose.experiment.settings import DataSettings, TruthSettings
from bonepose.experiment.simulation import save_truth, true_motion
from bonepose.methods.gom import GomOptions
from bonepose.model import Model


def main() -> None:
    p = snakemake.params
    model = Model.load(snakemake.input.model)
    truth = true_motion(model, DataSettings(**p.data), TruthSettings(**p.truth), GomOptions(**p.gom))
    save_truth(truth, model, Path(snakemake.output.poses).parent)
    log.info("true motion: %d frames, gait frequency %.4f Hz", truth.time_s.size, truth.gait_frequency_hz)


run(main, snakemake.log[0])
