"""Snakemake wrapper: one artefact model's centre-study table with bootstrap CIs, the paired tests against GOM, and its figure."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.io.tables import read_csv, write_csv
from bonepose.studies.centres import STUDY_LABELS, STUDY_METHODS, summary_table, tests_table
from bonepose.viz.studies import fig_centre_study
from bonepose.viz.style import COLOURS, save


def main() -> None:
    p, o = snakemake.params, snakemake.output
    records = read_csv(snakemake.input.records)
    summary = summary_table(records, ci_seed=int(p.seed))
    write_csv(o.table, summary)
    write_csv(o.tests, tests_table(records))
    colours = {m: COLOURS.get(m, "tab:brown") for m in STUDY_METHODS}
    n = max(int(k) for k in records["trial"]) + 1
    title = (
        f"{snakemake.wildcards.artefact} artefact: the {p.side} hip centre displaced ({n} trials per point, 95% CIs)"
    )
    save(
        fig_centre_study(
            summary,
            side=p.side,
            offsets_m=[float(d) for d in p.offsets_m],
            labels=STUDY_LABELS,
            colours=colours,
            title=title,
        ),
        Path(o.figure).with_suffix(""),
    )


run(main, snakemake.log[0])
