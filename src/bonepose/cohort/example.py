"""The example cohort: OpenSim's subject01 and the Vicon sample, and synthetic subjects made from subject01.

A synthetic subject is subject01 rescaled, walking subject01's walk at
another speed, with the paper's skin artefact on every marker:

1. **Anthropometry.** subject01's static trial is scaled about a point on
   the floor under its pelvis: the lab's X (subject01's direction of walking) and Y (vertical)
   by ``s ~ U(`` :data:`SCALE_RANGE` ``)``, Z (mediolateral) by ``s · w``,
   ``w ~ U(`` :data:`WIDTH_RANGE` ``)``. Calibrating on it gives the
   subject's model (both legs, ball-jointed feet).
2. **Motion.** GOM reconstructs subject01's walk on subject01's own
   model; its coordinates, the pelvis's path scaled as the static, drive
   the subject's model (:func:`bonepose.experiment.truth.smoothed_cycle`: low-passed at
   :data:`CUTOFF_HZ`, resampled over the whole walk onto ``N / v`` frames
   at the walk's rate, so that the subject walks ``v`` times as fast).
   ``v ~ U(`` :data:`SPEEDS` ``[condition])``: ``walk`` and ``fast``.
3. **Artefact.** The paper's ``A sin(ωt + φ)`` on every coordinate of every
   marker (:func:`bonepose.experiment.artefacts.sinusoid`), with its limits
   (:data:`AMPLITUDE_MAX_M`; the feet, which the paper has not, 5 mm) and ω up to
   3 × 2π × the walk's stride frequency.

Every draw comes from one seeded generator per subject
(``SeedSequence(seed).spawn``), so the files are the same bytes on every
run (and a rerun leaves unchanged files untouched, so the workflow has nothing to redo). :func:`write_example` writes the trials as TRC and the two sample sheets
(:mod:`bonepose.cohort.sheets`), the real subjects' rows pointing at the
repository's copies of their files.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bonepose.calibration.hip_centre import HipCentre
from bonepose.calibration.static import calibrate
from bonepose.exceptions import InputError
from bonepose.experiment.artefacts import amplitude_limits, sinusoid
from bonepose.experiment.settings import TruthSettings
from bonepose.experiment.truth import smoothed_cycle
from bonepose.io.markermap import load_markermap
from bonepose.io.trc import read_trc, write_trc
from bonepose.io.trial import MarkerTrial
from bonepose.methods import gom
from bonepose.model import Coordinates

__all__ = [
    "write_example",
    "ExampleSources",
    "SCALE_RANGE",
    "WIDTH_RANGE",
    "SPEEDS",
    "AMPLITUDE_MAX_M",
    "CUTOFF_HZ",
    "main",
]

Array = NDArray[np.float64]

SCALE_RANGE = (0.88, 1.12)
WIDTH_RANGE = (0.92, 1.08)
SPEEDS = {"walk": (0.85, 1.05), "fast": (1.2, 1.4)}
AMPLITUDE_MAX_M = {"pelvis": 0.01, "thigh": 0.03, "shank": 0.01, "foot": 0.005}
CUTOFF_HZ = 6.0
#: The frames of subject01's static trial a synthetic static keeps.
STATIC_FRAMES = 60
#: ω's limit, as a multiple of 2π × the stride frequency (the paper's 3).
FREQUENCY_MULTIPLE = 3.0


@dataclass(frozen=True)
class ExampleSources:
    """The repository's files the example is made from (paths relative to the repository's root)."""

    root: Path

    def path(self, rel: str) -> Path:
        return self.root / rel

    os_static: str = "resources/opensim_subject01/subject01_static.trc"
    os_walk: str = "resources/opensim_subject01/subject01_walk1.trc"
    os_grf: str = "resources/opensim_subject01/subject01_walk1_grf.mot"
    os_map: str = "src/bonepose/data/markermaps/opensim_gait2354.yaml"
    os_model: str = "resources/opensim_subject01/subject01_simbody.osim"
    os_setup: str = "resources/opensim_subject01/subject01_Setup_IK.xml"
    os_ik: str = "resources/opensim_subject01/subject01_walk1_ik_reference.mot"
    pig_static: str = "resources/pycgm_vicon/Static_trial.c3d"
    pig_trial: str = "resources/pycgm_vicon/Movement_trial.c3d"
    pig_map: str = "src/bonepose/data/markermaps/plugin_gait.yaml"
    pig_vsk: str = "resources/pycgm_vicon/Test.vsk"


def _conditions(trials: int) -> list[str]:
    """The conditions of a synthetic subject's trials: the first ``ceil(trials / 2)`` walk, the rest fast."""
    walk = (trials + 1) // 2
    return ["walk"] * walk + ["fast"] * (trials - walk)


