"""Snakemake wrapper: one artefact model's table with bootstrap CIs, the paired tests, and its bar figure."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.experiment.stats import paired_tests
from bonepose.experiment.tables import ensemble_tables, per_trial_values
from bonepose.io.tables import read_csv, write_csv
from bonepose.studies.beyond import beyond_table, split_records
from bonepose.viz.paper import fig2_angle_errors
from bonepose.viz.style import save


def main() -> None:
    p, o = snakemake.params, snakemake.output
    records = {m: split_records(read_csv(f)) for m, f in zip(p.methods, snakemake.input.errors, strict=True)}
    tables = ensemble_tables(records, ci_seed=int(p.seed))
    write_csv(o.table, beyond_table(tables))
    write_csv(o.tests, paired_tests(per_trial_values(records), reference="gom"))
    n = len(records["gom"])
    title = f"{snakemake.wildcards.artefact} artefact: joint-angle errors over {n} trials (mean ± SD)"
    save(
        fig2_angle_errors(tables["joint_angle_errors"], side=p.side, n_trials=n, title=title),
        Path(o.figure).with_suffix(""),
    )


run(main, snakemake.log[0])
