"""Hash the bonepose sources a script depends on, for the workflow's rerun triggers.

Snakemake reruns a job when its params change, but knows nothing of an
installed package. The workflow passes ``code_hash(script)`` as a param: the
hash of every bonepose module the script imports, followed through the
package's own imports (module-level and function-level alike; not those
under ``if TYPE_CHECKING:``, which never run). A change to
one method's module then reruns the jobs that use it, and no others. A
package's C sources (``*.c`` beside its ``__init__.py``: the solver's
kernels) count as part of the package.
"""

from __future__ import annotations

import ast
import hashlib
from functools import cache
from pathlib import Path

__all__ = ["code_hash", "dependencies"]

PACKAGE = Path(__file__).resolve().parent


@cache
def _module_file(name: str) -> Path | None:
    parts = name.split(".")
    if parts[0] != "bonepose":
        return None
    base = PACKAGE.joinpath(*parts[1:])
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    return None


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE).with_suffix("")
    parts = ["bonepose", *rel.parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@cache  # each file parsed once per process: a workflow's 28 scripts share most of their closures
def _imports(path: Path) -> frozenset[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = _module_name(path) if path.is_relative_to(PACKAGE) else ""
    is_pkg = path.name == "__init__.py"
    out: set[str] = set()
    for node in _runtime_nodes(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")
                base = base if is_pkg else base[:-1]
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)
    return frozenset(out)


def _runtime_nodes(tree: ast.AST):
    """Every statement of ``tree`` but those under ``if TYPE_CHECKING:``, whose imports never run.

    Only statements: an import is one, so expressions (most of a module's nodes) need not be visited.
    """
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        for field in _BODIES:
            children = getattr(node, field, None)
            if not children:
                continue
            if field == "body" and isinstance(node, ast.If) and _is_type_checking(node.test):
                continue
            todo.extend(children)


#: The fields that hold statements (or handlers and cases, which hold statements).
_BODIES = ("body", "orelse", "finalbody", "handlers", "cases")


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


@cache
def _closure(path: Path) -> frozenset[Path]:
    seen: set[Path] = set()
    todo = [path]
    while todo:
        p = todo.pop()
        for name in _imports(p):
            parts = name.split(".")
            # a module's parent packages run too
            for k in range(1, len(parts) + 1):
                f = _module_file(".".join(parts[:k]))
                if f is not None and f not in seen:
                    seen.add(f)
                    todo.append(f)
                    if f.name == "__init__.py":
                        seen.update(f.parent.glob("*.c"))  # compiled by the package, imported by nothing
    return frozenset(seen)


def dependencies(script: str | Path) -> list[Path]:
    """The bonepose source files ``script`` imports, directly or not, sorted."""
    return sorted(_closure(Path(script).resolve()))


def code_hash(script: str | Path) -> str:
    """A short SHA-256 of those files' paths and contents."""
    h = hashlib.sha256()
    for p in dependencies(script):
        h.update(p.relative_to(PACKAGE).as_posix().encode())
        h.update(b"\0")
        h.update(p.read_bytes())
    return h.hexdigest()[:16]
