"""Snakemake wrapper: a cohort subject's recordings, one per trial (bonepose.lab.pipeline.record_files)."""

from pathlib import Path

from bonepose._workflow.scripting import log, run
from bonepose.lab.write import record_files


def main() -> None:
    for folder, rrd in zip(snakemake.params.folders, snakemake.output, strict=True):
        record_files(Path(folder), Path(rrd))
        log.info("recorded %s", rrd)


run(main, snakemake.log[0])
