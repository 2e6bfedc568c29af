"""The house's rules, checked on the code: no private name crosses a module, every
name imported across modules is exported, the registry and the config schema agree,
and the library reads no workflow config."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import yaml

from bonepose.methods.registry import REGISTRY, method_names, peer_names

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "bonepose"
CODE = [
    *SRC.rglob("*.py"),
    *(p for p in (ROOT / "tests").rglob("*.py") if "node_modules" not in p.parts),
    *(ROOT / "benchmarks").glob("*.py"),
    *(ROOT / "workflow" / "scripts").glob("*.py"),
]


def _module_of(path: Path) -> str | None:
    """``bonepose.methods.gom.solver`` for a file of the package, else None."""
    try:
        rel = path.relative_to(SRC.parent)
    except ValueError:
        return None
    parts = list(rel.with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _absolute(path: Path, node: ast.ImportFrom) -> str:
    """The absolute module an ImportFrom names (relative ones resolved against the file's package)."""
    if not node.level:
        return node.module or ""
    here = _module_of(path) or ""
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(path: Path):
    """(absolute module, imported name or None, line) of every bonepose import in a file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            mod = _absolute(path, node)
            if mod.split(".")[0] == "bonepose":
                for a in node.names:
                    yield mod, a.name, node.lineno
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "bonepose":
                    yield a.name, None, node.lineno


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


#: The package's private subpackages: utilities of every layer and the workflow's support, not library API, but
#: shared inside the project by design (a private *name* of one of their modules still may not cross a module).
PRIVATE_PACKAGES = ("_shared", "_workflow")


def _private_module(mod: str) -> bool:
    return any(_private(p) and p not in PRIVATE_PACKAGES for p in mod.split("."))


def test_no_module_imports_another_modules_private_name():
    found = []
    for path in CODE:
        for mod, name, line in _imports(path):
            if _private_module(mod) or (name is not None and _private(name)):
                found.append(f"{path.relative_to(ROOT)}:{line}: {mod} {name or ''}")
        # attribute access to a private name of an imported bonepose module (gom._start)
        tree = ast.parse(path.read_text(encoding="utf-8"))
        modules = {
            a.asname or a.name
            for node in ast.walk(tree)
            if isinstance(node, ast.ImportFrom)
            for a in node.names
            if _absolute(path, node).split(".")[0] == "bonepose"
        }
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in modules
                and _private(node.attr)
            ):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.value.id}.{node.attr}")
    assert not found, "private names used across modules:\n" + "\n".join(found)


def test_every_name_imported_across_modules_is_in_its_modules_all():
    missing = []
    for path in CODE:
        for mod, name, line in _imports(path):
            if name is None or name == "*":
                continue
            m = importlib.import_module(mod)
            if hasattr(m, "__path__") and importlib.util.find_spec(f"{mod}.{name}") is not None:
                continue  # a submodule
            if name not in getattr(m, "__all__", ()):
                missing.append(f"{path.relative_to(ROOT)}:{line}: {name} not in {mod}.__all__")
    assert not missing, "\n".join(missing)


def test_every_all_names_something_that_exists():
    for path in SRC.rglob("*.py"):
        mod = importlib.import_module(_module_of(path))
        for name in getattr(mod, "__all__", ()):
            assert hasattr(mod, name), f"{mod.__name__}.__all__ names {name!r}, which it does not define"


def test_schema_method_enums_are_the_registry():
    schema = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
    p = schema["properties"]
    assert tuple(p["methods"]["items"]["enum"]) == method_names()
    assert tuple(p["beyond"]["properties"]["methods"]["items"]["enum"]) == method_names()
    assert tuple(p["peers"]["items"]["enum"]) == peer_names()
    assert set(method_names()) | set(peer_names()) == set(REGISTRY)


def test_no_method_is_recognised_by_its_name_prefix():
    needle = "startswith(" + '"gom'
    hits = [f"{p.relative_to(ROOT)}" for p in CODE if needle in p.read_text(encoding="utf-8").replace("'", '"')]
    assert not hits, hits


def test_the_library_never_imports_snakemake():
    for path in SRC.rglob("*.py"):
        for mod, _name, line in (x for x in _imports_any(path)):
            assert mod.split(".")[0] != "snakemake", f"{path.relative_to(ROOT)}:{line} imports {mod}"


def _imports_any(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and not node.level and node.module:
            yield node.module, None, node.lineno
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, None, node.lineno


#: The longest a function of the pipelines' packages may be (lines, its signature and docstring included).
MAX_PIPELINE_FUNCTION_LINES = 80


def test_no_function_of_the_pipelines_is_longer_than_the_limit():
    long = []
    for package in ("lab", "cgm1"):
        for path in sorted((SRC / package).glob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    lines = (node.end_lineno or node.lineno) - node.lineno + 1
                    if lines > MAX_PIPELINE_FUNCTION_LINES:
                        long.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.name} has {lines} lines")
    assert not long, "\n".join(long)


def test_every_import_inside_a_function_says_why():
    """Imports sit at the top of a module; one inside a function (a heavy optional library, a compiled kernel, the
    pipeline after the side jobs fork) carries its reason on its line, or above its block of imports."""
    silent = []
    for path in sorted(SRC.rglob("*.py")):
        lines = path.read_text(encoding="utf-8").splitlines()
        for node in ast.walk(ast.parse("\n".join(lines))):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for st in ast.walk(node):
                if isinstance(st, (ast.Import, ast.ImportFrom)):
                    here = lines[st.lineno - 1 : (st.end_lineno or st.lineno)]
                    k = st.lineno - 2
                    while k >= 0 and lines[k].strip().startswith(("from ", "import ")):
                        k -= 1  # up over the block of imports this one belongs to
                    above = lines[k].strip() if k >= 0 else ""
                    if not any("#" in ln for ln in here) and not above.startswith("#"):
                        silent.append(f"{path.relative_to(ROOT)}:{st.lineno}")
    assert not silent, "imports inside functions without a reason: " + ", ".join(silent)
