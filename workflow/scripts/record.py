"""Snakemake wrapper: one trial's Rerun recording."""
from bonepose.io.results import read_markers, read_poses
from bonepose.model import Model
from bonepose.recording import MethodResult, record_trial
from bonepose.scripting import run


def main() -> None:
    i = snakemake.input
    model = Model.load(i.model)
    truth, _, _ = read_poses(i.truth)
    _, true_markers, _ = read_markers(i.truth_markers)
    _, measured, time_s = read_markers(i.markers)
    methods = {}
    for m, f in zip(snakemake.params.methods, i.poses):
        poses, _, flags = read_poses(f)
        methods[m] = MethodResult(poses, flags)
    record_trial(
        snakemake.output.rrd,
        recording_id=snakemake.wildcards.trial,
        model=model,
        time_s=time_s,
        truth=truth,
        true_markers=true_markers,
        measured_markers=measured,
        methods=methods,
    )


run(main, snakemake.log[0])
