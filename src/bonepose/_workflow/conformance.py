"""``make conformance``: ``bonepose conform`` over the corpus's Nexus sets (``config/conformance.yaml``).

Each set's tables go into ``results/conformance/<set>/`` (:func:`bonepose.cgm1.conform.conform_files`); one row
per trial goes into ``results/conformance/summary.csv`` (set, trial, frames, outputs compared, the worst mean and
max |difference| from Nexus in deg, whether every output is within the tolerance, seconds), which ``--docs``
also writes for the documentation site's conformance page. Without the corpus (it is never in the repository),
the run is skipped with a message and exit 0.

Usage: python -m bonepose._workflow.conformance [--config FILE] [--corpus DIR] [--out DIR] [--docs FILE]
"""

from __future__ import annotations

import re
import sys

from bonepose._workflow.corpus import corpus_run
from bonepose.cgm1.conform import conform_files
from bonepose.exceptions import InputError
from bonepose.io.tables import write_csv

SUMMARY_COLUMNS = (
    "set",
    "trial",
    "frames",
    "outputs",
    "worst_mean_abs_deg",
    "worst_max_abs_deg",
    "within",
    "calibration_within",
    "seconds",
)


def _slug(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")


def main(argv: list[str] | None = None) -> int:
    found = corpus_run(
        argv,
        name="conformance",
        description=__doc__.split("\n\n")[0],
        config="config/conformance.yaml",
        out="results/conformance",
        docs="the summary here (the site's conformance table)",
    )
    if found is None:
        return 0
    a, config, corpus = found
    rows: dict[str, list] = {c: [] for c in SUMMARY_COLUMNS}
    verdicts = []
    for entry in config["sets"]:
        try:
            result = conform_files(
                static=corpus / entry["static"],
                trials=[corpus / t for t in entry["trials"]],
                out=a.out / _slug(entry["name"]),
                foot_flat=bool(entry.get("foot_flat", False)),
            )
        except InputError as e:
            print(f"bonepose: error: {e}", file=sys.stderr)
            return 1
        calibration_ok = all(r["within"] for r in result.calibration)
        for t in result.trials:
            for c, v in (("set", entry["name"]), ("calibration_within", calibration_ok), *t.items()):
                rows[c].append(v)
        verdicts.append(f"{entry['name']}: {result.verdict()}")
        print(verdicts[-1], flush=True)
    write_csv(a.out / "summary.csv", rows)
    if a.docs is not None:
        write_csv(a.docs, rows)
    within = sum(bool(v) for v in rows["within"])
    print(f"conformance: {within} of {len(rows['trial'])} trials within the tolerance; tables in {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
