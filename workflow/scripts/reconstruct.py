"""Snakemake wrapper: every trial reconstructed by one method."""

from bonepose._workflow.scripting import log, run
from bonepose.io.poses import read_model_markers, write_poses
from bonepose.methods import check_clusters, reconstruct_trials
from bonepose.methods.gom import GomOptions
from bonepose.model import Model


def main() -> None:
    model = Model.load(snakemake.input.model)
    method = snakemake.wildcards.method
    options = GomOptions(**snakemake.params.gom)  # methods without options take none of it
    check_clusters(model, method, snakemake.input.model)
    trials = [read_model_markers(src, model) for src in snakemake.input.trials]
    # every trial in one call: GOM solves all their frames in one batch
    recs = reconstruct_trials(method, model, [m for m, _ in trials], options)
    for src, dst, (_, time_s), rec in zip(snakemake.input.trials, snakemake.output.poses, trials, recs, strict=True):
        write_poses(dst, rec.poses, time_s, rec.flags())
        log.info("%s %s: %d/%d frames converged", method, src, int(rec.converged.sum()), rec.n_frames)


run(main, snakemake.log[0])
