"""Snakemake wrapper: one cohort trial with its subject's model (bonepose.lab.pipeline.reconstruct_files)."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.lab.pipeline import reconstruct_files


def main() -> None:
    i, o, p = snakemake.input, snakemake.output, snakemake.params
    reconstruct_files(
        calibrated=Path(i.model),
        trial=Path(i.trial),
        markers=Path(i.marker_map),
        out=Path(o[0]).parent,
        method=p.method,
        grf=Path(i.grf[0]) if i.grf else None,
        filter_hz=p.filter_hz,
        fill_gaps=p.fill_gaps,
        report=False,
        record=False,
        keep_markers=True,
    )


run(main, snakemake.log[0])
