"""Readers and writers: marker trials (TRC), marker maps (YAML)."""

from .markermap import MarkerMap, load_markermap
from .trial import MarkerTrial
from .trc import read_trc, write_trc

__all__ = ["MarkerTrial", "read_trc", "write_trc", "MarkerMap", "load_markermap"]
