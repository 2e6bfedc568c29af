"""Rerun recordings of a trial: every frame of the truth and of every method.

One ``.rrd`` per trial, written column by column (``send_columns``), with
two timelines, ``frame`` (sequence) and ``time`` (duration), no
``log_time``, and a default blueprint. Entity paths (see :class:`Paths`):

=====================================  ==========================================
``/world``                             3D scene, right-handed, Y up, m
``/world/markers/true|measured``       true and measured (with artefact) markers
``/world/{src}/markers``               a method's model-determined markers
``/world/{src}/segments/{segment}``    segment pose (Transform3D + axes)
``/world/{src}/skeleton``              line mid-ASIS → HJC → KJC → AJC per leg
``/world/{src}/joint_centres``         HJC, KJC, AJC points
``/world/{src}/dislocation``           DM/SOM: proximal → distal joint-centre lines
``/angles/{joint}/{component}/{src}``  Grood & Suntay angles, deg
``/errors/angle/{joint}/{component}/{method}``  estimated − true, deg
``/errors/dislocation/{joint}/{method}``        cm
``/gom/cost``, ``/gom/iterations``     GOM's per-frame objective and iterations
``/residuals/{method}/{marker}``       real data only: marker residual, mm
=====================================  ==========================================

``{src}`` is ``truth`` or a method name; ``{joint}`` is e.g. ``hip_r``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from bonepose._shared.atomic import atomic_path
from bonepose.angles import COMPONENTS, joint_angles
from bonepose.exceptions import InputError
from bonepose.experiment.metrics import dislocation, joint_centres
from bonepose.methods.quality import residuals
from bonepose.methods.registry import OTHER_RGB, REGISTRY
from bonepose.model import Model, Poses
from bonepose.so3 import rotate

__all__ = [
    "MethodResult",
    "record_trial",
    "read_recording",
    "Paths",
    "COLOURS",
    "DISLOCATION_COLOUR",
    "save_gallery_blueprint",
    "APP_ID",
]

APP_ID = "bonepose"

#: RGB colour of each source, shared by markers, skeletons and series.
COLOURS: dict[str, tuple[int, int, int]] = {"truth": (20, 20, 20), "measured": (150, 150, 150)} | {
    n: s.rgb for n, s in REGISTRY.items() if s.rgb != OTHER_RGB
}
#: Dislocation lines are magenta, whatever the method, so they stand out.
DISLOCATION_COLOUR = (230, 0, 230)
#: The clinical angles' colours, as gait labs draw them: left red, right green.
SIDE_RGB = {"left": (214, 39, 40), "right": (44, 160, 44)}


class Paths:
    """Entity paths, in one place for the writer, the blueprint and the tests."""

    WORLD = "/world"
    TRUE_MARKERS = "/world/markers/true"
    MEASURED_MARKERS = "/world/markers/measured"
    GOM_COST = "/gom/cost"
    GOM_ITERATIONS = "/gom/iterations"

    @staticmethod
    def markers(src: str) -> str:
        return f"/world/{src}/markers"

    @staticmethod
    def segment(src: str, segment: str) -> str:
        return f"/world/{src}/segments/{segment}"

    @staticmethod
    def skeleton(src: str) -> str:
        return f"/world/{src}/skeleton"

    @staticmethod
    def joint_centres(src: str) -> str:
        return f"/world/{src}/joint_centres"

    @staticmethod
    def dislocation_lines(src: str) -> str:
        return f"/world/{src}/dislocation"

    @staticmethod
    def angle(joint: str, component: str, src: str) -> str:
        return f"/angles/{joint}/{component}/{src}"

    @staticmethod
    def angle_error(joint: str, component: str, method: str) -> str:
        return f"/errors/angle/{joint}/{component}/{method}"

    @staticmethod
    def dislocation(joint: str, method: str) -> str:
        return f"/errors/dislocation/{joint}/{method}"

    @staticmethod
    def residual(method: str, marker: str) -> str:
        return f"/residuals/{method}/{marker}"

    @staticmethod
    def clinical(joint: str, side: str, component: str) -> str:
        return f"/clinical/{joint}_{side}/{component}"


@dataclass
class MethodResult:
    """What the recording needs of one method: poses and per-frame flags."""

    poses: Poses
    flags: dict[str, NDArray]


def _mat3x3_arrow(R: NDArray) -> Any:
    """(N, 3, 3) rotations as rerun's Mat3x3 Arrow array (column-major float32), built in one numpy step.

    The same array rerun builds from the matrices one by one in Python, which for
    a long trial took most of the recording's time.
    """
    import pyarrow as pa  # pyarrow on first use: after the side jobs fork
    import rerun as rr  # rerun on first use: a second's import, for the recording only

    flat = np.ascontiguousarray(np.transpose(R, (0, 2, 1)).reshape(-1), dtype=np.float32)
    return cast(Any, pa.FixedSizeListArray).from_arrays(flat, type=rr.components.TransformMat3x3Batch._ARROW_DATATYPE)


def _colour(src: str) -> tuple[int, int, int]:
    return COLOURS.get(src, OTHER_RGB)


def _legs(model: Model) -> list[list[int]]:
    """Chains of segment indices from the root to each leaf."""
    par = model.parent_index()
    leaves = [i for i in range(model.n_segments) if i not in par]
    chains = []
    for leaf in leaves:
        chain = [leaf]
        while par[chain[-1]] >= 0:
            chain.append(par[chain[-1]])
        chains.append(chain[::-1])
    return chains


def _skeleton(model: Model, poses: Poses) -> NDArray:
    """(N, legs, L, 3) polylines: root origin, then each segment's origin, then the leaf's end point."""
    ends = {seg: name for name, (seg, _xyz) in model.points.items()}
    strips = []
    for chain in _legs(model):
        pts = [poses.p[:, i] for i in chain]
        leaf = model.names[chain[-1]]
        if leaf in ends:
            pts.append(model.point(poses, ends[leaf]))
        strips.append(np.stack(pts, axis=1))
    n_max = max(s.shape[1] for s in strips)
    strips = [np.concatenate([s, np.repeat(s[:, -1:], n_max - s.shape[1], axis=1)], axis=1) for s in strips]
    return np.stack(strips, axis=1)


def _dislocation_lines(model: Model, poses: Poses) -> NDArray:
    """(N, joints, 2, 3): each joint centre as carried by the proximal segment, then the distal."""
    lines = []
    for _name, ip, ic in model.joints():
        prox = (
            rotate(poses.R[:, ip], model.segments[ic].joint_centre) + poses.p[:, ip]
        )  # as Model.forward places the child
        lines.append(np.stack([prox, poses.p[:, ic]], axis=1))
    return np.stack(lines, axis=1)


def _blueprint(model: Model, simulated: bool, clinical: bool = False) -> Any:
    import rerun.blueprint as rrb  # rerun on first use: a second's import, for the recording only

    joints = [name for name, _ip, _ic in model.joints()]
    angle_views = [rrb.TimeSeriesView(origin=f"/angles/{j}", name=f"{j} angles (deg)") for j in joints]
    if clinical:  # a lab trial: the gait lab's angles, pelvis to foot, above the joints' own
        angle_views = [rrb.TimeSeriesView(origin="/clinical", name="clinical angles (deg)"), *angle_views]
    if simulated:
        error_views = [
            rrb.TimeSeriesView(origin="/errors/angle", name="angle errors (deg)"),
            rrb.TimeSeriesView(origin="/errors/dislocation", name="dislocation (cm)"),
        ]
    else:
        error_views = [
            rrb.TimeSeriesView(origin="/residuals", name="marker residuals (mm)"),
            rrb.TimeSeriesView(origin="/errors/dislocation", name="dislocation (cm)"),
        ]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                origin=Paths.WORLD, name="3D: truth and methods" if simulated else "3D: markers and methods"
            ),
            rrb.Vertical(
                *angle_views, rrb.Tabs(*error_views, rrb.TimeSeriesView(origin="/gom", name="GOM cost and iterations"))
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="frame", state="expanded"),
        collapse_panels=False,
    )


def save_gallery_blueprint(path: str | Path, look_target: NDArray, methods: tuple[str, ...] = ("gom", "dm")) -> None:
    """A blueprint (``.rbl``) showing only the truth and ``methods`` in 3D, with their dislocations.

    Open it beside a recording (``rerun trial01.rrd gallery.rbl``) to get the
    README gallery's view: GOM against DM, DM's joint dislocations drawn. The
    camera looks at ``look_target`` (3,) m from the front right, fixed, so
    that two captures frame the scene alike.
    """
    import rerun.blueprint as rrb  # rerun on first use: a second's import, for the recording only

    target = np.asarray(look_target, dtype=float) - np.array([0.0, 0.2, 0.0])  # about the knee
    eye = rrb.EyeControls3D(
        position=(target + np.array([0.6, 0.0, 1.3])).tolist(), look_target=target.tolist(), eye_up=[0.0, 1.0, 0.0]
    )

    contents = ["+ /world/markers/measured/**", "+ /world/truth/skeleton/**", "+ /world/truth/joint_centres/**"]
    for m in methods:
        contents += [
            f"+ /world/{m}/skeleton/**",
            f"+ /world/{m}/joint_centres/**",
            f"+ /world/{m}/dislocation/**",
            f"+ /world/{m}/segments/**",
        ]
    bp = rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                origin=Paths.WORLD,
                contents=contents,
                name=f"3D: truth, {', '.join(REGISTRY[m].label if m in REGISTRY else m.upper() for m in methods)}",
                eye_controls=eye,
            ),
            rrb.Vertical(
                # fixed ranges, so a capture does not depend on how much data had streamed in
                rrb.TimeSeriesView(
                    origin="/angles/hip_r/adduction",
                    name="hip adduction (deg)",
                    contents=["+ $origin/truth/**"] + [f"+ $origin/{m}/**" for m in methods],
                    axis_y=rrb.ScalarAxis(range=(-15.0, 25.0), zoom_lock=True),
                ),
                rrb.TimeSeriesView(
                    origin="/errors/dislocation",
                    name="dislocation (cm)",
                    axis_y=rrb.ScalarAxis(range=(0.0, 12.0), zoom_lock=True),
                ),
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="frame", state="collapsed"),
        rrb.TopPanel(state="hidden"),
        collapse_panels=True,
    )
    bp.save(APP_ID, str(path))


def record_trial(
    path: str | Path,
    *,
    recording_id: str,
    model: Model,
    time_s: NDArray,
    measured_markers: NDArray,
    methods: dict[str, MethodResult],
    truth: Poses | None = None,
    true_markers: NDArray | None = None,
    clinical_deg: dict[tuple[str, str], NDArray] | None = None,
) -> None:
    """Write one trial's recording to ``path`` (atomically).

    Parameters
    ----------
    time_s : (N,) array, s
    measured_markers : (N, M, 3) array, m
        In ``model.marker_labels`` order; NaN where missing.
    methods : dict
        Method name -> :class:`MethodResult`, in the order to show them.
    truth : Poses, optional
        The true poses of a simulated trial; with it come ``true_markers``
        and the error series. Without it (real data), each marker's residual
        ``|P' − P|`` in mm is logged under ``/residuals/{method}/{marker}``.
    clinical_deg : dict, optional
        A lab trial's clinical angles ({(joint, side): (N, 3) degrees},
        :mod:`bonepose.gait.kinematics`), logged in degrees under
        ``/clinical/{joint}_{side}/{sagittal|frontal|transverse}``, with a
        view of their own.
    """
    import rerun as rr  # rerun on first use: a second's import, for the recording only

    n = time_s.shape[0]
    labels = list(model.marker_labels)

    sources = (["truth"] if truth is not None else []) + list(methods)
    all_poses = {**({"truth": truth} if truth is not None else {}), **{k: v.poses for k, v in methods.items()}}
    index = [
        rr.TimeColumn("frame", sequence=np.arange(n)),
        rr.TimeColumn("time", duration=np.asarray(time_s, dtype=float)),
    ]

    with atomic_path(path) as tmp:
        # no wall-clock anywhere: no log_time timeline, no start-time property
        # no time-based flushing: the chunks then depend on the data alone, not on how
        # busy the machine is, so two recordings of the same data compare equal chunk by chunk
        rec = rr.RecordingStream(
            APP_ID, recording_id=recording_id, send_properties=False, batcher_config=rr.ChunkBatcherConfig.NEVER()
        )
        rec.set_log_time_enabled(False)
        rec.save(
            tmp, default_blueprint=_blueprint(model, simulated=truth is not None, clinical=clinical_deg is not None)
        )
        rec.send_recording_name(recording_id)

        def points(
            entity: str,
            xyz: NDArray,
            colour: tuple[int, int, int],
            radius: float,
            point_labels: list[str] | None = None,
        ) -> None:
            rec.log(
                entity,
                rr.Points3D.from_fields(colors=[colour], radii=[radius], labels=point_labels, show_labels=False),
                static=True,
            )
            k = xyz.shape[1]
            rec.send_columns(
                entity, indexes=index, columns=rr.Points3D.columns(positions=xyz.reshape(n * k, 3)).partition([k] * n)
            )

        def strips(entity: str, lines: NDArray, colour: tuple[int, int, int], radius: float) -> None:
            rec.log(entity, rr.LineStrips3D.from_fields(colors=[colour], radii=[radius]), static=True)
            k = lines.shape[1]
            # one (strips, points, 3) array: rerun's numpy path, the same Arrow data as a list of strips
            rec.send_columns(
                entity,
                indexes=index,
                columns=rr.LineStrips3D.columns(
                    strips=np.ascontiguousarray(lines.reshape(n * k, *lines.shape[2:]))
                ).partition([k] * n),
            )

        def series(entity: str, values: NDArray, colour: tuple[int, int, int], name: str) -> None:
            rec.log(
                entity,
                rr.SeriesLines(colors=[colour], names=[name], widths=[2.0 if name == "truth" else 1.2]),
                static=True,
            )
            rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))

        rec.log(Paths.WORLD, rr.ViewCoordinates.RIGHT_HAND_Y_UP, static=True)
        if truth is not None and true_markers is not None:
            points(Paths.TRUE_MARKERS, true_markers, _colour("truth"), 0.008, labels)
        points(Paths.MEASURED_MARKERS, measured_markers, _colour("measured"), 0.010, labels)

        true_angles = joint_angles(model, truth) if truth is not None else {}
        for src in sources:
            poses, colour = all_poses[src], _colour(src)
            if src != "truth":
                points(Paths.markers(src), model.markers(poses), colour, 0.006, labels)
            for i, seg in enumerate(model.names):
                e = Paths.segment(src, seg)
                rec.log(e, rr.TransformAxes3D(0.08), static=True)
                rec.send_columns(
                    e,
                    indexes=index,
                    columns=rr.Transform3D.columns(translation=poses.p[:, i], mat3x3=_mat3x3_arrow(poses.R[:, i])),
                )
            strips(Paths.skeleton(src), _skeleton(model, poses), colour, 0.006 if src == "truth" else 0.004)
            centres = joint_centres(model, poses)
            points(Paths.joint_centres(src), np.stack(list(centres.values()), axis=1), colour, 0.012, list(centres))
            if src in REGISTRY and not REGISTRY[src].linked:
                strips(Paths.dislocation_lines(src), _dislocation_lines(model, poses), DISLOCATION_COLOUR, 0.007)
            angles = true_angles if src == "truth" else joint_angles(model, poses)
            for joint, a in angles.items():
                deg = np.degrees(a)
                for k, comp in enumerate(COMPONENTS):
                    series(Paths.angle(joint, comp, src), deg[:, k], colour, src)
                    if src != "truth" and truth is not None:
                        series(
                            Paths.angle_error(joint, comp, src),
                            deg[:, k] - np.degrees(true_angles[joint][:, k]),
                            colour,
                            src,
                        )
            if truth is None:
                resid = 1000.0 * residuals(model, poses, measured_markers)
                for k, lab in enumerate(labels):
                    series(Paths.residual(src, lab), resid[:, k], colour, lab)
            if src != "truth":
                for joint, d in dislocation(model, poses).items():
                    series(Paths.dislocation(joint, src), 100.0 * d, colour, src)
        for (joint, side), deg in (clinical_deg or {}).items():
            for k, comp in enumerate(("sagittal", "frontal", "transverse")):
                if np.isfinite(deg[:, k]).any():
                    series(Paths.clinical(joint, side, comp), deg[:, k], SIDE_RGB[side], f"{side} {comp}")
        if "gom" in methods:
            f = methods["gom"].flags
            series(Paths.GOM_COST, f["cost"], _colour("gom"), "cost")
            series(Paths.GOM_ITERATIONS, f["iterations"], OTHER_RGB, "iterations")
        rec.flush()
        rec.disconnect()


def read_recording(path: str | Path) -> dict[str, dict[str, tuple[NDArray, list]]]:
    """Read a recording back: ``{entity: {component: (frames, values)}}``.

    ``frames`` is the ``frame`` timeline (empty for static data) and
    ``values`` the component's cells in row order. A truncated or corrupt
    file raises :class:`~bonepose.exceptions.InputError`, never returns partial
    content. Meant for tests and quick checks; the viewer is the way to look.
    """
    import rerun as rr  # rerun on first use: a second's import, for the recording only

    out: dict[str, dict[str, tuple[NDArray, list]]] = {}
    try:
        chunks = list(rr.chunk.RrdReader(str(path)).stream())
    except (RuntimeError, OSError, ValueError) as e:
        raise InputError(path, None, f"not a complete Rerun recording ({e})") from None
    for chunk in chunks:
        rb = chunk.to_record_batch()
        names = rb.schema.names
        frames = np.asarray(rb.column("frame").to_pylist()) if "frame" in names else np.array([], dtype=np.int64)
        for name in names:
            if name.startswith("rerun.") or name in ("frame", "time"):
                continue
            comp = out.setdefault(chunk.entity_path, {})
            prev_f, prev_v = comp.get(name, (np.array([], dtype=np.int64), []))
            comp[name] = (np.concatenate([prev_f, frames]).astype(np.int64), prev_v + rb.column(name).to_pylist())
    return out
