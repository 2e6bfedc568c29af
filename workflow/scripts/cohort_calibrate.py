"""Snakemake wrapper: a cohort subject's model (bonepose.lab.pipeline.calibrate_files)."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.calibration.hip_centre import HipCentre
from bonepose.lab.options import CalibrationOptions
from bonepose.lab.pipeline import calibrate_files


def main() -> None:
    i, o, p = snakemake.input, snakemake.output, snakemake.params
    calibrate_files(
        static=Path(i.static),
        markers=Path(i.marker_map),
        out=Path(o[0]).parent,
        side=p.side,
        vsk=Path(i.vsk[0]) if i.vsk else None,
        functional=Path(i.functional[0]) if i.functional else None,
        calibration=CalibrationOptions(feet=None if p.feet == "none" else p.feet, hip=HipCentre(p.hip)),
    )


run(main, snakemake.log[0])
