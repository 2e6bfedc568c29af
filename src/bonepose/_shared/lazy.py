"""Lazy package faces: a package's public names, imported on first use, listed once in its ``__init__.pyi``.

A package's ``__init__.py`` is its docstring and one line::

    __getattr__, __dir__, __all__ = attach_stub(__name__, __file__)

and the stub beside it (``__init__.pyi``, which type checkers and editors
read) imports each public name from the module that defines it
(``from bonepose.methods.run import reconstruct as reconstruct``; a submodule as
``from . import gom as gom``).
So ``import bonepose.methods.gom.options`` loads that one module and the
empty faces above it, not every module of ``methods``, and a vocabulary
can live beside its owner at no import cost.
"""

from __future__ import annotations

import ast
import importlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["attach_stub", "stub_names"]


def stub_names(stub: str | Path) -> dict[str, str]:
    """{public name: the module that defines it} from a stub's ``from MODULE import NAME`` lines.

    ``from . import sub as sub`` names a submodule (its value is the module ``package.sub``, given as ``".sub"``).
    """
    tree = ast.parse(Path(stub).read_text(encoding="utf-8"))
    out: dict[str, str] = {}
    for node in tree.body:
        if not isinstance(node, ast.ImportFrom) or node.module == "__future__":
            continue
        for a in node.names:
            if node.level == 1 and node.module is None:
                out[a.asname or a.name] = "." + a.name
            elif node.module and not node.level:
                out[a.asname or a.name] = node.module
    return out


def attach_stub(package: str, init_file: str) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """``__getattr__``, ``__dir__`` and ``__all__`` for ``package``, whose names its ``__init__.pyi`` lists."""
    names = stub_names(Path(init_file).with_suffix(".pyi"))
    module = importlib.import_module(package)

    def __getattr__(name: str) -> Any:
        where = names.get(name)
        if where is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        if where.startswith("."):
            value = importlib.import_module(package + where)
        else:
            value = getattr(importlib.import_module(where), name)
        setattr(module, name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(names)

    return __getattr__, __dir__, sorted(names)
