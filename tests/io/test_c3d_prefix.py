"""A C3D whose labels carry the subject's name (Nexus's ``Name:LASI``) is read under the markers' own names."""

from __future__ import annotations

import ezc3d
import numpy as np

from bonepose.io.c3d import c3d_labels, read_c3d, read_c3d_points
from helpers import PIG


def _prefixed(tmp_path, labels_of):
    c = ezc3d.c3d(str(PIG / "Movement_trial.c3d"))
    c["parameters"]["POINT"]["LABELS"]["value"] = labels_of(c["parameters"]["POINT"]["LABELS"]["value"])
    out = tmp_path / "prefixed.c3d"
    c.write(str(out))
    return out


def test_one_subjects_prefix_is_removed(tmp_path):
    path = _prefixed(tmp_path, lambda labels: [f"Test:{lab}" for lab in labels])
    assert "LASI" in c3d_labels(path) and not any(":" in lab for lab in c3d_labels(path))
    plain = read_c3d(PIG / "Movement_trial.c3d")
    read = read_c3d(path)
    assert read.labels == plain.labels and np.array_equal(read.positions, plain.positions, equal_nan=True)
    assert np.array_equal(
        read_c3d_points(path, ["LHipAngles"])["LHipAngles"],
        read_c3d_points(PIG / "Movement_trial.c3d", ["LHipAngles"])["LHipAngles"],
    )


def test_two_subjects_prefixes_are_kept(tmp_path):
    path = _prefixed(tmp_path, lambda labels: [f"{'A' if k % 2 else 'B'}:{lab}" for k, lab in enumerate(labels)])
    assert all(":" in lab for lab in c3d_labels(path))
