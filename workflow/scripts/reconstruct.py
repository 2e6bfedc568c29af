"""Snakemake wrapper: every trial reconstructed by one method."""
from bonepose.io.results import read_markers, write_poses
from bonepose.methods import check_clusters, reconstruct_trials
from bonepose.model import Model
from bonepose.scripting import log, run


def main() -> None:
    model = Model.load(snakemake.input.model)
    method = snakemake.wildcards.method
    options = dict(snakemake.params.gom) if method.startswith("gom") else {}
    check_clusters(model, method, snakemake.input.model)
    trials = []
    for src in snakemake.input.trials:
        labels, markers, time_s = read_markers(src)
        if labels != model.marker_labels:
            raise ValueError(f"{src}: markers {labels} differ from the model's")
        trials.append((markers, time_s))
    # every trial in one call: GOM solves all their frames in one batch
    recs = reconstruct_trials(method, model, [m for m, _ in trials], **options)
    for src, dst, (_, time_s), rec in zip(snakemake.input.trials, snakemake.output.poses, trials, recs):
        flags = {"valid": rec.valid, "converged": rec.converged, "iterations": rec.iterations, "cost": rec.cost, "markers_used": rec.markers_used}
        write_poses(dst, rec.poses, time_s, flags)
        log.info("%s %s: %d/%d frames converged", method, src, int(rec.converged.sum()), rec.n_frames)

run(main, snakemake.log[0])
