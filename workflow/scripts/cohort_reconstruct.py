"""Snakemake wrapper: one cohort trial with its subject's model (bonepose.lab.pipeline.reconstruct_files)."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.lab.options import OutputOptions, TrialInputs, TrialOptions
from bonepose.lab.pipeline import reconstruct_files


def main() -> None:
    i, o, p = snakemake.input, snakemake.output, snakemake.params
    reconstruct_files(
        TrialInputs(
            calibrated=Path(i.model),
            trial=Path(i.trial),
            markers=Path(i.marker_map),
            grf=Path(i.grf[0]) if i.grf else None,
        ),
        TrialOptions(method=p.method, filter_hz=p.filter_hz, fill_gaps=p.fill_gaps),
        out=Path(o[0]).parent,
        outputs=OutputOptions(report=False, record=False, keep_markers=True),
    )


run(main, snakemake.log[0])
