"""Snakemake wrapper: the readings of the paper's simulation, measured (bonepose.studies.fidelity)."""

import json
from pathlib import Path

from bonepose._workflow.scripting import log, run
from bonepose.experiment.artefacts import trial_generators
from bonepose.io.poses import read_poses
from bonepose.io.tables import write_csv
from bonepose.model import Model
from bonepose.studies.fidelity import PAPER_CM, Reading, closest, dm_triplets, fidelity_table, grid, score_reading
from bonepose.viz.studies import fig_fidelity
from bonepose.viz.style import save


def main() -> None:
    i, o, p = snakemake.input, snakemake.output, snakemake.params
    f, a = p.fidelity, p.artefact
    model = Model.load(i.model)
    poses, time_s, _ = read_poses(i.poses)
    gait_hz = float(json.loads(Path(i.meta).read_text())["gait_frequency_hz"])
    limits = dict(a["amplitude_max_m"])
    k = float(a["frequency_max_gait_multiple"])
    n = int(f["trials"])
    results = []
    for reading in grid(tuple(int(m) for m in f["markers"]), tuple(float(s) for s in f["spreads"])):
        results.append(
            (
                reading,
                score_reading(model, poses, time_s, gait_hz, limits, reading, trial_generators(int(p.seed), n), k),
            )
        )
    table = fidelity_table(results, sample=int(f["sample"]))
    write_csv(o.table, table)
    best = closest(table)
    log.info(
        "%d readings x %d trials; the closest: %s (%s), %.0f%% at worst",
        len(results),
        n,
        table["reading"][best],
        table["dislocation"][best],
        100 * table["max_abs_vs_paper"][best],
    )
    write_csv(
        o.triplets, dm_triplets(model, poses, time_s, gait_hz, limits, Reading(), trial_generators(int(p.seed), n), k)
    )
    save(fig_fidelity(table, PAPER_CM, Reading().name), Path(o.figure).with_suffix(""))


run(main, snakemake.log[0])
