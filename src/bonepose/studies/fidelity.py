"""Which reading of the paper's simulation reproduces its dislocations: a grid of readings, each measured.

Lu & O'Connor (1999) report DM's and SOM's joint dislocations, hip and knee,
3.88 / 3.24 cm and 1.33 / 0.69 cm, over 20 simulated trials. Their text
leaves several things open; each is a factor of the grid (:class:`Reading`):

``draw``
    "the values of A, ω and ϕ for each marker were taken randomly": drawn per
    marker *coordinate* (three independent sinusoids, the reproduction's
    default), per *marker* (one A, ω, ϕ for its x, y and z alike, a
    displacement along the lab's diagonal), or per marker along a random
    *direction* (one sinusoid along a unit vector drawn uniformly on the
    sphere).
``amplitude``
    the "amplitude limit" as the *peak* of A sin(·) (A ~ U(0, limit), the
    default) or as its *peak_to_peak* (A ~ U(0, limit / 2)).
``omega``
    "frequencies up to three times" the gait frequency f: ω ~ U(0, 3 · 2π f)
    when ω is *angular* (the default: the sinusoid's frequency is at most 3 f),
    or ω ~ U(0, 3 f) in rad/s when the limit is read as an *ordinary*
    frequency put into ω unchanged (a 2π times slower artefact).
``markers``
    4, 8 or 12 markers on each leg segment (the pelvis keeps its 3). The
    reproduction's four are subject01's three cluster markers and the lateral
    epicondyle or malleolus. Added markers are placed on the segment's surface
    (:func:`augmented`): on a cylinder about the line from the proximal to the
    distal joint centre, of the radius of the segment's own cluster markers'
    mean distance from it, from anterior through lateral to 150° (posterolateral,
    where a lab puts markers; not medial, where the legs meet), at 25–75% of
    the segment's length, in an even helix.
``spread``
    each leg segment's cluster scaled about its centroid (0.5, 1 or 2), the
    markers closer together or further apart.
``dislocation``
    a trial's dislocation as the *mean* over time of the distance between the
    two estimates of the joint centre (the default), or its *rms*. The
    ensemble value is the mean over the trials, as in the paper.

DM's frame depends on which three markers define it ("two vectors, pointing
from one of the three markers to the other two"): :func:`dm_triplets`
enumerates every ordered choice (origin, the X marker, the plane's marker) on
every segment and reports the distribution, without choosing one.

Every reading runs the same trials (one generator per trial from
``SeedSequence(seed).spawn``), on the reproduction's model and true motion:
the first 20 are the paper's sample, and all of them (≥ 200) give the
expected value and its standard error.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from bonepose.experiment.artefacts import amplitude_limits
from bonepose.experiment.metrics import dislocation
from bonepose.methods import reconstruct_trials
from bonepose.methods.dm import technical_frame
from bonepose.methods.gom import GomOptions, som_fits
from bonepose.model import Model, Poses
from bonepose.so3 import cross

Array = NDArray[np.float64]

__all__ = [
    "Reading",
    "DRAWS",
    "AMPLITUDES",
    "OMEGAS",
    "DISLOCATIONS",
    "PAPER_CM",
    "augmented",
    "artefact",
    "grid",
    "score_reading",
    "dm_triplets",
    "fidelity_table",
    "closest",
]

DRAWS = ("coordinate", "marker", "direction")
AMPLITUDES = ("peak", "peak_to_peak")
OMEGAS = ("angular", "ordinary")
DISLOCATIONS = ("mean", "rms")
#: The paper's dislocations (cm), Results and Fig. 3a.
PAPER_CM = {("dm", "hip"): 3.88, ("dm", "knee"): 3.24, ("som", "hip"): 1.33, ("som", "knee"): 0.69}
#: Where added markers go: from anterior (0°) through lateral to this angle, and between these fractions of the segment's length.
SURFACE_ARC_DEG = 150.0
SURFACE_SPAN = (0.25, 0.75)
_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


@dataclass(frozen=True)
class Reading:
    """One reading of the paper's simulation (see the module); the defaults are the reproduction's."""

    draw: str = "coordinate"
    amplitude: str = "peak"
    omega: str = "angular"
    markers: int = 4
    spread: float = 1.0

    def __post_init__(self) -> None:
        for name, value, allowed in (
            ("draw", self.draw, DRAWS),
            ("amplitude", self.amplitude, AMPLITUDES),
            ("omega", self.omega, OMEGAS),
        ):
            if value not in allowed:
                raise ValueError(f"fidelity: {name} {value!r}; expected one of {', '.join(allowed)}")
        if self.markers < 3 or self.spread <= 0:
            raise ValueError(
                f"fidelity: expected at least 3 markers and a positive spread, got {self.markers} and {self.spread}"
            )

    @property
    def name(self) -> str:
        return f"{self.draw}/{self.amplitude}/{self.omega}/m{self.markers}/s{self.spread:g}"


def _distal(model: Model, i: int) -> Array:
    """The distal joint centre of segment ``i`` in its own frame: its child's joint centre, or the ankle point of a shank."""
    seg = model.segments[i]
    for s in model.segments:
        if s.parent == seg.name:
            return np.asarray(s.joint_centre, dtype=float)
    sfx = seg.name[-2:]
    return np.asarray(model.points[f"AJC{sfx}"][1], dtype=float)


