"""The figures' shared style: matplotlib's rc settings, each method's colour, line and label from the registry, and the deterministic writer.

Agg backend, DejaVu Sans (shipped with matplotlib), a fixed SVG hash salt,
text as paths in SVG, and no date or software version in either file's
metadata: the same inputs give the same bytes on one machine.
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any, cast

from bonepose._shared.extras import missing_extra_message

try:
    import matplotlib
except ImportError as e:  # the viz extra
    raise ImportError(f"bonepose's figures {missing_extra_message('matplotlib')}") from e

matplotlib.use("Agg")  # before pyplot: every figure module draws through this one

import matplotlib.pyplot as plt  # noqa: E402

from bonepose._shared.atomic import atomic_path  # noqa: E402
from bonepose.methods.registry import REGISTRY  # noqa: E402

__all__ = ["STYLE", "LINES", "COLOURS", "label", "COMPONENT_TITLES", "save", "style"]


STYLE = {
    "font.family": "DejaVu Sans",
    "font.size": 9,
    "svg.hashsalt": "bonepose",
    "svg.fonttype": "path",
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.dpi": 100,
    "savefig.dpi": 100,
}


#: Line styles of Fig. 1, after the paper's caption: the truth, and every method the registry gives a line style.
LINES = {"truth": dict(color="black", lw=3.0, ls="-", label="True")} | {
    n: dict(color=s.colour, lw=s.line_width, ls=s.line_style, label=s.label)
    for n, s in REGISTRY.items()
    if s.line_style is not None
}


#: The colour of every method and peer, from the registry.
COLOURS = {"truth": "black"} | {n: s.colour for n, s in REGISTRY.items()}


def label(method: str) -> str:
    """A method's name in figures: the registry's label."""
    return REGISTRY[method].label if method in REGISTRY else method.upper()


COMPONENT_TITLES = {
    "flexion": "flexion(+)/extension",
    "adduction": "adduction(+)/abduction",
    "rotation": "internal(+)/external rotation",
}


def style() -> AbstractContextManager[None]:
    """The figures' rc settings (:data:`STYLE`), as a context: every figure is built and saved inside it."""
    return plt.rc_context(cast(Any, STYLE))


def save(fig: plt.Figure, stem: str | Path) -> list[Path]:
    """Write ``stem.png`` and ``stem.svg`` (atomically) and close the figure."""
    stem = Path(stem)
    out = []
    for ext, meta in (
        ("png", {"Software": None}),
        ("svg", {"Date": None, "Creator": None, "Format": None, "Type": None}),
    ):
        path = stem.with_suffix(f".{ext}")
        with atomic_path(path) as tmp, style():  # svg.hashsalt is read at save time
            fig.savefig(tmp, format=ext, metadata=meta)
        out.append(path)
    plt.close(fig)
    return out
