"""Snakemake wrapper: "Does anything beat GOM?" from the paired tests, and the amplitude-sweep figure."""
import numpy as np

from bonepose._atomic import atomic_write_text
from bonepose.experiment import split_records
from bonepose.figures import fig_amplitude_sweep, save
from bonepose.io.results import read_csv, read_table
from bonepose.scripting import run
from bonepose.tables import beat_gom_report, per_trial_values


def main() -> None:
    p = snakemake.params
    tests = {a: read_table(f) for a, f in zip(p.artefacts, snakemake.input.tests)}
    atomic_write_text(snakemake.output.summary, beat_gom_report(tests, side=p.side))
    points: dict[str, dict[tuple, list]] = {}
    files = iter(snakemake.input.sweep)
    for scale in p.scales:
        for m in p.methods:
            vals = per_trial_values({m: split_records(read_csv(next(files)))})[m]
            for (measure, joint, side, comp), v in vals.items():
                if side in (p.side, ""):
                    points.setdefault(m, {}).setdefault((measure, joint, comp), []).append((float(scale), float(np.mean(v))))
    save(fig_amplitude_sweep(points, side=p.side, n_trials=int(p.sweep_trials)), snakemake.output.sweep.rsplit(".", 1)[0])


run(main, snakemake.log[0])
