"""Snakemake wrapper: one artefact model's table with bootstrap CIs, the paired tests, and its bar figure."""
from bonepose.experiment import split_records
from bonepose.figures import fig2_angle_errors, save
from bonepose.io.results import read_csv, write_csv
from bonepose.scripting import run
from bonepose.stats import paired_tests
from bonepose.tables import ensemble_tables, per_trial_values


def main() -> None:
    p = snakemake.params
    records = {m: split_records(read_csv(f)) for m, f in zip(p.methods, snakemake.input.errors)}
    tables = ensemble_tables(records, ci_seed=int(p.seed))
    rows: dict[str, list] = {c: [] for c in ("table", "method", "joint", "side", "component", "mean", "ci95_low", "ci95_high", "sd", "unit", "n_trials")}
    for name, unit, mean_col, sd_col, joint_col in (
        ("joint_angle_errors", "deg", "mean_abs_deg", "sd_deg", "joint"),
        ("joint_dislocation", "cm", "mean_cm", "sd_cm", "joint"),
        ("joint_centre_errors", "cm", "mean_cm", "sd_cm", "joint_centre"),
    ):
        t = tables[name]
        for i in range(len(t["method"])):
            vals = (name, t["method"][i], t[joint_col][i], t["side"][i], t.get("component", [""] * len(t["method"]))[i], t[mean_col][i], t["ci95_low"][i], t["ci95_high"][i], t[sd_col][i], unit, t["n_trials"][i])
            for c, v in zip(rows, vals):
                rows[c].append(v)
    write_csv(snakemake.output.table, rows)
    write_csv(snakemake.output.tests, paired_tests(per_trial_values(records), reference="gom"))
    art = snakemake.wildcards.artefact
    n = len(next(iter(records.values())))
    fig = fig2_angle_errors(tables["joint_angle_errors"], side=p.side, n_trials=n, title=f"{art} artefact: joint-angle errors over {n} trials (mean ± SD)")
    save(fig, snakemake.output.figure.rsplit(".", 1)[0])


run(main, snakemake.log[0])
