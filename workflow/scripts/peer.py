"""Snakemake wrapper: one trial reconstructed by one peer, in our pose schema."""
from bonepose.io.results import read_markers, write_poses
from bonepose.model import Model
from bonepose.peers import reconstruct_peer
from bonepose.scripting import log, run


def main() -> None:
    model = Model.load(snakemake.input.model)
    peer = snakemake.wildcards.peer
    labels, markers, time_s = read_markers(snakemake.input.markers)
    if labels != model.marker_labels:
        raise ValueError(f"{snakemake.input.markers}: markers {labels} differ from the model's")
    rec = reconstruct_peer(peer, model, markers, time_s)
    flags = {"valid": rec.valid, "converged": rec.converged, "iterations": rec.iterations, "cost": rec.cost, "markers_used": rec.markers_used}
    write_poses(snakemake.output.poses, rec.poses, time_s, flags)
    log.info("%s %s: %d frames, solver %.3f s", peer, snakemake.input.markers, rec.n_frames, float(rec.extra["solve_s"][0]))


run(main, snakemake.log[0])
