"""Regression checks of a workflow run against committed baselines.

- **Tables:** every cell of every result table; numbers within an absolute
  tolerance (1e-9 by default), text exactly.
- **Figures:** ``matplotlib.testing.compare.compare_images`` with a small
  RMS tolerance; the new image and the difference image are kept for a
  person to look at.
- **Recordings:** each recording's logical content (entities, components,
  frames and values, not the container's bytes, which Rerun does not keep
  stable) by its fingerprint (:func:`recording_fingerprint`): per entity,
  its components, frames and every value that is not a float exactly, and
  its floats by their count, sum, sum of magnitudes, sum of squares, least
  and greatest, within a relative 1e-9. Not a hash of the floats: the
  last digit of a float64 differs between processors (numpy's SIMD paths
  for sin, exp and the like), and one changed digit changes a hash.
  :func:`recording_digest` is the exact hash, for two runs on one machine.

Each check returns a list of :class:`Difference`; an empty list is a pass.
``python -m bonepose._workflow.regression`` runs them and, with ``--update``, writes
new baselines.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import shutil
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bonepose._shared.atomic import atomic_write_text
from bonepose.io.tables import read_csv
from bonepose.viz.recording import read_recording

__all__ = [
    "Difference",
    "TABLES",
    "FIGURES",
    "compare_tables",
    "compare_figures",
    "recording_digest",
    "recording_fingerprint",
    "fingerprint_differences",
    "compare_recordings",
    "check",
    "update_baselines",
]

_BEYOND = ("sinusoid", "joint_driven", "rigid_cluster")
TABLES = (
    ("joint_angle_errors", "joint_dislocation", "joint_centre_errors", "paper_comparison", "convergence")
    + tuple(f"beyond_{a}{sfx}" for a in _BEYOND for sfx in ("", "_vs_gom"))
    + ("seed_robustness", "seed_orderings")
    + tuple(f"centre_study_{a}{sfx}" for a in ("sinusoid", "joint_driven") for sfx in ("", "_vs_gom"))
    + ("centre_study_score_sweep", "cgm1_study", "cgm1_study_vs_pig", "fidelity", "fidelity_dm_triplets")
)
FIGURES = (
    ("fig1_typical_trial", "fig2_angle_errors", "fig3_joint_centres", "beyond_amplitude_sweep")
    + tuple(f"beyond_{a}_angle_errors" for a in _BEYOND)
    + tuple(f"centre_study_{a}" for a in ("sinusoid", "joint_driven"))
    + ("cgm1_study", "fidelity")
)
TABLE_ATOL = 1e-9
FIGURE_RMS_TOL = 0.5
RECORDING_FINGERPRINTS = "recordings.json"
#: Relative tolerance on a recording's float sums (of the larger of 1 and the baseline's magnitude).
RECORDING_RTOL = 1e-9
_FLOAT_STATS = ("sum", "abs", "sq", "min", "max")


@dataclass(frozen=True)
class Difference:
    """One regression: where, what the baseline says, what the run says, and the tolerance."""

    where: str
    baseline: str
    new: str
    tolerance: str = ""

    def __str__(self) -> str:
        tol = f" (tolerance {self.tolerance})" if self.tolerance else ""
        return f"{self.where}: baseline {self.baseline}, new {self.new}{tol}"


def _number(s: str) -> float | None:
    try:
        return float(s)
    except ValueError:
        return None


def _pairs(
    out: list[Difference], baseline_dir: Path, results_dir: Path, sub: str, names: Iterable[str], ext: str, kind: str
) -> Iterator[tuple[str, Path, Path]]:
    """Yield (name, baseline path, new path), recording a Difference where either is missing."""
    for name in names:
        base_p = baseline_dir / sub / f"{name}.{ext}"
        new_p = results_dir / sub / f"{name}.{ext}"
        what = f"{kind} {name}" + (f".{ext}" if kind == "figure" else "")
        if not base_p.is_file():
            out.append(Difference(what, "missing from the baselines", str(new_p)))
        elif not new_p.is_file():
            out.append(Difference(what, str(base_p), "missing from the run"))
        else:
            yield name, base_p, new_p


def compare_tables(
    baseline_dir: Path, results_dir: Path, *, atol: float = TABLE_ATOL, names: Iterable[str] = TABLES
) -> list[Difference]:
    """Compare ``results_dir/tables/<name>.csv`` with ``baseline_dir/tables/<name>.csv``.

    Examples
    --------
    The baselines against themselves: no difference.

    >>> from pathlib import Path
    >>> compare_tables(Path("tests/baselines"), Path("tests/baselines"))
    []
    """
    out: list[Difference] = []
    for name, base_p, new_p in _pairs(out, baseline_dir, results_dir, "tables", names, "csv", "table"):
        base, new = read_csv(base_p), read_csv(new_p)
        if list(base) != list(new):
            out.append(Difference(f"table {name} columns", ",".join(base), ",".join(new)))
            continue
        n_b, n_n = len(next(iter(base.values()), [])), len(next(iter(new.values()), []))
        if n_b != n_n:
            out.append(Difference(f"table {name} rows", str(n_b), str(n_n)))
            continue
        for col in base:
            for row, (b, n) in enumerate(zip(base[col], new[col], strict=True)):
                fb, fn = _number(b), _number(n)
                if fb is not None and fn is not None:
                    same = (math.isnan(fb) and math.isnan(fn)) or abs(fb - fn) <= atol
                    if not same:
                        out.append(
                            Difference(
                                f"table {name} row {row + 1} column {col}",
                                b,
                                n,
                                f"abs {atol:g}, off by {abs(fb - fn):.3g}",
                            )
                        )
                elif b != n:
                    out.append(Difference(f"table {name} row {row + 1} column {col}", repr(b), repr(n), "exact"))
    return out


def compare_figures(
    baseline_dir: Path,
    results_dir: Path,
    diff_dir: Path,
    *,
    tol: float = FIGURE_RMS_TOL,
    names: Iterable[str] = FIGURES,
) -> list[Difference]:
    """Compare PNG figures; on a mismatch, copy the new image and the diff into ``diff_dir``."""
    from matplotlib.testing.compare import compare_images  # matplotlib on first use: the figure check only

    out: list[Difference] = []
    for name, base_p, new_p in _pairs(out, baseline_dir, results_dir, "figures", names, "png", "figure"):
        diff_dir.mkdir(parents=True, exist_ok=True)
        work = diff_dir / f"{name}.png"
        shutil.copyfile(new_p, work)
        try:
            res = compare_images(str(base_p), str(work), tol, in_decorator=True)
        except Exception as e:  # noqa: BLE001 - a size mismatch raises ImageComparisonFailure
            out.append(Difference(f"figure {name}.png", str(base_p), f"not comparable: {e}", f"RMS {tol}"))
            continue
        if res is None:
            work.unlink()
        else:
            out.append(
                Difference(
                    f"figure {name}.png", str(base_p), f"RMS {res['rms']:.3f}; diff image {res['diff']}", f"RMS {tol}"
                )
            )
    return out


def _cells(frames: Any, values: list) -> list[tuple[int | None, object]]:
    """A component's cells as (frame, value) in frame order (static data: None, in row order)."""
    order = sorted(range(len(values)), key=lambda k: int(frames[k]) if len(frames) else k)
    return [(int(frames[k]) if len(frames) else None, values[k]) for k in order]


