"""Snakemake wrapper: the OpenSim and biorbd models generated from model.json."""

from bonepose._workflow.scripting import run
from bonepose.model import Model
from bonepose.peers.models import write_biomod, write_osim
from bonepose.peers.solvers import require


def main() -> None:
    model = Model.load(snakemake.input.model)
    require("opensim")
    write_osim(model, snakemake.output.osim)
    write_biomod(model, snakemake.output.biomod)


run(main, snakemake.log[0])
