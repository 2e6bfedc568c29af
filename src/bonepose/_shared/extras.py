"""The optional dependencies, by the extra that installs each: a missing one is one line that names the extra.

The core install reads trials and reconstructs them; the report figure and the recording need the ``viz``
extra, the compiled fallback kernel ``fast``, the workflow ``workflow``, the peers ``peers``.
"""

from __future__ import annotations

import importlib.util

from bonepose.exceptions import InputError

__all__ = ["EXTRAS", "require_extra", "missing_extra_message"]

#: The extra that installs each optional package (by its import name).
EXTRAS: dict[str, str] = {"matplotlib": "viz", "rerun": "viz", "numba": "fast", "snakemake": "workflow"}


def missing_extra_message(module: str) -> str:
    """What to install for ``module``: ``needs matplotlib, which is not installed: pip install 'bonepose[viz]'``."""
    return f"needs {module}, which is not installed: pip install 'bonepose[{EXTRAS[module]}]'"


def require_extra(module: str, purpose: str) -> None:
    """Refuse, in one line naming ``purpose`` and the extra, a run that needs ``module`` where it is not installed.

    Only looks for the package (``importlib.util.find_spec``): nothing is imported.
    """
    if importlib.util.find_spec(module) is None:
        raise InputError(None, purpose, missing_extra_message(module))