def augmented(model: Model, markers: int, spread: float = 1.0) -> Model:
    """``model`` with ``markers`` markers on each thigh and shank (see the module) and their clusters scaled by ``spread`` about their centroids."""
    segs = []
    for i, seg in enumerate(model.segments):
        if seg.kind not in ("thigh", "shank"):
            segs.append(seg)
            continue
        local = np.asarray(seg.marker_local, dtype=float)
        names = list(seg.markers)
        extra = markers - len(names)
        if extra < 0:
            local, names = local[:markers], names[:markers]
        elif extra > 0:
            d = _distal(model, i)
            length = float(np.linalg.norm(d))
            u = d / length
            radial = local - np.outer(local @ u, u)
            radius = float(np.mean(np.linalg.norm(radial, axis=1)))
            ant = np.array([1.0, 0.0, 0.0]) - u[0] * u
            ant /= np.linalg.norm(ant)
            lat = cross(u, ant) if seg.side == "left" else cross(ant, u)
            if lat[2] * (1.0 if seg.side != "left" else -1.0) < 0:
                lat = -lat
            k = np.arange(extra)
            theta = np.radians(SURFACE_ARC_DEG) * (k + 0.5) / extra
            t = SURFACE_SPAN[0] + (SURFACE_SPAN[1] - SURFACE_SPAN[0]) * ((k * _GOLDEN + 0.5) % 1.0)
            new = np.outer(t * length, u) + radius * (np.outer(np.cos(theta), ant) + np.outer(np.sin(theta), lat))
            local = np.vstack([local, new])
            names += [f"{seg.name}.surface{j + 1}" for j in range(extra)]
        centroid = local.mean(axis=0)
        segs.append(replace(seg, markers=tuple(names), marker_local=centroid + spread * (local - centroid)))
    return Model(segments=tuple(segs), points=dict(model.points), meta=dict(model.meta))


