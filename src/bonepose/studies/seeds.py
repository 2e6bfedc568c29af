"""How much the paper's numbers move with the draw: the default experiment at many seeds.

The paper's ensemble numbers are means over 20 simulated trials, so they carry
a sampling spread. :func:`seed_study` reruns the experiment (the same truth,
the same artefact settings, the paper's methods) at each of several seeds;
:func:`seed_cells` gives every cell of the paper's tables its mean, SD, min
and max across seeds, beside the paper's number where it gives one and the
gap to it in SDs of the seeds' spread; :func:`seed_orderings` says, per seed,
whether each ordering the paper states holds (:data:`ORDERINGS`);
:func:`seed_summary` says it in words.

Tables are column dicts, as in :mod:`bonepose.experiment.tables`; values keep the
tables' units (degrees, centimetres).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from bonepose.experiment.settings import SimulationSettings
from bonepose.experiment.simulation import score_trials
from bonepose.experiment.tables import PAPER, ensemble_tables
from bonepose.experiment.truth import Truth
from bonepose.methods.gom import GomOptions
from bonepose.model import Model

__all__ = ["Ordering", "ORDERINGS", "DISLOCATION_ZERO_CM", "seed_study", "seed_cells", "seed_orderings", "seed_summary"]

Tables = dict[str, dict[str, list]]

#: A dislocation this small (cm) is none: the linked methods' are 1e-9 m by construction.
DISLOCATION_ZERO_CM = 1e-6


def seed_study(
    model: Model,
    truth: Truth,
    sim: SimulationSettings,
    seeds: Sequence[int],
    methods: Sequence[str],
    gom_options: GomOptions = GomOptions(),
) -> dict[int, Tables]:
    """The paper's ensemble tables (:func:`bonepose.experiment.tables.ensemble_tables`, no CIs) at each seed.

    Everything but the seed is ``sim``'s: trial k of seed s is
    ``SeedSequence(s).spawn(trials)[k]``, as in the default experiment.
    """
    out: dict[int, Tables] = {}
    for seed in seeds:
        s = replace(sim, seed=int(seed))
        out[int(seed)] = ensemble_tables({m: score_trials(model, truth, s, m, gom_options) for m in methods})
    return out


def _rows(tables: Tables) -> dict[tuple[str, str, str, str, str, str], float]:
    """{(table, method, joint, side, component, unit): ensemble mean} over the three tables."""
    out: dict[tuple[str, str, str, str, str, str], float] = {}
    a = tables["joint_angle_errors"]
    for m, j, s, c, v in zip(a["method"], a["joint"], a["side"], a["component"], a["mean_abs_deg"], strict=True):
        out[("joint_angle_errors", m, j, s, c, "deg")] = float(v)
    d = tables["joint_dislocation"]
    for m, j, s, v in zip(d["method"], d["joint"], d["side"], d["mean_cm"], strict=True):
        out[("joint_dislocation", m, j, s, "", "cm")] = float(v)
    c_ = tables["joint_centre_errors"]
    for m, j, s, v in zip(c_["method"], c_["joint_centre"], c_["side"], c_["mean_cm"], strict=True):
        out[("joint_centre_errors", m, j, s, "", "cm")] = float(v)
    return out


def seed_cells(per_seed: dict[int, Tables]) -> dict[str, list]:
    """Every cell of the paper's tables across seeds.

    Columns: ``table``, ``method``, ``joint`` (or joint centre), ``side``,
    ``component`` (empty for distances), ``unit``, ``mean``, ``sd`` (sample
    SD across seeds), ``min``, ``max``, ``n_seeds``, ``paper`` (the paper's
    number, NaN where it gives none) and ``gap_in_sd`` ((mean − paper) / sd;
    NaN where there is no paper number or no spread).
    """
    rows = {seed: _rows(t) for seed, t in per_seed.items()}
    keys = list(next(iter(rows.values())))
    cols = (
        "table",
        "method",
        "joint",
        "side",
        "component",
        "unit",
        "mean",
        "sd",
        "min",
        "max",
        "n_seeds",
        "paper",
        "gap_in_sd",
    )
    out: dict[str, list] = {c: [] for c in cols}
    for key in keys:
        v = np.array([r[key] for r in rows.values()])
        mean, sd = float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else float("nan")
        table, method, joint = key[0], key[1], key[2]
        paper = (
            PAPER.get(("dislocation_cm", method, joint), float("nan")) if table == "joint_dislocation" else float("nan")
        )
        gap = (mean - paper) / sd if np.isfinite(paper) and np.isfinite(sd) and sd > 0 else float("nan")
        for c, x in zip(cols, (*key, mean, sd, float(v.min()), float(v.max()), int(v.size), paper, gap), strict=True):
            out[c].append(x)
    return out


@dataclass(frozen=True)
class Ordering:
    """One ordering the paper states, as a test on one seed's tables for one side."""

    name: str
    statement: str
    holds: Callable[[dict[tuple, float], str], bool]


def _value(r: dict[tuple, float], table: str, method: str, joint: str, side: str, component: str = "") -> float:
    unit = "deg" if table == "joint_angle_errors" else "cm"
    return r[(table, method, joint, side, component, unit)]


