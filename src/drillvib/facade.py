"""The lazy part of a subpackage's facade (PEP 562): names served from their modules when first used.

A subpackage's ``__init__`` declares its public surface in ``__all__``; the names it
does not import itself it lists in a table ``name -> defining module`` and serves with
``__getattr__ = lazy(__name__, table)``, so ``from drillvib.model import assemble``
imports :mod:`drillvib.model.assembly` only then, and importing the subpackage stays
cheap.  The lowest layer: it imports nothing of the package.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy"]


def lazy(package: str, table: Mapping[str, str]) -> Callable[[str], Any]:
    """The module ``__getattr__`` of ``package`` serving the names of ``table`` from their modules."""

    def __getattr__(name: str) -> Any:
        if name in table:
            return getattr(importlib.import_module(table[name]), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
