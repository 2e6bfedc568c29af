"""The seed study: its cells and orderings on tables whose answers are known, and its one-seed case against the default run."""

from __future__ import annotations

import numpy as np
import pytest

from bonepose.io.tables import read_csv
from bonepose.methods.registry import paper_methods
from bonepose.studies.seeds import ORDERINGS, seed_cells, seed_orderings, seed_study, seed_summary


def _tables(
    angle: dict[str, float], dislocation: dict[str, float], hjc: dict[str, float], chain=(0.5, 4.0, 4.5)
) -> dict:
    """Ensemble tables of the paper's five methods: every angle component of a method gets angle[method]."""
    ms = list(angle)
    a = {c: [] for c in ("method", "joint", "side", "component", "mean_abs_deg")}
    for m in ms:
        for j in ("hip", "knee"):
            for c in ("flexion", "adduction", "rotation"):
                for k, v in zip(a, (m, j, "right", c, angle[m]), strict=True):
                    a[k].append(v)
    d = {c: [] for c in ("method", "joint", "side", "mean_cm")}
    for m in ms:
        for j in ("hip", "knee"):
            for k, v in zip(d, (m, j, "right", dislocation[m]), strict=True):
                d[k].append(v)
    jc = {c: [] for c in ("method", "joint_centre", "side", "mean_cm")}
    for m in ms:
        for c, v in zip(("HJC", "KJC", "AJC"), chain if m == "ta" else (hjc[m], 1.0, 1.0), strict=True):
            for k, x in zip(jc, (m, c, "right", hjc[m] if c == "HJC" else v), strict=True):
                jc[k].append(x)
    return {"joint_angle_errors": a, "joint_dislocation": d, "joint_centre_errors": jc}


PAPERLIKE = _tables(
    {"dm": 7.0, "som": 3.5, "ta": 3.5, "ba": 3.5, "gom": 1.0},
    {"dm": 5.0, "som": 3.0, "ta": 0.0, "ba": 0.0, "gom": 0.0},
    {"dm": 5.0, "som": 3.5, "ta": 0.5, "ba": 4.0, "gom": 0.4},
)


def test_every_ordering_holds_on_tables_built_to_satisfy_them():
    o = seed_orderings({1: PAPERLIKE})
    assert len(o["ordering"]) == len(ORDERINGS) and all(o["holds"]), [
        n for n, h in zip(o["ordering"], o["holds"], strict=True) if not h
    ]


@pytest.mark.parametrize(
    ("edit", "broken"),
    [
        (
            lambda t: t["joint_angle_errors"]["mean_abs_deg"].__setitem__(-1, 9.0),
            {"gom_smallest_knee_rotation", "dm_largest_knee_rotation"},
        ),
        (lambda t: t["joint_dislocation"]["mean_cm"].__setitem__(0, 2.0), {"dm_over_som_hip_dislocation"}),
        (lambda t: t["joint_dislocation"]["mean_cm"].__setitem__(-1, 1e-4), {"linked_never_dislocate"}),
        (
            lambda t: t["joint_centre_errors"]["mean_cm"].__setitem__(-3, 0.5),
            {"gom_smallest_hjc"},
        ),  # a tie is not "smallest"
        (lambda t: t["joint_centre_errors"]["mean_cm"].__setitem__(8, 4.0), {"ta_ajc_over_kjc"}),
    ],
)
def test_one_broken_ordering_is_the_only_one_reported(edit, broken):
    import copy

    t = copy.deepcopy(PAPERLIKE)
    edit(t)
    o = seed_orderings({7: t})
    assert {n for n, h in zip(o["ordering"], o["holds"], strict=True) if not h} == broken


def test_cells_give_mean_sd_range_and_the_gap_to_the_paper_in_sds():
    lo = _tables(
        {"dm": 7.0, "som": 3.5, "ta": 3.5, "ba": 3.5, "gom": 1.0},
        {"dm": 4.0, "som": 2.0, "ta": 0.0, "ba": 0.0, "gom": 0.0},
        {"dm": 5.0, "som": 3.5, "ta": 0.5, "ba": 4.0, "gom": 0.4},
    )
    hi = _tables(
        {"dm": 9.0, "som": 3.5, "ta": 3.5, "ba": 3.5, "gom": 1.0},
        {"dm": 6.0, "som": 2.0, "ta": 0.0, "ba": 0.0, "gom": 0.0},
        {"dm": 5.0, "som": 3.5, "ta": 0.5, "ba": 4.0, "gom": 0.4},
    )
    c = seed_cells({1: lo, 2: hi})
    row = {
        (t, m, j, comp): i
        for i, (t, m, j, comp) in enumerate(zip(c["table"], c["method"], c["joint"], c["component"], strict=True))
    }
    i = row[("joint_angle_errors", "dm", "hip", "adduction")]
    assert (c["mean"][i], c["min"][i], c["max"][i], c["n_seeds"][i]) == (8.0, 7.0, 9.0, 2)
    assert c["sd"][i] == pytest.approx(np.sqrt(2.0)) and np.isnan(c["paper"][i]) and np.isnan(c["gap_in_sd"][i])
    i = row[("joint_dislocation", "dm", "hip", "")]
    assert c["paper"][i] == 3.88 and c["gap_in_sd"][i] == pytest.approx((5.0 - 3.88) / np.sqrt(2.0))
    i = row[("joint_dislocation", "som", "hip", "")]  # no spread: no gap
    assert c["sd"][i] == 0.0 and np.isnan(c["gap_in_sd"][i])
    text = seed_summary(c, seed_orderings({1: lo, 2: hi}))
    assert "2 seeds (1, 2)" in text and "DM hip: 5.00 ± 1.41 cm" in text


@pytest.mark.slow
def test_the_default_seed_of_the_study_is_the_default_run(model, truth, sim, cfg, run_dir):
    """seed_study at config's seed gives the default run's table means (one job per trial there), to the last digit."""
    from bonepose.methods.gom import GomOptions

    t = seed_study(model, truth, sim, [sim.seed], paper_methods(), GomOptions(**cfg["gom"]))[sim.seed]
    base = read_csv(run_dir / "results" / "tables" / "joint_angle_errors.csv")
    ours = {
        (m, j, s, c): v
        for m, j, s, c, v in zip(
            *(t["joint_angle_errors"][k] for k in ("method", "joint", "side", "component", "mean_abs_deg")), strict=True
        )
    }
    n = 0
    for m, j, s, c, v in zip(*(base[k] for k in ("method", "joint", "side", "component", "mean_abs_deg")), strict=True):
        if m in paper_methods():
            assert ours[(m, j, s, c)] == float(v), (m, j, c)
            n += 1
    assert n == len(ours)
