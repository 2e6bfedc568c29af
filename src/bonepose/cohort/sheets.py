"""A cohort's sample sheets, in the Snakemake workflow catalog's convention: ``subjects.tsv`` and ``trials.tsv``, tab-separated, one
header row, one row per subject or trial.

``subjects.tsv`` (:data:`SUBJECT_COLUMNS`; the first three required):

============  ===========================================================================
subject       an identifier: letters, digits, ``_``, ``-``, ``.``; unique
static        the static trial (.trc or .c3d)
marker_map    the marker map (YAML)
functional    a functional trial for SCoRE/SARA (optional)
vsk           the subject's Plug-in Gait ``.vsk`` (optional)
hip_centre    ``harrington`` (the default), ``bell``, ``hara`` or ``functional``
side          ``both`` (the default), ``right`` or ``left``
feet          ``none`` (the default), ``ball`` or ``hinge``
model         ``bonepose`` (the default) or ``cgm1``: the trials are also computed with
              Plug-in Gait's CGM1 frame by frame (``--model cgm1 --method pig``; the
              measurements from ``vsk``, else the static C3D's ``PROCESSING`` group)
foot_flat     ``no`` (the default) or ``yes``: Plug-in Gait's foot flat (``cgm1`` only)
osim          the subject's own scaled OpenSim model (``.osim``, optional): the trials are
              also solved by OpenSim's IK on it (``bonepose reconstruct --osim``)
============  ===========================================================================

``trials.tsv`` (:data:`TRIAL_COLUMNS`; the first four required):

============  ===========================================================================
subject       a subject of ``subjects.tsv``
trial         an identifier, unique within the subject
file          the movement trial (.trc or .c3d)
condition     what the trial is of (``walk``, ``fast`` ...), by which cycles are averaged
grf           an OpenSim GRF ``.mot`` for its force plates (optional)
reference     a C3D holding Nexus's Plug-in Gait outputs of this trial (optional; often
              the trial's own file): the CGM1 angles are compared with them
              (:mod:`bonepose.cgm1.conform`); its subject's model must be ``cgm1``. Or an
              OpenSim ``.mot`` of the trial's coordinates (OpenSim's own IK, say), compared
              with bonepose's IK on the subject's ``osim`` (:mod:`bonepose.osim.conform`)
ik_setup      an OpenSim IK setup (``.xml``) for the trial on its subject's ``osim``
              (optional: the marker weights, coordinate tasks and time range)
============  ===========================================================================

Relative paths are relative to the sheet's folder. An empty cell is a
value not given. Every problem stops the load before any work, as one
:class:`~bonepose.exceptions.InputError` naming the sheet, the row (its line
in the file) and the column: a missing or unknown column, a file that is
not there, a duplicate identifier, a trial whose subject has no row (so no
static), a value outside its choices.
"""

from __future__ import annotations

import csv
import logging
import re
from dataclasses import dataclass
from pathlib import Path

from bonepose.exceptions import InputError

__all__ = ["Subject", "Trial", "SUBJECT_COLUMNS", "TRIAL_COLUMNS", "load_sheets"]

SUBJECT_COLUMNS = (
    "subject",
    "static",
    "marker_map",
    "functional",
    "vsk",
    "hip_centre",
    "side",
    "feet",
    "model",
    "foot_flat",
    "osim",
)
TRIAL_COLUMNS = ("subject", "trial", "file", "condition", "grf", "reference", "ik_setup")
_REQUIRED = {"subjects": SUBJECT_COLUMNS[:3], "trials": TRIAL_COLUMNS[:4]}
_CHOICES = {
    "hip_centre": ("harrington", "bell", "hara", "functional"),
    "side": ("both", "right", "left"),
    "feet": ("none", "ball", "hinge"),
    "model": ("bonepose", "cgm1"),
    "foot_flat": ("no", "yes"),
}
_DEFAULTS = {"hip_centre": "harrington", "side": "both", "feet": "none", "model": "bonepose", "foot_flat": "no"}
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
#: Names the cohort's own outputs take: a subject may not be named as the results folder's tables, figures or logs, nor a
#: trial as a file of its subject's folder (``kinematics.csv``, ``kinematics_walk.png`` ...).
_RESERVED_SUBJECTS = ("tables", "figures", "logs")
_RESERVED_TRIAL_SUFFIXES = (".csv", ".png", ".svg", ".json", ".rrd", ".parquet")
_FILES = {"subjects": ("static", "marker_map", "functional", "vsk", "osim"), "trials": ("file", "grf", "reference")}
_TRIAL_EXT = (".trc", ".c3d")