def _extreme(joint: str, component: str, best: bool) -> Callable[[dict[tuple, float], str], bool]:
    """GOM strictly smallest (best) or DM strictly largest (not best) among the paper's methods."""

    def holds(r: dict[tuple, float], side: str) -> bool:
        table = "joint_angle_errors" if component else "joint_centre_errors"
        vals = {m: _value(r, table, m, joint, side, component) for m in ("dm", "som", "ta", "ba", "gom")}
        target = "gom" if best else "dm"
        others = [v for m, v in vals.items() if m != target]
        return vals[target] < min(others) if best else vals[target] > max(others)

    return holds


def _dm_over_som(joint: str) -> Callable[[dict[tuple, float], str], bool]:
    return lambda r, side: (
        _value(r, "joint_dislocation", "dm", joint, side) > _value(r, "joint_dislocation", "som", joint, side)
    )


def _linked_never_dislocate(r: dict[tuple, float], side: str) -> bool:
    return all(
        _value(r, "joint_dislocation", m, j, side) <= DISLOCATION_ZERO_CM
        for m in ("ta", "ba", "gom")
        for j in ("hip", "knee")
    )


def _ta_grows(proximal: str, distal: str) -> Callable[[dict[tuple, float], str], bool]:
    return lambda r, side: (
        _value(r, "joint_centre_errors", "ta", proximal, side) < _value(r, "joint_centre_errors", "ta", distal, side)
    )


#: The orderings the paper states (its Results and Discussion), each testable on one seed.
ORDERINGS: tuple[Ordering, ...] = (
    *(
        Ordering(f"gom_smallest_{j}_{c}", f"GOM has the smallest {j} {c} error", _extreme(j, c, True))
        for j in ("hip", "knee")
        for c in ("adduction", "rotation")
    ),
    *(
        Ordering(f"dm_largest_{j}_{c}", f"DM has the largest {j} {c} error", _extreme(j, c, False))
        for j in ("hip", "knee")
        for c in ("adduction", "rotation")
    ),
    Ordering("dm_over_som_hip_dislocation", "DM dislocates the hip more than SOM", _dm_over_som("hip")),
    Ordering("dm_over_som_knee_dislocation", "DM dislocates the knee more than SOM", _dm_over_som("knee")),
    Ordering("linked_never_dislocate", "TA, BA and GOM never dislocate", _linked_never_dislocate),
    Ordering("gom_smallest_hjc", "GOM's hip centre is the closest to the truth", _extreme("HJC", "", True)),
    Ordering("dm_largest_hjc", "DM's hip centre is the farthest from the truth", _extreme("HJC", "", False)),
    Ordering(
        "ta_kjc_over_hjc",
        "TA's error grows down the chain: its KJC error exceeds its HJC error",
        _ta_grows("HJC", "KJC"),
    ),
    Ordering(
        "ta_ajc_over_kjc",
        "TA's error grows down the chain: its AJC error exceeds its KJC error",
        _ta_grows("KJC", "AJC"),
    ),
)


def seed_orderings(per_seed: dict[int, Tables], side: str = "right") -> dict[str, list]:
    """Per seed and ordering of :data:`ORDERINGS`: ``seed``, ``ordering``, ``statement``, ``holds`` (bool)."""
    out: dict[str, list] = {c: [] for c in ("seed", "ordering", "statement", "holds")}
    for seed, tables in per_seed.items():
        r = _rows(tables)
        for o in ORDERINGS:
            for c, v in zip(out, (seed, o.name, o.statement, bool(o.holds(r, side))), strict=True):
                out[c].append(v)
    return out


def seed_summary(cells: dict[str, list], orderings: dict[str, list], side: str = "right") -> str:
    """The study in words (Markdown): how often each ordering holds, and the dislocation gaps against the seeds' spread."""
    seeds = sorted(set(orderings["seed"]))
    n = len(seeds)
    lines = [
        "# How much the paper's numbers move with the seed",
        "",
        f"The default experiment at {n} seeds ({', '.join(map(str, seeds))}); everything but the seed as in config.yaml. {side} side.",
        "",
        "## The paper's orderings",
        "",
    ]
    for o in ORDERINGS:
        held = [
            s
            for s, name, h in zip(orderings["seed"], orderings["ordering"], orderings["holds"], strict=True)
            if name == o.name and h
        ]
        failed = [s for s in seeds if s not in held]
        tail = f"; not at seed {', '.join(map(str, failed))}" if failed else ""
        lines.append(f"- {o.statement}: {len(held)} of {n} seeds{tail}.")
    lines += [
        "",
        "## Our dislocations against the paper's",
        "",
        "The gap is given in SDs of the seeds' spread of a 20-trial mean, and in SDs of the difference of two such",
        "means (√2 times more), as if the paper's number were one more draw of the same experiment. It is called",
        "larger than the draw when it exceeds 3 of the latter.",
        "",
    ]
    for i, table in enumerate(cells["table"]):
        if (
            table != "joint_dislocation"
            or cells["side"][i] != side
            or not np.isfinite(cells["paper"][i])
            or cells["paper"][i] == 0
        ):
            continue
        m, j, mean, sd, lo, hi, paper, gap = (
            cells[c][i] for c in ("method", "joint", "mean", "sd", "min", "max", "paper", "gap_in_sd")
        )
        two = gap / np.sqrt(2.0)
        verdict = "larger than the draw" if abs(two) > 3 else "within the draw"
        lines.append(
            f"- {m.upper()} {j}: {mean:.2f} ± {sd:.2f} cm across seeds (range {lo:.2f}–{hi:.2f}); the paper's {paper:.2f} cm is "
            f"{gap:+.1f} SD away ({two:+.1f} SD of a difference of two draws): {verdict}."
        )
    return "\n".join(lines) + "\n"
