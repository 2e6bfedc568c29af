"""Snakemake wrapper: GOM on CGM1 against Plug-in Gait's frame-by-frame CGM1 on simulated trials of the Vicon sample."""

from pathlib import Path

from bonepose._workflow.scripting import log, run
from bonepose.experiment.settings import ArtefactSettings, SimulationSettings, TruthSettings
from bonepose.io.tables import write_csv
from bonepose.methods.gom import GomOptions
from bonepose.studies.cgm1 import STUDY_LABELS, study_records, study_subject, summary_table, tests_table
from bonepose.viz.studies import fig_cgm1_study
from bonepose.viz.style import save


def main() -> None:
    i, o, p = snakemake.input, snakemake.output, snakemake.params
    s, t = p.study, p.truth
    gom = GomOptions(**p.gom)
    cycle = TruthSettings(
        cycle_start_s=float(s["cycle_start_s"]),
        cycle_end_s=float(s["cycle_end_s"]),
        cutoff_hz=float(t["cutoff_hz"]),
        frames=int(s["frames"]),
        rate_hz=float(s["rate_hz"]),
        filter_order=int(t["filter_order"]),
    )
    subject = study_subject(
        static=Path(i.static),
        trial=Path(i.trial),
        markers=Path(i.marker_map),
        vsk=Path(i.vsk),
        cycle=cycle,
        gom_options=gom,
    )
    records: dict[str, list] = {}
    for model in s["artefact_models"]:
        artefact = ArtefactSettings(**p.artefact).with_model(model, float(p.rigid_fraction))
        sim = SimulationSettings(seed=int(p.seed), trials=int(s["trials"]), artefact=artefact)
        rec = study_records(subject.model, subject.cal, subject.truth, sim, gom)
        for c, v in rec.items():
            records.setdefault(c, []).extend(v)
        log.info("%s artefact: %d trials", model, sim.trials)
    write_csv(o.records, records)
    summary = summary_table(records, ci_seed=int(p.seed))
    write_csv(o.table, summary)
    write_csv(o.tests, tests_table(records))
    fig = fig_cgm1_study(
        summary,
        labels=STUDY_LABELS,
        colours={"pig": "tab:orange", "gom": "tab:blue"},
        title="GOM on CGM1 against Plug-in Gait's frame-by-frame CGM1 (simulated trials of the Vicon sample)",
    )
    save(fig, Path(o.figure).with_suffix(""))


run(main, snakemake.log[0])
