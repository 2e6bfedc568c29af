"""Readers and writers: marker trials (TRC), marker maps (YAML)."""

from .markermap import MarkerMap, load_markermap
from .trc import read_trc, write_trc
from .trial import MarkerTrial

__all__ = ["MarkerTrial", "read_trc", "write_trc", "MarkerMap", "load_markermap"]
