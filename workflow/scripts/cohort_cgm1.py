"""Snakemake wrapper: one cohort trial through CGM1, Plug-in Gait frame by frame (bonepose.cgm1.pipeline.cgm1_files)."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.cgm1.pipeline import cgm1_files


def main() -> None:
    i, o, p = snakemake.input, snakemake.output, snakemake.params
    cgm1_files(
        static=Path(i.static),
        trial=Path(i.trial),
        markers=Path(i.marker_map),
        vsk=Path(i.vsk[0]) if i.vsk else None,
        out=Path(o[0]).parent,
        method="pig",
        foot_flat=p.foot_flat,
    )


run(main, snakemake.log[0])
