"""Snakemake wrapper: the cohort's OpenSim IK against its references, one table (subject and trial added)."""

from bonepose._workflow.scripting import run
from bonepose.io.tables import read_table, write_csv


def main() -> None:
    i, o, p = snakemake.input, snakemake.output, snakemake.params
    rows: dict[str, list] = {}
    for (subject, trial), path in zip(p.trials, i, strict=True):
        table = read_table(path)
        table["frames"] = [int(v) for v in table.get("frames", [])]
        n = len(next(iter(table.values()))) if table else 0
        for key, values in {"subject": [subject] * n, "trial": [trial] * n, **table}.items():
            rows.setdefault(key, []).extend(values)
    write_csv(o[0], rows)


run(main, snakemake.log[0])
