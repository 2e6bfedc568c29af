"""Snakemake wrapper: static trial -> results/calibration/model.json."""

from bonepose._workflow.scripting import log, run
from bonepose.experiment.settings import DataSettings
from bonepose.experiment.simulation import calibrate_experiment


def main() -> None:
    model = calibrate_experiment(DataSettings(**snakemake.params.data))
    model.save(snakemake.output.model)
    log.info(
        "calibrated %s from %s: %d markers", ", ".join(model.names), snakemake.input.static, len(model.marker_labels)
    )


run(main, snakemake.log[0])
