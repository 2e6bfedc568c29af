"""Snakemake wrapper: static trial -> results/calibration/model.json."""
from bonepose.scripting import log, run
from bonepose.settings import DataSettings
from bonepose.simulation import calibrate_experiment


def main() -> None:
    model = calibrate_experiment(DataSettings(**snakemake.params.data))
    model.save(snakemake.output.model)
    log.info("calibrated %s from %s: %d markers", ", ".join(model.names), snakemake.input.static, len(model.marker_labels))


run(main, snakemake.log[0])