def recording_digest(path: Path) -> str:
    """SHA-256 of a recording's logical content (the blueprint excluded)."""

    data = read_recording(path)
    h = hashlib.sha256()
    for entity in sorted(data):
        for comp in sorted(data[entity]):
            payload = [[f, v] for f, v in _cells(*data[entity][comp])]
            h.update(json.dumps([entity, comp, payload], separators=(",", ":")).encode())
    return h.hexdigest()


def _leaves(v: Any, floats: list[float]) -> object:
    """Split a cell into its floats (appended) and its shape with everything else (returned)."""
    if isinstance(v, float):
        floats.append(v)
        return "f"
    if isinstance(v, list | tuple):
        return [_leaves(x, floats) for x in v]
    if isinstance(v, dict):
        return {k: _leaves(x, floats) for k, x in sorted(v.items())}
    return v


def recording_fingerprint(path: Path) -> dict[str, dict]:
    """A recording's logical content (the blueprint excluded), by entity: ``exact`` (a SHA-256 of its
    components' names, frames and every value that is not a float, with the cells' shapes), and its floats'
    ``count``, ``nonfinite``, ``sum``, ``abs`` (sum of magnitudes), ``sq`` (sum of squares), ``min`` and ``max``."""

    data = read_recording(path)
    out: dict[str, dict] = {}
    for entity in sorted(data):
        floats: list[float] = []
        shape = []
        for comp in sorted(data[entity]):
            shape.append([comp, [[f, _leaves(v, floats)] for f, v in _cells(*data[entity][comp])]])
        finite = [x for x in floats if math.isfinite(x)]
        fp: dict = {
            "exact": hashlib.sha256(json.dumps(shape, separators=(",", ":")).encode()).hexdigest()[:24],
            "count": len(floats),
            "nonfinite": len(floats) - len(finite),
        }
        if finite:
            fp |= {
                "sum": math.fsum(finite),
                "abs": math.fsum(abs(x) for x in finite),
                "sq": math.fsum(x * x for x in finite),
                "min": min(finite),
                "max": max(finite),
            }
        out[entity] = fp
    return out


