"""Snakemake wrapper: one cohort trial's CGM1 against its reference's Nexus outputs (bonepose.cgm1.conform.conform_files)."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.cgm1.conform import conform_files


def main() -> None:
    i, o, p = snakemake.input, snakemake.output, snakemake.params
    result = conform_files(
        static=Path(i.static),
        trials=[Path(i.trial)],
        references=[Path(i.reference)],
        markers=Path(i.marker_map),
        vsk=Path(i.vsk[0]) if i.vsk else None,
        out=Path(o[0]).parent,
        foot_flat=p.foot_flat,
    )
    print(result.verdict())


run(main, snakemake.log[0])
