"""Snakemake wrapper: every trial's Rerun recording."""

from bonepose._workflow.scripting import log, run
from bonepose.io.poses import read_markers, read_poses
from bonepose.model import Model
from bonepose.viz.recording import MethodResult, record_trial


def main() -> None:
    i, p = snakemake.input, snakemake.params
    model = Model.load(i.model)
    truth, _, _ = read_poses(i.truth)
    _, true_markers, _ = read_markers(i.truth_markers)
    n = len(p.trials)
    for k, (trial, markers, rrd) in enumerate(zip(p.trials, i.markers, snakemake.output.rrd, strict=True)):
        _, measured, time_s = read_markers(markers)
        methods = {m: MethodResult(*read_poses(i[m][k])[::2]) for m in p.methods}
        record_trial(
            rrd,
            recording_id=trial,
            model=model,
            time_s=time_s,
            truth=truth,
            true_markers=true_markers,
            measured_markers=measured,
            methods=methods,
        )
        log.info("recorded %s (%d/%d)", rrd, k + 1, n)


run(main, snakemake.log[0])
