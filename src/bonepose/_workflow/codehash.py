"""Hash the bonepose sources a script depends on, for the workflow's rerun triggers.

Snakemake reruns a job when its params change, but knows nothing of an
installed package. The workflow passes ``code_hash(script)`` as a param: the
hash of every bonepose module the script imports, followed through the
package's own imports (module-level and function-level alike; not those
under ``if TYPE_CHECKING:``, which never run). A change to
one method's module then reruns the jobs that use it, and no others. A
package's C sources (``*.c`` beside its ``__init__.py``: the solver's
kernels) count as part of the package.

Finding a file's imports means parsing it (about 4 ms a file, 0.3 s for the
package, in every Snakemake start, a no-op included). What each file imports
is therefore kept in the cache (:mod:`bonepose._shared.cachedir`), keyed by the file's
module name and contents: a file that changes is parsed again, once.
"""

from __future__ import annotations

import ast
import hashlib
import json
from collections.abc import Iterator
from functools import cache
from pathlib import Path

from bonepose._shared.atomic import atomic_write_text
from bonepose._shared.cachedir import cache_dir
from bonepose._shared.lazy import stub_names

__all__ = ["code_hash", "dependencies", "CACHE_NAME", "CACHE_ENTRIES"]

#: The bonepose package's folder (this module sits in its private _workflow/).
PACKAGE = Path(__file__).resolve().parents[1]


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


#: The file of the kept imports, {sha256 of module name and contents: [imported names]}; the suffix is its format's version.
CACHE_NAME = "codehash-imports-1.json"
#: The most entries the file keeps (the newest): old versions of files are dropped past it.
CACHE_ENTRIES = 4000
_fresh: dict[str, list[str]] = {}


@cache
def _kept() -> dict[str, list[str]]:
    """The kept imports, or none where the file is missing or unreadable (it is only a cache)."""
    try:
        data = json.loads((cache_dir(PACKAGE) / CACHE_NAME).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    ok = isinstance(data, dict) and all(
        isinstance(v, list) and all(isinstance(x, str) for x in v) for v in data.values()
    )
    return data if ok else {}


def _keep() -> None:
    """Add the imports found in this process to the file, atomically; a cache that cannot be written is skipped."""
    if not _fresh:
        return

    merged = {**{k: v for k, v in _kept().items() if k not in _fresh}, **_fresh}
    merged = dict(list(merged.items())[-CACHE_ENTRIES:])
    try:
        atomic_write_text(cache_dir(PACKAGE) / CACHE_NAME, json.dumps(merged, separators=(",", ":")))
    except OSError:
        return
    _kept().update(_fresh)
    _fresh.clear()


@cache  # each file read once per process: a workflow's 28 scripts share most of their closures
def _imports(path: Path) -> frozenset[str]:
    text = _source(path)
    here = _module_name(path) if path.is_relative_to(PACKAGE) else ""
    key = hashlib.sha256(here.encode() + b"\0" + path.name.encode() + b"\0" + text).hexdigest()
    kept = _kept().get(key)
    if kept is not None:
        return frozenset(kept)
    found = _parse_imports(text.decode("utf-8"), here, path.name == "__init__.py")
    _fresh[key] = sorted(found)
    return found


def _parse_imports(text: str, here: str, is_pkg: bool) -> frozenset[str]:
    """The modules (and module.name) a source imports, ``here`` its module name, relative imports resolved."""
    tree = ast.parse(text)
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


def _runtime_nodes(tree: ast.AST) -> Iterator[ast.AST]:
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
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


@cache
def _face(init: Path) -> dict[str, str]:
    """A lazy package face's names and the modules that define them (its ``__init__.pyi``; :mod:`bonepose._shared.lazy`)."""
    stub = init.with_suffix(".pyi")
    return stub_names(stub) if stub.is_file() else {}


@cache
def _direct(path: Path) -> frozenset[Path]:
    """The package's files that ``path``'s imports run: each module and its parent packages (which run too).

    A name taken from a lazy package face (``from bonepose.methods import reconstruct``) runs the module that
    defines it, which the face's stub names: that module is a dependency, and the stub too.
    """
    out: set[Path] = set()
    for name in _imports(path):
        parts = name.split(".")
        for k in range(1, len(parts) + 1):
            f = _module_file(".".join(parts[:k]))
            if f is not None:
                out.add(f)
                where = _face(f).get(parts[k]) if f.name == "__init__.py" and k < len(parts) else None
                if where is not None:
                    target = _module_file(".".join(parts[:k]) + where if where.startswith(".") else where)
                    out.update(x for x in (target, f.with_suffix(".pyi")) if x is not None)
    return frozenset(out)


@cache
def _closure(path: Path) -> frozenset[Path]:
    seen: set[Path] = set()
    todo = [path]
    while todo:
        for f in _direct(todo.pop()) - seen:
            seen.add(f)
            todo.append(f)
            if f.name == "__init__.py":
                seen.update(f.parent.glob("*.c"))  # compiled by the package, imported by nothing
    return frozenset(seen)


@cache
def _source(path: Path) -> bytes:
    """A file's bytes, read once per process."""
    return path.read_bytes()


def dependencies(script: str | Path) -> list[Path]:
    """The bonepose source files ``script`` imports, directly or not, sorted."""
    return sorted(_closure(Path(script).resolve()))


def code_hash(script: str | Path) -> str:
    """A short SHA-256 of those files' paths and contents."""
    h = hashlib.sha256()
    deps = dependencies(script)
    _keep()
    for p in deps:
        h.update(_entry(p))
    return h.hexdigest()[:16]


@cache
def _entry(path: Path) -> bytes:
    """A file's part of :func:`code_hash`: its path in the package, a NUL, its bytes."""
    return path.relative_to(PACKAGE).as_posix().encode() + b"\0" + _source(path)
