"""The ranges of the command line's whole-number options, in a module of their own: the parser reads them without
importing the options' checks and the gait modules behind them (a run on an OpenSim model needs neither)."""

from __future__ import annotations

__all__ = ["MAX_CHUNK_FRAMES", "MAX_FILL_FRAMES", "MAX_ITER_LIMIT"]

#: The range of --max-iter and of --chunk-frames.
MAX_ITER_LIMIT = 10_000
MAX_CHUNK_FRAMES = 10_000_000
#: The longest gap --fill-gaps fills (frames).
MAX_FILL_FRAMES = 10_000
