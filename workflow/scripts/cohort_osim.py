"""Snakemake wrapper: one cohort trial on its subject's OpenSim model (bonepose.osim.pipeline.osim_files)."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.osim.pipeline import osim_files


def main() -> None:
    i, o = snakemake.input, snakemake.output
    osim_files(
        model=Path(i.osim), trial=Path(i.trial), setup=Path(i.setup[0]) if i.setup else None, out=Path(o[0]).parent
    )


run(main, snakemake.log[0])
