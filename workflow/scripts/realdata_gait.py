"""Snakemake wrapper: both real trials' gait outputs, and the markers' events against the force plates'."""

import shutil
from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.gait.trial import event_agreement
from bonepose.io.tables import write_csv
from bonepose.lab.options import TrialInputs, TrialOptions
from bonepose.lab.pipeline import reconstruct_files


def main() -> None:
    i, o, p = snakemake.input, snakemake.output, snakemake.params
    root = Path(o.trials[0]).parent.parent
    pre = TrialOptions(filter_hz=p.filter_hz, fill_gaps=p.fill_gaps, **p.gom)
    runs = {
        "subject01": reconstruct_files(
            TrialInputs(static=i.os_static, trial=i.os_trial, markers=i.os_map, grf=Path(i.os_grf)),
            pre.with_calibration(feet="ball"),
            out=root / "subject01",
        ),
        "pig": reconstruct_files(
            TrialInputs(static=i.pig_static, trial=i.pig_trial, markers=i.pig_map, vsk=Path(i.pig_vsk)),
            pre,
            out=root / "pig",
        ),
    }
    table: dict[str, list] = {}
    for name, r in runs.items():
        rows = event_agreement(r.events, r.summary["rate_hz"])
        table.setdefault("trial", []).extend([name] * len(rows["side"]))
        for c, v in rows.items():
            table.setdefault(c, []).extend(v)
        for ext in ("png", "svg"):
            shutil.copyfile(root / name / f"kinematics.{ext}", Path(o.figures[0]).parent / f"kinematics_{name}.{ext}")
    write_csv(o.table, table)


run(main, snakemake.log[0])