@dataclass(frozen=True)
class Subject:
    """One row of ``subjects.tsv``, paths resolved."""

    subject: str
    static: Path
    marker_map: Path
    functional: Path | None = None
    vsk: Path | None = None
    hip_centre: str = "harrington"
    side: str = "both"
    feet: str = "none"
    model: str = "bonepose"
    foot_flat: str = "no"
    osim: Path | None = None


@dataclass(frozen=True)
class Trial:
    """One row of ``trials.tsv``, paths resolved."""

    subject: str
    trial: str
    file: Path
    condition: str
    grf: Path | None = None
    reference: Path | None = None
    ik_setup: Path | None = None


def _read(path: Path, kind: str, columns: tuple[str, ...]) -> list[tuple[int, dict[str, str]]]:
    try:
        text = path.read_text(encoding="utf-8-sig")  # a byte-order mark, as Excel writes one, is not part of the header
    except FileNotFoundError:
        raise InputError(path, None, "file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(path, None, f"cannot be read as UTF-8 text ({e})") from None
    rows = list(csv.reader(text.splitlines(), delimiter="\t", quoting=csv.QUOTE_NONE))  # a quote in a file name stays
    if not rows or not any(c.strip() for c in rows[0]):
        raise InputError(path, "header", f"empty; expected a tab-separated header with {', '.join(_REQUIRED[kind])}")
    header = [c.strip() for c in rows[0]]
    for c in header:
        if c not in columns:
            raise InputError(path, f"column {c!r}", f"unknown; expected some of {', '.join(columns)}")
    if len(set(header)) != len(header):
        raise InputError(path, "header", "a column is named twice")
    for c in _REQUIRED[kind]:
        if c not in header:
            raise InputError(path, f"column {c!r}", "missing; it is required")
    out = []
    for line, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue  # a blank line
        if len(row) != len(header):
            raise InputError(
                path,
                f"row {line}",
                f"has {len(row)} cells; the header has {len(header)} (tabs, not spaces, separate them)",
            )
        out.append((line, {c: cell.strip() for c, cell in zip(header, row, strict=True)}))
    if not out:
        raise InputError(path, None, f"no {kind} rows under the header")
    return out


def _file(sheet: Path, line: int, column: str, value: str, required: bool, trial: bool) -> Path | None:
    if not value:
        if required:
            raise InputError(sheet, f"row {line}, column {column}", "empty; a file is required")
        return None
    p = Path(value) if Path(value).is_absolute() else sheet.parent / value
    if not p.is_file():
        raise InputError(sheet, f"row {line}, column {column}", f"{value}: file not found")
    if trial and p.suffix.lower() not in _TRIAL_EXT:
        raise InputError(sheet, f"row {line}, column {column}", f"{value}: expected a .trc or .c3d trial")
    return p


def _name(sheet: Path, line: int, column: str, value: str) -> str:
    if not _NAME.match(value):
        raise InputError(
            sheet,
            f"row {line}, column {column}",
            f"{value!r}: expected letters, digits, '_', '-' or '.' (it names output folders)",
        )
    return value


def load_sheets(subjects_tsv: str | Path, trials_tsv: str | Path) -> tuple[list[Subject], list[Trial]]:
    """Read and check both sheets (see the module): the subjects with a trial (one without is warned about) and the trials, in the sheets' order."""
    sp, tp = Path(subjects_tsv), Path(trials_tsv)
    subjects: dict[str, Subject] = {}
    for line, row in _read(sp, "subjects", SUBJECT_COLUMNS):
        sid = _name(sp, line, "subject", row.get("subject", ""))
        if sid.lower() in _RESERVED_SUBJECTS:
            raise InputError(
                sp,
                f"row {line}, column subject",
                f"{sid!r} is the name of the cohort's {sid.lower()} folder; rename the subject",
            )
        if sid in subjects:
            raise InputError(sp, f"row {line}, column subject", f"{sid!r} is listed twice")
        values = {}
        for c, choices in _CHOICES.items():
            v = row.get(c, "") or _DEFAULTS[c]
            if v not in choices:
                raise InputError(sp, f"row {line}, column {c}", f"{v!r}; expected one of {', '.join(choices)}")
            values[c] = v
        files = {
            c: _file(sp, line, c, row.get(c, ""), c in _REQUIRED["subjects"], c in ("static", "functional"))
            for c in _FILES["subjects"]
        }
        if values["hip_centre"] == "functional" and files["functional"] is None:
            raise InputError(
                sp,
                f"row {line}, column functional",
                "empty; hip_centre functional fits the hip centres to a functional trial",
            )
        if files["osim"] is not None and files["osim"].suffix.lower() != ".osim":
            raise InputError(sp, f"row {line}, column osim", f"{row['osim']}: expected an OpenSim model (.osim)")
        if values["foot_flat"] == "yes" and values["model"] != "cgm1":
            raise InputError(
                sp, f"row {line}, column foot_flat", "yes is Plug-in Gait's option: the model must be cgm1"
            )
        subjects[sid] = Subject(subject=sid, **files, **values)  # type: ignore[arg-type]
    trials: list[Trial] = []
    seen: set[tuple[str, str]] = set()
    for line, row in _read(tp, "trials", TRIAL_COLUMNS):
        sid = row.get("subject", "")
        if sid not in subjects:
            raise InputError(
                tp,
                f"row {line}, column subject",
                f"{sid!r} has no row in {sp.name}, so no static trial to calibrate from",
            )
        tid = _name(tp, line, "trial", row.get("trial", ""))
        if tid.lower().endswith(_RESERVED_TRIAL_SUFFIXES):
            raise InputError(
                tp,
                f"row {line}, column trial",
                f"{tid!r} ends like a file of the subject's folder (its tables and figures); rename the trial",
            )
        if (sid, tid) in seen:
            raise InputError(tp, f"row {line}, column trial", f"{tid!r} is listed twice for subject {sid!r}")
        seen.add((sid, tid))
        cond = _name(tp, line, "condition", row.get("condition", ""))
        f = _file(tp, line, "file", row.get("file", ""), True, True)
        g = _file(tp, line, "grf", row.get("grf", ""), False, False)
        ref = _file(tp, line, "reference", row.get("reference", ""), False, False)
        osim = subjects[sid].osim is not None
        if ref is not None and ref.suffix.lower() in (".mot", ".sto"):
            if not osim:
                raise InputError(
                    tp,
                    f"row {line}, column reference",
                    f"{row['reference']}: an OpenSim motion is compared with the IK on the subject's model: "
                    f"subject {sid!r} has no osim",
                )
        elif ref is not None and (subjects[sid].model != "cgm1" or ref.suffix.lower() != ".c3d"):
            raise InputError(
                tp,
                f"row {line}, column reference",
                f"{row['reference']}: a reference is a C3D with Nexus's Plug-in Gait outputs, compared with CGM1's "
                f"(expected a .c3d and subject {sid!r}'s model cgm1), or an OpenSim .mot (its subject's osim)",
            )
        setup = _file(tp, line, "ik_setup", row.get("ik_setup", ""), False, False)
        if setup is not None and not osim:
            raise InputError(
                tp, f"row {line}, column ik_setup", f"an IK setup is for the subject's osim; subject {sid!r} has none"
            )
        trials.append(
            Trial(subject=sid, trial=tid, file=f, condition=cond, grf=g, reference=ref, ik_setup=setup)  # type: ignore[arg-type]
        )
    unused = [s for s in subjects if not any(t.subject == s for t in trials)]
    if unused:
        logging.getLogger(__name__).warning("warning: %s: %s: no trial in %s; not run", sp, ", ".join(unused), tp.name)
    return [s for s in subjects.values() if s.subject not in unused], trials
