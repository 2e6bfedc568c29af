"""The corpus runs' shared command line (``make conformance``, ``make osim-study``): ``--config``, ``--corpus``,
``--out``, ``--docs``, the config read, and the corpus found or the run skipped with a message (the corpus is never
in the repository)."""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml

__all__ = ["ROOT", "corpus_run"]

ROOT = Path(__file__).resolve().parents[3]


def corpus_run(
    argv: list[str] | None, *, name: str, description: str, config: str, out: str, docs: str
) -> tuple[argparse.Namespace, dict, Path] | None:
    """(the arguments, the config, the corpus folder) of a corpus run ``name``; None (said on stdout) where the corpus
    is not on this machine. ``config`` and ``out`` are the defaults, ``docs`` what ``--docs`` writes."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--config", type=Path, default=ROOT / config)
    ap.add_argument("--corpus", type=Path, help="the corpus folder (default: the config's, from the repository)")
    ap.add_argument("--out", type=Path, default=Path(out))
    ap.add_argument("--docs", type=Path, help=f"also write {docs}")
    a = ap.parse_args(argv)
    cfg = yaml.safe_load(a.config.read_text(encoding="utf-8"))
    corpus = a.corpus or (ROOT / cfg["corpus"]).resolve()
    if not corpus.is_dir():
        print(f"{name}: skipped: the corpus ({corpus}) is not on this machine")
        return None
    return a, cfg, corpus
