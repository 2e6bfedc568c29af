"""Snakemake wrapper: one trial reconstructed by one peer, in our pose schema."""

from bonepose._workflow.scripting import log, run
from bonepose.io.poses import read_model_markers, write_poses
from bonepose.methods.gom import GomOptions
from bonepose.model import Model
from bonepose.peers import reconstruct_peer


def main() -> None:
    model = Model.load(snakemake.input.model)
    peer = snakemake.wildcards.peer
    markers, time_s = read_model_markers(snakemake.input.markers, model)
    rec = reconstruct_peer(peer, model, markers, time_s, GomOptions(**snakemake.params.gom))
    write_poses(snakemake.output.poses, rec.poses, time_s, rec.flags())
    log.info(
        "%s %s: %d frames, solver %.3f s", peer, snakemake.input.markers, rec.n_frames, float(rec.extra["solve_s"][0])
    )


run(main, snakemake.log[0])
