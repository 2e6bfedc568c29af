"""Readers and writers: marker trials (TRC), marker maps (YAML)."""

from bonepose.io.markermap import MarkerMap, load_markermap
from bonepose.io.trc import read_trc, write_trc
from bonepose.io.trial import MarkerTrial

__all__ = ["MarkerTrial", "read_trc", "write_trc", "MarkerMap", "load_markermap"]