def _put(path: Path, write: Callable[[Path], object]) -> None:
    """``write(tmp)`` then ``path`` replaced by it only where its bytes differ, so that a rerun leaves the files (and their times) as they were."""
    tmp = path.with_name(path.name + ".new")
    write(tmp)
    if path.is_file() and path.read_bytes() == tmp.read_bytes():
        tmp.unlink()
    else:
        tmp.replace(path)


def _scaled(x: Array, centre: Array, s: float, w: float) -> Array:
    return centre + (x - centre) * np.array([s, s, s * w])


def write_example(
    out: str | Path,
    *,
    subjects: int = 8,
    trials: int = 5,
    seed: int = 20261214,
    real: bool = True,
    root: str | Path = ".",
) -> tuple[Path, Path]:
    """Write the example cohort into ``out``: ``subjects`` synthetic subjects of ``trials`` trials (see the module), and with ``real`` subject01 and the Vicon sample.

    Returns the paths of ``subjects.tsv`` and ``trials.tsv``. The synthetic
    trials go to ``out/data/<subject>/``; the real subjects' rows name
    ``root``'s resources. Every path in the sheets is relative to ``out``,
    so that the outputs name the same paths wherever the repository is.
    """

    if not 0 <= subjects <= 1000 or not 1 <= trials <= 100:
        raise InputError(
            None, "--subjects/--trials", f"expected 0 to 1000 subjects of 1 to 100 trials, got {subjects} and {trials}"
        )
    src = ExampleSources(Path(root).resolve())
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)

    def rel(p: Path) -> str:
        return os.path.relpath(p, out.resolve())

    mmap = load_markermap(src.path(src.os_map))
    static = read_trc(src.path(src.os_static))
    walk = read_trc(src.path(src.os_walk))
    sides = ("right", "left")
    # the synthetic subjects were made on Bell's centres, and stay the same subjects
    base = calibrate(static, mmap, sides, feet="ball", hip=HipCentre("bell"))
    rec = gom.reconstruct(base, walk.select(list(base.marker_labels), what="walking-trial marker"))
    if not rec.valid.all():
        raise InputError(
            walk.source, "markers", "GOM could not pose every frame of the walk the synthetic subjects are made from"
        )
    q = base.coordinates(rec.poses)
    pelvis = [static.labels.index(lab) for lab in base.segments[0].markers]
    centre = np.nanmean(static.positions[:, pelvis], axis=(0, 1)) * np.array([1.0, 0.0, 1.0])
    stride_hz = 1.0 / 1.2  # subject01's stride (about 1.2 s), for the artefact's frequency limit
    subject_rows = [("subject", "static", "marker_map", "feet", "vsk", "model", "osim")]
    trial_rows = [("subject", "trial", "file", "condition", "grf", "reference", "ik_setup")]
    if real:
        subject_rows += [
            (
                "subject01",
                rel(src.path(src.os_static)),
                rel(src.path(src.os_map)),
                "ball",
                "",
                "bonepose",
                rel(src.path(src.os_model)),
            ),
            (
                "vicon",
                rel(src.path(src.pig_static)),
                rel(src.path(src.pig_map)),
                "none",
                rel(src.path(src.pig_vsk)),
                "cgm1",
                "",
            ),
        ]
        trial_rows += [
            (
                "subject01",
                "walk1",
                rel(src.path(src.os_walk)),
                "walk",
                rel(src.path(src.os_grf)),
                rel(src.path(src.os_ik)),
                rel(src.path(src.os_setup)),
            ),
            ("vicon", "stairs1", rel(src.path(src.pig_trial)), "stairs", "", rel(src.path(src.pig_trial)), ""),
        ]
    for k, rng in enumerate(np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(subjects)):
        name = f"synth{k + 1:03d}"
        folder = out / "data" / name
        folder.mkdir(parents=True, exist_ok=True)
        s, w = rng.uniform(*SCALE_RANGE), rng.uniform(*WIDTH_RANGE)
        keep = slice(0, STATIC_FRAMES)  # a second of standing is plenty to calibrate on
        st = MarkerTrial(
            static.labels,
            _scaled(static.positions[keep], centre, s, w),
            static.rate_hz,
            static.time_s[keep],
            source=name,
        )
        _put(folder / "static.trc", partial(write_trc, trial=st))
        model = calibrate(st, mmap, sides, feet="ball", hip=HipCentre("bell"))
        limits = amplitude_limits(model, AMPLITUDE_MAX_M)
        qs = Coordinates(root_position=_scaled(q.root_position, centre, s, w), rotations=q.rotations)
        subject_rows.append((name, rel(folder / "static.trc"), rel(src.path(src.os_map)), "ball", "", "bonepose", ""))
        for j, condition in enumerate(_conditions(trials)):
            v = rng.uniform(*SPEEDS[condition])
            n = max(8, int(round(walk.positions.shape[0] / v)))
            truth = smoothed_cycle(
                model,
                qs,
                walk,
                TruthSettings(
                    cycle_start_s=float(walk.time_s[0]),
                    cycle_end_s=float(walk.time_s[-1]),
                    cutoff_hz=CUTOFF_HZ,
                    frames=n,
                    rate_hz=walk.rate_hz,
                    filter_order=4,
                ),
            )
            art = sinusoid(rng, limits, FREQUENCY_MULTIPLE * 2.0 * np.pi * stride_hz * v)
            markers = truth.markers + art.displacement(truth.time_s)
            trial_name = f"{condition}{j + 1}"
            moving = MarkerTrial(model.marker_labels, markers, walk.rate_hz, truth.time_s, source=name)
            _put(folder / f"{trial_name}.trc", partial(write_trc, trial=moving))
            trial_rows.append((name, trial_name, rel(folder / f"{trial_name}.trc"), condition, "", "", ""))
    out.mkdir(parents=True, exist_ok=True)
    sheets = out / "subjects.tsv", out / "trials.tsv"
    for path, rows in zip(sheets, (subject_rows, trial_rows), strict=True):
        text = "".join("\t".join(r) + "\n" for r in rows)
        _put(path, partial(Path.write_text, data=text, encoding="utf-8"))
    return sheets


def main(argv: list[str] | None = None) -> int:
    """``python -m bonepose.cohort.example OUT [--subjects N] [--trials M] [--no-real]``: write the example cohort."""

    ap = argparse.ArgumentParser(prog="python -m bonepose.cohort.example", description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="the folder to write the trials and the sheets into")
    ap.add_argument("--subjects", type=int, default=8, help="synthetic subjects (default 8)")
    ap.add_argument("--trials", type=int, default=5, help="trials per synthetic subject (default 5: 3 walk, 2 fast)")
    ap.add_argument("--no-real", action="store_true", help="leave out subject01 and the Vicon sample")
    ap.add_argument("--seed", type=int, default=20261214)
    ap.add_argument(
        "--root", type=Path, default=Path("."), help="the repository's root, where resources/ is (default .)"
    )
    a = ap.parse_args(argv)
    try:
        sheets = write_example(
            a.out, subjects=a.subjects, trials=a.trials, seed=a.seed, real=not a.no_real, root=a.root
        )
    except InputError as e:
        print(f"bonepose: error: {e}", file=sys.stderr)
        return 1
    print(f"wrote {sheets[0]} and {sheets[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
