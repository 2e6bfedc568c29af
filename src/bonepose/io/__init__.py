"""Readers and writers of the field's files.

- :mod:`.trial`: the in-memory :class:`MarkerTrial` every reader returns; :mod:`.inputs`: the checks on a user's files, and a trial read by its format;
- marker trials: :mod:`.trc` (OpenSim's TRC), :mod:`.c3d` (C3D, with ezc3d);
- a lab's descriptions: :mod:`.markermap` (marker maps, YAML), :mod:`.vsk` (Vicon subject files);
- results: :mod:`.poses` (poses and markers, Parquet), :mod:`.tables` (the CSV tables), :mod:`.mot` (OpenSim's motion files),
  :mod:`.outset` (a set of outputs that appears whole or not at all).
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
