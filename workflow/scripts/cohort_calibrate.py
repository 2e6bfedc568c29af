"""Snakemake wrapper: a cohort subject's model (bonepose.lab.pipeline.calibrate_files)."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.calibration.hip_centre import HipCentre
from bonepose.lab.pipeline import calibrate_files


def main() -> None:
    i, o, p = snakemake.input, snakemake.output, snakemake.params
    calibrate_files(
        static=Path(i.static),
        markers=Path(i.marker_map),
        out=Path(o[0]).parent,
        side=p.side,
        feet=None if p.feet == "none" else p.feet,
        vsk=Path(i.vsk[0]) if i.vsk else None,
        hip=HipCentre(p.hip),
        functional=Path(i.functional[0]) if i.functional else None,
    )


run(main, snakemake.log[0])
