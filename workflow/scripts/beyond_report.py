"""Snakemake wrapper: "Does anything beat GOM?" from the paired tests, and the amplitude-sweep figure."""

from pathlib import Path

from bonepose._shared.atomic import atomic_write_text
from bonepose._workflow.scripting import run
from bonepose.io.tables import read_csv, read_table
from bonepose.studies.beyond import beat_gom_report, split_records, sweep_points
from bonepose.viz.studies import fig_amplitude_sweep
from bonepose.viz.style import save


def main() -> None:
    p, i, o = snakemake.params, snakemake.input, snakemake.output
    tests = {a: read_table(f) for a, f in zip(p.artefacts, i.tests, strict=True)}
    atomic_write_text(o.summary, beat_gom_report(tests, side=p.side))
    sweep = {
        float(s): {m: split_records(read_csv(f)) for m, f in zip(p.methods, i[f"sweep_{s}"], strict=True)}
        for s in p.scales
    }
    save(
        fig_amplitude_sweep(sweep_points(sweep, side=p.side), side=p.side, n_trials=int(p.sweep_trials)),
        Path(o.sweep).with_suffix(""),
    )


run(main, snakemake.log[0])