def fingerprint_differences(
    name: str, base: dict[str, dict], new: dict[str, dict], rtol: float = RECORDING_RTOL
) -> list[Difference]:
    """Where recording ``name``'s fingerprint ``new`` differs from ``base`` (:func:`recording_fingerprint`): exact fields exactly, float sums within ``rtol``."""
    out = []
    for key in sorted(set(base) | set(new)):
        b, n = base.get(key), new.get(key)
        where = f"recording {name}.rrd {key}"
        if b is None or n is None:
            out.append(Difference(where, "absent" if b is None else "present", "absent" if n is None else "present"))
            continue
        for field in ("exact", "count", "nonfinite"):
            if b.get(field) != n.get(field):
                out.append(Difference(f"{where} {field}", str(b.get(field)), str(n.get(field)), "exact"))
        for field in _FLOAT_STATS:
            if field in b and field in n:
                scale = max(1.0, abs(b[field]), b["abs"] if field in ("sum", "abs") else 0.0)
                if not abs(n[field] - b[field]) <= rtol * scale:
                    out.append(Difference(f"{where} {field}", repr(b[field]), repr(n[field]), f"relative {rtol:g}"))
    return out


def compare_recordings(baseline_dir: Path, results_dir: Path, *, rtol: float = RECORDING_RTOL) -> list[Difference]:
    """Each committed recording's fingerprint against the run's (see the module)."""
    base_p = baseline_dir / RECORDING_FINGERPRINTS
    if not base_p.is_file():
        return [Difference("recordings", "no committed fingerprints", str(base_p))]
    base = json.loads(base_p.read_text(encoding="utf-8"))
    out = []
    for name, fp in base.items():
        p = results_dir / "recordings" / f"{name}.rrd"
        if not p.is_file():
            out.append(Difference(f"recording {name}.rrd", "in the baselines", "missing from the run"))
            continue
        out += fingerprint_differences(name, fp, recording_fingerprint(p), rtol)
    return out


def check(baseline_dir: Path, results_dir: Path, diff_dir: Path) -> list[Difference]:
    """All three checks."""
    return (
        compare_tables(baseline_dir, results_dir)
        + compare_figures(baseline_dir, results_dir, diff_dir)
        + compare_recordings(baseline_dir, results_dir)
    )


def _fingerprints_json(prints: dict[str, dict[str, dict]]) -> str:
    """JSON with one line per recording's entity, so that a baseline change reads as a diff of entities."""
    recs = []
    for name, fp in prints.items():
        rows = ",\n".join(
            f"  {json.dumps(e)}: {json.dumps(v, sort_keys=True, separators=(',', ':'))}" for e, v in fp.items()
        )
        recs.append(f" {json.dumps(name)}: {{\n{rows}\n }}")
    return "{\n" + ",\n".join(recs) + "\n}\n"


def update_baselines(baseline_dir: Path, results_dir: Path) -> None:
    """Copy a run's tables and figures, and fingerprint its recordings, into ``baseline_dir``."""
    for name in TABLES:
        dst = baseline_dir / "tables" / f"{name}.csv"
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(results_dir / "tables" / f"{name}.csv", dst)
    for name in FIGURES:
        dst = baseline_dir / "figures" / f"{name}.png"
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(results_dir / "figures" / f"{name}.png", dst)
    prints = {p.stem: recording_fingerprint(p) for p in sorted((results_dir / "recordings").glob("*.rrd"))}
    atomic_write_text(baseline_dir / RECORDING_FINGERPRINTS, _fingerprints_json(prints))
    (baseline_dir / "recordings.sha256.json").unlink(missing_ok=True)  # the exact hashes these fingerprints replaced


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bonepose._workflow.regression", description=__doc__.split("\n\n")[0])
    ap.add_argument("--baselines", type=Path, default=Path("tests/baselines"))
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--diff-dir", type=Path, default=Path("results/regression"))
    ap.add_argument("--update", action="store_true", help="write the run's outputs as the new baselines")
    a = ap.parse_args(argv)
    if a.update:
        update_baselines(a.baselines, a.results)
        print(f"baselines updated in {a.baselines} from {a.results}: review them with git diff before committing")
        return 0
    diffs = check(a.baselines, a.results, a.diff_dir)
    for d in diffs:
        print(d, file=sys.stderr)
    print(f"regression: {len(diffs)} difference(s) against {a.baselines}")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
