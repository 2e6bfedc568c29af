"""Snakemake wrapper: one trial's IK on its subject's OpenSim model against its reference .mot (bonepose.osim.conform)."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.io.tables import write_csv
from bonepose.osim.conform import conformance_of, read_ik_mot
from bonepose.osim.model import read_osim


def main() -> None:
    i, o = snakemake.input, snakemake.output
    model = read_osim(Path(i.osim))
    t, q = read_ik_mot(model, Path(i.ik))
    write_csv(o[0], conformance_of(model, t, q, Path(i.reference)))


run(main, snakemake.log[0])
