"""Snakemake wrapper: one method's angles and per-trial error records."""

from bonepose._workflow.scripting import run
from bonepose.angles import joint_angles
from bonepose.experiment.tables import trial_records
from bonepose.io.poses import read_poses
from bonepose.io.tables import write_angles, write_csv
from bonepose.model import Model


def main() -> None:
    model = Model.load(snakemake.input.model)
    truth, _, _ = read_poses(snakemake.input.truth)
    for src, angles_out, errors_out in zip(
        snakemake.input.poses, snakemake.output.angles, snakemake.output.errors, strict=True
    ):
        poses, time_s, _ = read_poses(src)
        write_angles(angles_out, joint_angles(model, poses), model.joint_map(), time_s)
        write_csv(errors_out, trial_records(model, poses, truth))


run(main, snakemake.log[0])
