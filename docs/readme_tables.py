"""The tables of numbers of the README and the documentation site, made from the regression baselines, so that they cannot drift from them.

Each table sits between ``<!-- table:NAME -->`` and ``<!-- /table:NAME -->``.
The README holds the headline tables (:data:`README_TABLES`), written into it:
``python docs/readme_tables.py`` rewrites them from ``tests/baselines/tables``;
``--check`` exits 1 when the README differs (the fast test
``tests/system/test_readme.py`` runs the check). The site's pages (``docs/pages``)
hold empty blocks, which ``docs/hooks.py`` fills when the site is built.

Usage: python docs/readme_tables.py [--check] [--baselines DIR] [--readme FILE]
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]

#: The beyond table's columns: (label, table, joint, component).
BEYOND_COLUMNS = [
    ("hip add. °", "joint_angle_errors", "hip", "adduction"),
    ("hip rot. °", "joint_angle_errors", "hip", "rotation"),
    ("knee flex. °", "joint_angle_errors", "knee", "flexion"),
    ("knee add. °", "joint_angle_errors", "knee", "adduction"),
    ("knee rot. °", "joint_angle_errors", "knee", "rotation"),
    ("HJC cm", "joint_centre_errors", "HJC", ""),
    ("KJC cm", "joint_centre_errors", "KJC", ""),
]
BEYOND_METHODS = ["gom", "gom_ks", "gom_irls", "gom_hinge", "som", "dm"]
ARTEFACTS = ["sinusoid", "joint_driven", "rigid_cluster"]


def _component(df: pd.DataFrame) -> pd.Series:
    return df["component"].fillna("").astype(str)


def beyond_table(tables: Path) -> str:
    """The beyond stage's ensemble errors, GOM against its variants, marked by the Holm-adjusted tests."""
    head = "| artefact | method | " + " | ".join(c[0] for c in BEYOND_COLUMNS) + " |"
    lines = [head, "|" + "---|" * (len(BEYOND_COLUMNS) + 2)]
    for artefact in ARTEFACTS:
        err = pd.read_csv(tables / f"beyond_{artefact}.csv")
        err["component"] = _component(err)
        vs = pd.read_csv(tables / f"beyond_{artefact}_vs_gom.csv")
        vs["component"] = _component(vs)
        for k, method in enumerate(BEYOND_METHODS):
            cells = []
            for _, table, joint, component in BEYOND_COLUMNS:
                row = err[
                    (err.table == table)
                    & (err.method == method)
                    & (err.joint == joint)
                    & (err.component == component)
                    & (err.side == "right")
                ]
                v = f"{float(row['mean'].iloc[0]):.2f}"
                if method != "gom":
                    t = vs[
                        (vs.method == method) & (vs.joint == joint) & (vs.component == component) & (vs.side == "right")
                    ]
                    p, d = float(t["p_holm"].iloc[0]), float(t["mean_difference"].iloc[0])
                    v = (f"**{v}**" if d < 0 else f"{v}†") if p < 0.05 else v
                cells.append(v)
            lines.append(f"| {artefact if k == 0 else ''} | {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _bool(v) -> bool:
    return str(v).strip().lower() in ("true", "1")


def seed_orderings_table(tables: Path) -> str:
    """How many seeds each of the paper's orderings holds for."""
    o = pd.read_csv(tables / "seed_orderings.csv")
    n = o["seed"].nunique()
    lines = ["| the paper's ordering | seeds where it holds |", "|---|---|"]
    for _, g in o.groupby("ordering", sort=False):
        held = g["holds"].map(_bool)
        failed = ", ".join(str(s) for s in g.loc[~held, "seed"])
        lines.append(
            f"| {g['statement'].iloc[0]} | {int(held.sum())} of {n}" + (f" (not {failed})" if failed else "") + " |"
        )
    return "\n".join(lines)


def seed_cells_table(tables: Path) -> str:
    """The paper's angle-error and distance cells across seeds (right side): mean ± SD, with the paper's dislocations."""
    c = pd.read_csv(tables / "seed_robustness.csv")
    c = c[c.side == "right"]
    c["component"] = _component(c)
    n = int(c["n_seeds"].iloc[0])
    cols = [
        ("hip add. °", "joint_angle_errors", "hip", "adduction"),
        ("hip rot. °", "joint_angle_errors", "hip", "rotation"),
        ("knee add. °", "joint_angle_errors", "knee", "adduction"),
        ("knee rot. °", "joint_angle_errors", "knee", "rotation"),
        ("hip disl. cm", "joint_dislocation", "hip", ""),
        ("knee disl. cm", "joint_dislocation", "knee", ""),
        ("HJC cm", "joint_centre_errors", "HJC", ""),
    ]
    lines = [
        f"| method (mean ± SD over {n} seeds) | " + " | ".join(x[0] for x in cols) + " |",
        "|" + "---|" * (len(cols) + 1),
    ]
    for method in ("dm", "som", "ta", "ba", "gom"):
        cells = []
        for _, table, joint, comp in cols:
            r = c[(c.table == table) & (c.method == method) & (c.joint == joint) & (c.component == comp)].iloc[0]
            cell = "0" if table == "joint_dislocation" and r["max"] < 1e-6 else f"{r['mean']:.2f} ± {r['sd']:.2f}"
            if table == "joint_dislocation" and pd.notna(r["paper"]) and r["paper"] > 0:
                cell += f" (paper {r['paper']:.2f}; {r['gap_in_sd']:+.1f} SD)"
            cells.append(cell)
        lines.append(f"| {method.upper()} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def centre_study_table(tables: Path) -> str:
    """The centre study at 2 cm along each axis, and at the true centre: GOM, GOM_SC and SOM (right side), with gom_sc's Holm-adjusted tests."""
    cols = [
        ("HJC cm", "joint_centre_error_cm", "HJC", ""),
        ("hip flex. °", "angle_rms_deg", "hip", "flexion"),
        ("hip add. °", "angle_rms_deg", "hip", "adduction"),
        ("hip rot. °", "angle_rms_deg", "hip", "rotation"),
        ("knee flex. °", "angle_rms_deg", "knee", "flexion"),
    ]
    lines = [
        "| artefact | hip centre | method | " + " | ".join(c[0] for c in cols) + " |",
        "|" + "---|" * (len(cols) + 3),
    ]
    for artefact in ("sinusoid", "joint_driven"):
        t = pd.read_csv(tables / f"centre_study_{artefact}.csv")
        t = t[t.side == "right"]
        t["component"] = _component(t)
        vs = pd.read_csv(tables / f"centre_study_{artefact}_vs_gom.csv")
        vs = vs[vs.side == "right"]
        vs["component"] = _component(vs)
        first = True
        for cond in ("none", "harrington_sd", "x+2cm", "y+2cm", "z+2cm"):
            for method in ("gom", "gom_sc", "som"):
                cells = []
                for _, measure, joint, comp in cols:
                    r = t[
                        (t.condition == cond)
                        & (t.method == method)
                        & (t.measure == measure)
                        & (t.joint == joint)
                        & (t.component == comp)
                    ].iloc[0]
                    v = f"{r['mean']:.2f}"
                    if method == "gom_sc":
                        x = vs[
                            (vs.condition == cond)
                            & (vs.method == method)
                            & (vs.measure == measure)
                            & (vs.joint == joint)
                            & (vs.component == comp)
                        ].iloc[0]
                        v = (f"**{v}**" if x["mean_difference"] < 0 else f"{v}†") if x["p_holm"] < 0.05 else v
                    cells.append(v)
                lines.append(
                    f"| {artefact if first else ''} | {cond if method == 'gom' else ''} | {method.upper()} | "
                    + " | ".join(cells)
                    + " |"
                )
                first = False
    return "\n".join(lines)


def cgm1_study_table(tables: Path) -> str:
    """The CGM1 study, right side: CGM1 frame by frame against GOM on CGM1, per artefact model, with GOM's trials better and Holm's p."""
    t = pd.read_csv(tables / "cgm1_study.csv")
    vs = pd.read_csv(tables / "cgm1_study_vs_pig.csv")
    rows = [
        ("PelvisAngles", "sagittal", "pelvic tilt °"),
        ("PelvisAngles", "frontal", "pelvic obliquity °"),
        ("HipAngles", "sagittal", "hip flexion °"),
        ("HipAngles", "frontal", "hip adduction °"),
        ("HipAngles", "transverse", "hip rotation °"),
        ("KneeAngles", "sagittal", "knee flexion °"),
        ("KneeAngles", "frontal", "knee adduction °"),
        ("KneeAngles", "transverse", "knee rotation °"),
        ("KJC", "distance", "KJC cm"),
        ("AJC", "distance", "AJC cm"),
    ]
    lines = [
        "| artefact | measure | CGM1 frame by frame | GOM on CGM1 | GOM better (trials) | p (Holm) |",
        "|---|---|---|---|---|---|",
    ]
    for artefact in dict.fromkeys(t.artefact):
        first = True
        for output, comp, name in rows:
            cell = {
                m: t[
                    (t.artefact == artefact)
                    & (t.method == m)
                    & (t.output == output)
                    & (t.side == "right")
                    & (t.component == comp)
                ].iloc[0]
                for m in ("pig", "gom")
            }
            x = vs[
                (vs.artefact == artefact) & (vs.output == output) & (vs.side == "right") & (vs.component == comp)
            ].iloc[0]
            g = f"{cell['gom']['mean']:.2f}"
            if x["p_holm"] < 0.05:
                g = f"**{g}**" if x["mean_difference"] < 0 else f"{g}†"
            lines.append(
                f"| {artefact if first else ''} | {name} | {cell['pig']['mean']:.2f} | {g} | {int(x['method_better_trials'])}/{int(x['n_trials'])} | {x['p_holm']:.1g} |"
            )
            first = False
    return "\n".join(lines)


FIDELITY_FACTORS = [
    ("draw", ["coordinate", "marker", "direction"]),
    ("amplitude", ["peak", "peak_to_peak"]),
    ("omega", ["angular", "ordinary"]),
    ("markers", [4, 8, 12]),
    ("spread", [1.0, 0.5, 2.0]),
    ("dislocation", ["mean", "rms"]),
]
FIDELITY_DEFAULT = {
    "draw": "coordinate",
    "amplitude": "peak",
    "omega": "angular",
    "markers": 4,
    "spread": 1.0,
    "dislocation": "mean",
}
FIDELITY_CELLS = [("dm", "hip"), ("dm", "knee"), ("som", "hip"), ("som", "knee")]


def _fidelity_row(r, label: str) -> str:
    cells = [f"{r[f'{m}_{j}_expected_cm']:.2f} ({100 * r[f'{m}_{j}_vs_paper']:+.0f}%)" for m, j in FIDELITY_CELLS]
    return f"| {label} | " + " | ".join(cells) + f" | {100 * r['max_abs_vs_paper']:.0f}% |"


def fidelity_table(tables: Path) -> str:
    """The fidelity stage: each factor from the default alone, the five closest readings, DM's triplets, and the measured statement."""
    t = pd.read_csv(tables / "fidelity.csv")
    tr = pd.read_csv(tables / "fidelity_dm_triplets.csv")
    n = int(t["trials"].iloc[0])
    head = "| reading | DM hip | DM knee | SOM hip | SOM knee | worst |"
    lines = [
        f"Expected dislocations (cm; mean over {n} trials, their difference from the paper's 3.88, 3.24, 1.33, 0.69 cm), each factor changed alone from the default:",
        "",
        head,
        "|---|---|---|---|---|---|",
    ]
    for factor, levels in FIDELITY_FACTORS:
        for level in levels:
            if level == FIDELITY_DEFAULT[factor] and factor != "draw":
                continue
            q = t
            for k, v in {**FIDELITY_DEFAULT, factor: level}.items():
                q = q[q[k] == v]
            lines.append(
                _fidelity_row(
                    q.iloc[0],
                    "the default (per coordinate, peak, angular, 4 markers, spread 1, mean)"
                    if level == FIDELITY_DEFAULT[factor]
                    else f"{factor}: {level}",
                )
            )
    lines += [
        "",
        "The five closest of all the grid's readings (draw/amplitude/ω/markers/spread, dislocation):",
        "",
        head,
        "|---|---|---|---|---|---|",
    ]
    best = t.sort_values("max_abs_vs_paper", kind="stable").head(5)
    lines += [_fidelity_row(r, f"{r['reading']}, {r['dislocation']}") for _, r in best.iterrows()]
    lines += [
        "",
        "DM's every ordered marker triplet (origin, X marker, plane marker), the default reading, time-averaged (cm):",
        "",
        "| joint | triplet pairs | min | median | max | the default (each segment's first three) |",
        "|---|---|---|---|---|---|",
    ]
    default_dm = t[(t.reading == "coordinate/peak/angular/m4/s1") & (t.dislocation == "mean")].iloc[0]
    for joint in ("hip", "knee"):
        d = tr[tr.joint == joint].dislocation_cm
        lines.append(
            f"| {joint} | {d.size} | {d.min():.2f} | {d.median():.2f} | {d.max():.2f} | {default_dm[f'dm_{joint}_expected_cm']:.2f} |"
        )
    b = best.iloc[0]
    within = int((t.max_abs_vs_paper <= 0.2).sum())
    low = t[t.som_knee_expected_cm <= 0.69]
    dm_off = (low[["dm_hip_vs_paper", "dm_knee_vs_paper"]].abs().max(axis=1)).min() if len(low) else float("nan")
    hip = tr[tr.joint == "hip"].dislocation_cm
    lines += [
        "",
        f"Measured: {within} of the grid's {len(t)} readings come within 20% of all four of the paper's numbers. "
        f"The closest is {b['reading']} with the {b['dislocation']} definition, {100 * b['max_abs_vs_paper']:.0f}% off at worst. "
        f"The {len(low)} readings that bring SOM's knee to the paper's 0.69 cm or below put DM's hip or knee at least {100 * dm_off:.0f}% off the paper's. "
        f"DM's choice of frame markers alone moves its hip dislocation by a factor of {hip.max() / hip.min():.1f}.",
    ]
    return "\n".join(lines)


PAPER_METHODS = ["dm", "som", "ta", "ba", "gom"]
ANGLE_COLUMNS = [
    ("hip", "flexion"),
    ("hip", "adduction"),
    ("hip", "rotation"),
    ("knee", "flexion"),
    ("knee", "adduction"),
    ("knee", "rotation"),
]


def _pm(mean: float, sd: float, bold: bool) -> str:
    text = f"{mean:.2f} ± {sd:.2f}"
    return f"**{text}**" if bold else text


def angle_errors_table(tables: Path) -> str:
    """The headline: each paper method's mean |joint-angle error| ± SD over the 20 trials (deg, right side)."""
    df = pd.read_csv(tables / "joint_angle_errors.csv")
    df = df[df["side"] == "right"].set_index(["method", "joint", "component"])
    lines = [
        "| method | " + " | ".join(f"{j} {c}" for j, c in ANGLE_COLUMNS) + " |",
        "|" + "---|" * (len(ANGLE_COLUMNS) + 1),
    ]
    for m in PAPER_METHODS:
        bold = m == "gom"
        cells = [_pm(df.loc[(m, j, c), "mean_abs_deg"], df.loc[(m, j, c), "sd_deg"], bold) for j, c in ANGLE_COLUMNS]
        lines.append(f"| {'**GOM**' if bold else m.upper()} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def distances_table(tables: Path) -> str:
    """The headline: dislocations (with the paper's) and joint-centre errors, mean ± SD over the 20 trials (cm, right side)."""
    dis = pd.read_csv(tables / "joint_dislocation.csv")
    dis = dis[dis["side"] == "right"].set_index(["method", "joint"])
    jc = pd.read_csv(tables / "joint_centre_errors.csv")
    jc = jc[jc["side"] == "right"].set_index(["method", "joint_centre"])
    paper = pd.read_csv(tables / "paper_comparison.csv")
    paper = paper[paper["quantity"] == "dislocation"].set_index(["method", "joint"])["paper"]
    lines = [
        "| method | hip dislocation | knee dislocation | paper (hip, knee) | HJC error | KJC error | AJC error |",
        "|---|---|---|---|---|---|---|",
    ]
    for m in PAPER_METHODS:
        bold = m == "gom"
        cells = []
        for j in ("hip", "knee"):
            mean, sd = dis.loc[(m, j), "mean_cm"], dis.loc[(m, j), "sd_cm"]
            cells.append("0" if mean == 0.0 and sd == 0.0 else _pm(mean, sd, False))
        cells.append(
            f"{float(paper[(m, 'hip')]):g}, {float(paper[(m, 'knee')]):g}"
            if (m, "hip") in paper.index
            else "not in the paper"
        )
        cells += [_pm(jc.loc[(m, c), "mean_cm"], jc.loc[(m, c), "sd_cm"], bold) for c in ("HJC", "KJC", "AJC")]
        lines.append(f"| {'**GOM**' if bold else m.upper()} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


#: The conformance run's summary over the corpus (``make conformance`` writes it; the corpus is never in the repository).
CONFORMANCE_SUMMARY = ROOT / "docs" / "gallery" / "conformance_summary.csv"


def conformance_table(tables: Path) -> str:
    """The corpus's Nexus trials: the worst output's mean and max |difference| from Nexus, and the time per trial."""
    if not CONFORMANCE_SUMMARY.is_file():
        return "*`make conformance` writes this table where the corpus is on the machine.*"
    df = pd.read_csv(CONFORMANCE_SUMMARY)
    lines = [
        "| set | trial | frames | outputs | worst mean ° | worst max ° | within | calibration | s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in df.iterrows():
        lines.append(
            f"| {r.set} | {r.trial} | {r.frames} | {r.outputs} | {r.worst_mean_abs_deg:.1e} | {r.worst_max_abs_deg:.1e} | "
            f"{'yes' if r.within else '**no**'} | {'as Nexus' if r.calibration_within else '**differs**'} | {r.seconds:.2f} |"
        )
    return "\n".join(lines)


#: The OpenSim-models study's rows over the corpus (``make osim-study`` writes them; the corpus is never in the repository).
OSIM_STUDY = ROOT / "docs" / "gallery" / "osim_study.csv"
#: The rules in the order the page lists them.
_OSIM_RULES = (
    "bell",
    "harrington",
    "hara",
    "functional",
    "harrington+gom_sc",
    "harrington+sara",
    "given",
    "given+sara",
)


def osim_study_table(tables: Path) -> str:
    """Per hip-centre rule, over the corpus's subjects, trials and sides: bonepose's model against OpenSim IK on each
    subject's own model (mean, and the range over subjects' trials and sides)."""
    if not OSIM_STUDY.is_file():
        return "*`make osim-study` writes this table where the corpus is on the machine.*"
    df = pd.read_csv(OSIM_STUDY)
    lines = [
        "| hip centre, knee axis | runs | knee flexion offset ° | knee flexion r | hip adduction offset ° | "
        "hip adduction r | hip centre from the model's, cm |",
        "|---|---|---|---|---|---|---|",
    ]

    def cell(v: pd.Series, fmt: str) -> str:
        return f"{v.mean():{fmt}} ({v.min():{fmt}} to {v.max():{fmt}})"

    for rule in [r for r in _OSIM_RULES if r in set(df.hip_centre)]:
        d = df[df.hip_centre == rule]
        lines.append(
            f"| {rule} | {len(d)} | {cell(d.knee_flexion_offset_deg, '+.1f')} | {cell(d.knee_flexion_r, '.3f')} | "
            f"{cell(d.hip_adduction_offset_deg, '+.1f')} | {cell(d.hip_adduction_r, '.3f')} | "
            f"{cell(d.hjc_distance_cm, '.1f')} |"
        )
    return "\n".join(lines)


#: GOM's weighting on OpenSim IK under the simulated artefact (``make osim-study`` writes it).
OSIM_WEIGHTING = ROOT / "docs" / "gallery" / "osim_weighting.csv"


def osim_weighting_table(tables: Path) -> str:
    """Per coordinate of the lower body: OpenSim IK's RMS error against the truth with the setup's weights and with
    GOM's, and in how many trials GOM's was smaller."""
    if not OSIM_WEIGHTING.is_file():
        return "*`make osim-study` writes this table where the corpus is on the machine.*"
    df = pd.read_csv(OSIM_WEIGHTING)
    lines = [
        "| coordinate | setup's weights | GOM's weights | trials GOM's smaller |",
        "|---|---|---|---|",
    ]
    for name in dict.fromkeys(df.coordinate):
        if not any(k in name for k in ("pelvis", "hip", "knee", "ankle")):
            continue
        d = df[df.coordinate == name].set_index("weighting")
        s, g = d.loc["setup"], d.loc["trial_mean"]
        lines.append(
            f"| {name} | {s.rms_error_mean:.2f} ± {s.rms_error_sd:.2f} {s.unit} | "
            f"{g.rms_error_mean:.2f} ± {g.rms_error_sd:.2f} {g.unit} | {g.trials_gom_smaller} of {g.trials} |"
        )
    return "\n".join(lines)


TABLES: dict[str, Callable[[Path], str]] = {
    "angle_errors": angle_errors_table,
    "distances": distances_table,
    "beyond": beyond_table,
    "seed_orderings": seed_orderings_table,
    "seed_cells": seed_cells_table,
    "centre_study": centre_study_table,
    "cgm1_study": cgm1_study_table,
    "fidelity": fidelity_table,
    "conformance": conformance_table,
    "osim_study": osim_study_table,
    "osim_weighting": osim_weighting_table,
}


#: The tables the README holds.
README_TABLES = ("angle_errors", "distances")


def render(readme: str, tables: Path, required: tuple[str, ...] | None = None) -> str:
    """``readme`` with every marked table rewritten from ``tables``; each of ``required`` (all when None) must be there."""
    for name, make in TABLES.items():
        pattern = re.compile(rf"(<!-- table:{name} -->)\n.*?(<!-- /table:{name} -->)", re.S)
        if not pattern.search(readme):
            if required is None or name in required:
                raise SystemExit(f"readme_tables: no <!-- table:{name} --> block")
            continue
        body = make(tables)
        readme = pattern.sub(lambda m, body=body: f"{m.group(1)}\n{body}\n{m.group(2)}", readme)
    return readme


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if README.md differs from the baselines' tables")
    ap.add_argument("--baselines", type=Path, default=ROOT / "tests" / "baselines" / "tables")
    ap.add_argument("--readme", type=Path, default=ROOT / "README.md")
    a = ap.parse_args(argv)
    old = a.readme.read_text(encoding="utf-8")
    new = render(old, a.baselines, required=README_TABLES)
    if a.check:
        if new != old:
            print(
                f"readme_tables: {a.readme}: its tables differ from {a.baselines}; run python docs/readme_tables.py",
                file=sys.stderr,
            )
            return 1
        return 0
    if new != old:
        a.readme.write_text(new, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