def artefact(
    rng: np.random.Generator, limits_m: Array, omega_max_rad_s: float, reading: Reading, time_s: Array
) -> Array:
    """One trial's displacements (N, M, 3) m under ``reading``, for markers with amplitude limits (M,) m and ω's limit (rad/s, the angular reading's)."""
    lim = np.asarray(limits_m, dtype=float) * (0.5 if reading.amplitude == "peak_to_peak" else 1.0)
    w_max = omega_max_rad_s if reading.omega == "angular" else omega_max_rad_s / (2.0 * np.pi)
    m = int(lim.shape[0])
    t = np.asarray(time_s, dtype=float)[:, None, None]
    if reading.draw == "coordinate":
        A = rng.uniform(0.0, 1.0, size=(m, 3)) * lim[:, None]
        w = rng.uniform(0.0, w_max, size=(m, 3))
        phi = rng.uniform(0.0, 2.0 * np.pi, size=(m, 3))
        return A * np.sin(w * t + phi)
    A = rng.uniform(0.0, 1.0, size=m) * lim
    w = rng.uniform(0.0, w_max, size=m)
    phi = rng.uniform(0.0, 2.0 * np.pi, size=m)
    s = (A * np.sin(w * t[:, :, 0] + phi))[:, :, None]  # (N, M, 1)
    if reading.draw == "marker":
        return np.broadcast_to(s, (t.shape[0], m, 3)).copy()
    d = rng.normal(size=(m, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return s * d


def grid(markers: tuple[int, ...] = (4, 8, 12), spreads: tuple[float, ...] = (0.5, 1.0, 2.0)) -> list[Reading]:
    """Every combination of the factors (see the module), the default first."""
    out = [
        Reading(draw=d, amplitude=a, omega=o, markers=m, spread=s)
        for d, a, o, m, s in itertools.product(DRAWS, AMPLITUDES, OMEGAS, markers, spreads)
    ]
    return sorted(out, key=lambda r: r != Reading())


def _measured(
    model: Model,
    true_poses: Poses,
    time_s: Array,
    gait_frequency_hz: float,
    limits_m: dict[str, float],
    reading: Reading,
    rngs: list[np.random.Generator],
    frequency_multiple: float,
) -> tuple[Model, Array]:
    """``reading``'s model and its trials' measured markers (T, N, M, 3) m: the true markers plus one artefact draw per generator."""
    aug = augmented(model, reading.markers, reading.spread)
    true_markers = aug.markers(true_poses)
    lim = amplitude_limits(aug, limits_m)
    omega_max = frequency_multiple * 2.0 * np.pi * gait_frequency_hz
    return aug, np.stack([true_markers + artefact(rng, lim, omega_max, reading, time_s) for rng in rngs])


def score_reading(
    model: Model,
    true_poses: Poses,
    time_s: Array,
    gait_frequency_hz: float,
    limits_m: dict[str, float],
    reading: Reading,
    rngs: list[np.random.Generator],
    frequency_multiple: float = 3.0,
) -> dict[tuple[str, str], Array]:
    """DM's and SOM's dislocations under ``reading`` on one trial per generator: {(method, joint): (trials, 2) m}, the mean and RMS over time (right leg)."""

    aug, measured = _measured(model, true_poses, time_s, gait_frequency_hz, limits_m, reading, rngs, frequency_multiple)
    n = time_s.shape[0]
    # every trial's frames in one batch: DM and SOM pose each frame on its own, so this is the trials one by one, at once
    frames = measured.reshape(-1, *measured.shape[2:])
    out: dict[tuple[str, str], Array] = {}
    (dm,) = reconstruct_trials("dm", aug, [frames])
    # SOM by its compiled QCP fit, as GOM's start computes it (the SVD's poses to 1e-15 m, twenty times as fast)
    som, _ = som_fits(aug, frames, GomOptions())
    for method, poses in (("dm", dm.poses), ("som", som)):
        for name, d in dislocation(aug, poses).items():
            kind = name.split("_")[0]
            if name.endswith("_r") and kind in ("hip", "knee"):
                d = d.reshape(len(rngs), n)
                out[(method, kind)] = np.stack([d.mean(axis=1), np.sqrt(np.mean(d**2, axis=1))], axis=1)
    return out


def dm_triplets(
    model: Model,
    true_poses: Poses,
    time_s: Array,
    gait_frequency_hz: float,
    limits_m: dict[str, float],
    reading: Reading,
    rngs: list[np.random.Generator],
    frequency_multiple: float = 3.0,
) -> dict[str, list]:
    """DM's ensemble dislocations (cm, the mean over time and trials) for every ordered marker triplet of each segment under ``reading``.

    Columns: joint (hip, knee), proximal_triplet, distal_triplet (the markers'
    labels, origin first, then the X marker, then the plane's), and
    dislocation_cm. The hip pairs each pelvis triplet with each thigh triplet,
    the knee each thigh triplet with each shank triplet (right leg).
    """

    aug, measured = _measured(model, true_poses, time_s, gait_frequency_hz, limits_m, reading, rngs, frequency_multiple)
    seg_of = aug.marker_segment
    names = aug.names
    frames: dict[str, list[tuple[tuple[str, ...], Array, Array]]] = {}
    for i, seg in enumerate(aug.segments):
        if seg.side == "left":
            continue
        idx = np.flatnonzero(seg_of == i)
        y = measured[:, :, idx]
        opts = []
        for a, b, c in itertools.permutations(range(len(idx)), 3):
            Rl, ol = technical_frame(*seg.marker_local[[a, b, c]])
            Rw, ow = technical_frame(y[:, :, a], y[:, :, b], y[:, :, c])
            R = Rw @ Rl.T
            p = ow - np.einsum("tnij,j->tni", R, ol)
            opts.append((tuple(seg.markers[k] for k in (a, b, c)), R, p))
        frames[seg.name] = opts
    out: dict[str, list] = {"joint": [], "proximal_triplet": [], "distal_triplet": [], "dislocation_cm": []}
    for joint, parent, child in (("hip", "pelvis", "thigh_r"), ("knee", "thigh_r", "shank_r")):
        centre = aug.segments[names.index(child)].joint_centre
        for (tp, Rp, pp), (tc, _, pc) in itertools.product(frames[parent], frames[child]):
            d = np.linalg.norm(np.einsum("tnij,j->tni", Rp, centre) + pp - pc, axis=-1)
            out["joint"].append(joint)
            out["proximal_triplet"].append(" ".join(tp))
            out["distal_triplet"].append(" ".join(tc))
            out["dislocation_cm"].append(100.0 * float(d.mean()))
    return out


def fidelity_table(results: list[tuple[Reading, dict[tuple[str, str], Array]]], sample: int = 20) -> dict[str, list]:
    """The fidelity table: a row per reading and dislocation definition.

    Columns: reading, draw, amplitude, omega, markers, spread, dislocation,
    trials; per method and joint (``dm_hip`` ...) the first ``sample`` trials'
    mean (``_cm``, the paper's sample), every trial's (``_expected_cm``) and
    its standard error (``_se_cm``), and the expected value's relative
    difference from the paper's (``_vs_paper``); and ``max_abs_vs_paper``, the
    largest of the four.
    """
    cols = ["reading", "draw", "amplitude", "omega", "markers", "spread", "dislocation", "trials"]
    keys = list(PAPER_CM)
    out: dict[str, list] = {c: [] for c in cols}
    for m, j in keys:
        for suffix in ("cm", "expected_cm", "se_cm", "vs_paper"):
            out[f"{m}_{j}_{suffix}"] = []
    out["max_abs_vs_paper"] = []
    for reading, values in results:
        for k, definition in enumerate(DISLOCATIONS):
            row = [
                reading.name,
                reading.draw,
                reading.amplitude,
                reading.omega,
                reading.markers,
                reading.spread,
                definition,
                int(next(iter(values.values())).shape[0]),
            ]
            for c, v in zip(cols, row, strict=True):
                out[c].append(v)
            worst = 0.0
            for m, j in keys:
                v = 100.0 * values[(m, j)][:, k]
                expected = float(v.mean())
                rel = expected / PAPER_CM[(m, j)] - 1.0
                worst = max(worst, abs(rel))
                out[f"{m}_{j}_cm"].append(float(v[:sample].mean()))
                out[f"{m}_{j}_expected_cm"].append(expected)
                out[f"{m}_{j}_se_cm"].append(float(v.std(ddof=1) / np.sqrt(v.size)))
                out[f"{m}_{j}_vs_paper"].append(rel)
            out["max_abs_vs_paper"].append(worst)
    return out


def closest(table: dict[str, list]) -> int:
    """The row of ``table`` whose expected dislocations are closest to the paper's: the smallest largest relative difference."""
    return int(np.argmin(table["max_abs_vs_paper"]))
