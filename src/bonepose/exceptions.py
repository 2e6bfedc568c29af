"""The one exception type a user sees.

Every problem with user input (a file, a config key, a marker map) is raised
as :class:`InputError`, whose message names the source, the field and what
was expected. The CLI and the workflow scripts turn it into one line on
stderr and a non-zero exit, without a traceback.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["InputError"]


def _printable(text: str) -> str:
    """``text`` with control characters escaped, so that the message stays one line."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class InputError(ValueError):
    """Bad user input: ``<source>: <field>: <problem>``."""

    def __init__(self, source: str | Path | None, field: str | None, problem: str) -> None:
        self.source = None if source is None else str(source)
        self.field = field
        self.problem = problem
        parts = [_printable(p) for p in (self.source, field, problem) if p]
        super().__init__(": ".join(parts))

    def __reduce__(self) -> tuple:
        # pickled whole (a side job's child sends its errors to the parent: bonepose.lab.sidejob)
        return (type(self), (self.source, self.field, self.problem), self.__dict__)
