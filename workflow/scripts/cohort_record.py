"""Snakemake wrapper: a cohort subject's recordings, one per trial (bonepose.labtrial.record_files)."""
from pathlib import Path

from bonepose.labtrial import record_files
from bonepose.scripting import log, run


def main() -> None:
    for folder, rrd in zip(snakemake.params.folders, snakemake.output, strict=True):
        record_files(Path(folder), Path(rrd))
        log.info("recorded %s", rrd)


run(main, snakemake.log[0])
