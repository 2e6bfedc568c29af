"""Snakemake wrapper: the Vicon trial through CGM1, frame by frame and by GOM, against Plug-in Gait's own angles."""

from pathlib import Path

from bonepose._workflow.scripting import run
from bonepose.cgm1.pipeline import CGM1_METHODS, cgm1_files
from bonepose.io.tables import write_csv
from bonepose.studies.realdata import cgm1_agreement
from bonepose.viz.studies import fig_realdata_overlay
from bonepose.viz.style import save


def main() -> None:
    i, o = snakemake.input, snakemake.output
    table: dict[str, list] = {}
    curves = {}
    for method, summary in zip(CGM1_METHODS, o.summary, strict=True):
        angles = cgm1_files(
            static=Path(i.static),
            trial=Path(i.trial),
            markers=Path(i.marker_map),
            vsk=Path(i.vsk),
            out=Path(summary).parent,
            method=method,
            max_iter=snakemake.params.max_iter,
        ).angles
        rows, curves[method] = cgm1_agreement(angles, i.trial)
        table.setdefault("method", []).extend([method] * len(rows["output"]))
        for c, v in rows.items():
            table.setdefault(c, []).extend(v)
    write_csv(o.table, table)
    fig = fig_realdata_overlay(
        curves["pig"], reference="Plug-in Gait", ours="bonepose CGM1 frame by frame", ours_colour="tab:orange", xlabel="frame",
        more=(("bonepose GOM on CGM1", "tab:blue", curves["gom"]),),
        title="Vicon movement trial: Plug-in Gait's own output, bonepose's CGM1 frame by frame (on it) and GOM on CGM1",
    )  # fmt: skip
    save(fig, Path(o.figure).with_suffix(""))


run(main, snakemake.log[0])
