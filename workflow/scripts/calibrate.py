"""Snakemake wrapper: static trial -> results/calibration/model.json."""
from bonepose.experiment import calibrate_from_config
from bonepose.scripting import log, run


def main() -> None:
    model = calibrate_from_config({"data": snakemake.params.data})
    model.save(snakemake.output.model)
    log.info("calibrated %s from %s: %d markers", ", ".join(model.names), snakemake.input.static, len(model.marker_labels))


run(main, snakemake.log[0])
