"""Snakemake wrapper: one method's angles and per-trial error records."""
from bonepose.angles import joint_angles
from bonepose.experiment import joint_sides
from bonepose.io.results import read_poses, write_angles, write_csv
from bonepose.model import Model
from bonepose.scripting import run
from bonepose.tables import flag_records, trial_records


def main() -> None:
    model = Model.load(snakemake.input.model)
    truth, _, _ = read_poses(snakemake.input.truth)
    for src, angles_out, errors_out in zip(snakemake.input.poses, snakemake.output.angles, snakemake.output.errors):
        poses, time_s, flags = read_poses(src)
        write_angles(angles_out, joint_angles(model, poses), joint_sides(model), time_s)
        records = trial_records(model, poses, truth)
        for k, v in flag_records(flags).items():
            records[k] += v
        write_csv(errors_out, records)


run(main, snakemake.log[0])
