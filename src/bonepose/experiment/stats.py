"""Statistics over trials: bootstrap confidence intervals, paired tests against GOM, Holm's correction.

Every random draw comes from a seeded :class:`numpy.random.Generator`, so the
intervals are the same, byte for byte, for the same config.
"""

from __future__ import annotations

from typing import cast

import numpy as np
from numpy.typing import NDArray

__all__ = ["bootstrap_ci", "bootstrap_indices", "summary_cell", "holm", "paired_tests", "BOOTSTRAP_RESAMPLES"]

#: Resamples of the percentile bootstrap.
BOOTSTRAP_RESAMPLES = 2000


def bootstrap_indices(rng: np.random.Generator, n: int, resamples: int = BOOTSTRAP_RESAMPLES) -> NDArray[np.int64]:
    """(resamples, n) trial indices drawn with replacement."""
    return rng.integers(0, n, size=(resamples, n))


def bootstrap_ci(
    values: NDArray | list[float],
    rng: np.random.Generator | None = None,
    level: float = 0.95,
    resamples: int = BOOTSTRAP_RESAMPLES,
    indices: NDArray | None = None,
) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean over trials (NaN with fewer than two values).

    ``indices`` (from :func:`bootstrap_indices`) reuses one set of resamples,
    so that every row of a table is resampled by the same trials: equal
    data then get equal intervals, and rows stay comparable.
    """
    v = np.asarray(values, dtype=float)
    if v.size < 2:
        return float("nan"), float("nan")
    if indices is None and rng is None:
        raise ValueError("bootstrap_ci needs a seeded rng or the indices of its resamples")
    idx = indices if indices is not None else bootstrap_indices(cast(np.random.Generator, rng), v.size, resamples)
    means = v[idx].mean(axis=1)
    a = (1.0 - level) / 2.0
    lo, hi = np.quantile(means, [a, 1.0 - a])
    return float(lo), float(hi)


def summary_cell(
    values: NDArray | list[float], rng: np.random.Generator, resamples: dict[int, NDArray]
) -> tuple[float, float, float, float, int]:
    """A table cell over trials: the mean of ``values``, its bootstrap interval (lo, hi), the SD (ddof 1; 0 for one
    value) and the count. The resamples of each count are drawn from ``rng`` once and kept in ``resamples``, so
    that every row of a table with that many trials is resampled by the same trials."""
    v = np.asarray(values)
    if v.size not in resamples:
        resamples[v.size] = bootstrap_indices(rng, v.size)
    lo, hi = bootstrap_ci(v, indices=resamples[v.size])
    return float(v.mean()), lo, hi, float(v.std(ddof=1)) if v.size > 1 else 0.0, int(v.size)


def holm(p: NDArray | list[float]) -> NDArray:
    """Holm–Bonferroni adjusted p-values (NaN stays NaN and is not counted)."""
    p = np.asarray(p, dtype=float)
    out = np.full(p.shape, np.nan)
    ok = np.flatnonzero(np.isfinite(p))
    m = ok.size
    if m == 0:
        return out
    order = ok[np.argsort(p[ok], kind="stable")]
    adj = np.maximum.accumulate(np.minimum(1.0, (m - np.arange(m)) * p[order]))
    out[order] = adj
    return out


def paired_tests(values: dict[str, dict[tuple, NDArray]], reference: str = "gom") -> dict[str, list]:
    """Wilcoxon signed-rank test of every method against ``reference``, trial by trial, with Holm's correction.

    ``values[method][key]`` is the (n_trials,) per-trial value of a measure
    ``key = (measure, joint, side, component)``; trials are paired by index.
    The family for Holm's correction is every (method, key) test here. A
    test whose differences are all zero has p = 1.
    """
    from scipy.stats import wilcoxon  # scipy's submodule on first use: start-up does not pay for it

    rows: dict[str, list] = {
        c: []
        for c in (
            "method",
            "measure",
            "joint",
            "side",
            "component",
            "n_trials",
            "mean_method",
            "mean_reference",
            "mean_difference",
            "method_better_trials",
            "p_value",
            "p_holm",
        )
    }
    ref = values[reference]
    for m, by_key in values.items():
        if m == reference:
            continue
        for key, v in by_key.items():
            r = ref[key]
            d = np.asarray(v, float) - np.asarray(r, float)
            if np.all(np.abs(d) <= 1e-12 * np.maximum(np.abs(r), 1.0)):
                p = 1.0
            else:
                p = float(wilcoxon(v, r, zero_method="wilcox").pvalue)
            for c, x in zip(
                rows,
                (m, *key, int(d.size), float(np.mean(v)), float(np.mean(r)), float(np.mean(d)), int(np.sum(d < 0)), p),
                strict=False,
            ):
                rows[c].append(x)
            rows["p_holm"].append(float("nan"))
    rows["p_holm"] = [float(x) for x in holm(rows["p_value"])]
    return rows
