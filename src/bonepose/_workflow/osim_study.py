"""``make osim-study``: bonepose's own model against OpenSim IK on each corpus subject's own model
(``config/osim_study.yaml``).

For every subject and trial, :func:`bonepose.studies.hip_rules.osim_hip_rules`: each hip-centre rule (Bell,
Harrington, Hara, SCoRE where the walk determines it, the scaled model's own centres, gom_sc from Harrington's)
with the anatomical and SARA's knee axes, against OpenSim's IK on the subject's scaled model, solved to its optimum
by :mod:`bonepose.osim`. One row per rule and side goes into ``results/osim_study/hip_rules.csv`` (the columns of
:data:`bonepose.studies.realdata.HIP_RULE_COLUMNS`, with the subject and trial), which ``--docs`` also writes for the
documentation site; and, on the config's ``weighting`` subject, how GOM's weighting changes OpenSim IK's answer
under the paper's simulated artefact (:func:`bonepose.studies.osim_weighting.weighting_rows`, into
``weighting.csv`` and, with ``--docs``, ``osim_weighting.csv`` beside the table, and the figure of both,
``osim_study.png``). Without the corpus (it is never in the repository), the run is skipped with a message, exit 0.

Usage: python -m bonepose._workflow.osim_study [--config FILE] [--corpus DIR] [--out DIR] [--docs FILE]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from bonepose._workflow.corpus import corpus_run
from bonepose.exceptions import InputError
from bonepose.io.tables import write_csv
from bonepose.studies.hip_rules import osim_hip_rules
from bonepose.studies.osim_weighting import WEIGHTING_COLUMNS, weighting_rows
from bonepose.studies.realdata import HIP_RULE_COLUMNS

__all__ = ["COLUMNS", "main"]

COLUMNS = ("subject", "trial", *HIP_RULE_COLUMNS)


def main(argv: list[str] | None = None) -> int:
    found = corpus_run(
        argv,
        name="osim-study",
        description=__doc__.split("\n\n")[0],
        config="config/osim_study.yaml",
        out="results/osim_study",
        docs="the table here (the site's OpenSim-models page)",
    )
    if found is None:
        return 0
    a, config, corpus = found
    rows: dict[str, list] = {c: [] for c in COLUMNS}
    for subject in config["subjects"]:
        for t in subject["trials"]:
            started = time.perf_counter()
            try:
                got = osim_hip_rules(
                    static=corpus / subject["static"],
                    trial=corpus / t["trial"],
                    markers=subject["markers"],
                    osim=corpus / subject["osim"],
                    setup=corpus / t["setup"],
                )
            except InputError as e:
                print(f"bonepose: error: {e}", file=sys.stderr)
                return 1
            for r in got:
                for c in COLUMNS:
                    rows[c].append(
                        subject["name"] if c == "subject" else Path(t["trial"]).stem if c == "trial" else r[c]
                    )
            print(
                f"{subject['name']} {Path(t['trial']).stem}: {len(got)} rows in {time.perf_counter() - started:.1f} s"
            )
    a.out.mkdir(parents=True, exist_ok=True)
    write_csv(a.out / "hip_rules.csv", rows)
    if a.docs is not None:
        write_csv(a.docs, rows)
    print(f"osim-study: {len(rows['subject'])} rows in {a.out / 'hip_rules.csv'}")
    w = config.get("weighting")
    if w:
        subject = next(s for s in config["subjects"] if s["name"] == w["subject"])
        t = subject["trials"][int(w["trial"])]
        started = time.perf_counter()
        got = weighting_rows(
            model=corpus / subject["osim"],
            trial=corpus / t["trial"],
            setup=corpus / t["setup"],
            trials=int(w["trials"]),
            seed=int(w["seed"]),
        )
        table = {c: [r[c] for r in got] for c in WEIGHTING_COLUMNS}
        write_csv(a.out / "weighting.csv", table)
        if a.docs is not None:
            write_csv(a.docs.with_name("osim_weighting.csv"), table)
        print(
            f"osim-study: GOM's weighting on {w['subject']}: {len(got)} rows in {time.perf_counter() - started:.1f} s"
        )
    if a.docs is not None:
        from bonepose.viz.studies import fig_osim_study  # matplotlib, for the site's figure only

        fig = fig_osim_study(rows, table if w else None)
        fig.savefig(a.docs.with_name("osim_study.png"), dpi=150)
    return 0


if __name__ == "__main__":
    sys.exit(main())
