"""Names a package imports on first use (PEP 562): ``armkit.plot`` (matplotlib) and
``armkit.scale`` (dask) stay light to import."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from typing import Any


def lazy_names(
    package: str, home: dict[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``, whose public names live in its
    submodules as ``home`` says (name -> submodule): a name's submodule is imported when
    the name is first asked for, and the name kept in the package."""
    names = sorted(home)

    def __getattr__(name: str) -> Any:
        if name in home:
            value = getattr(importlib.import_module(f".{home[name]}", package), name)
            setattr(sys.modules[package], name, value)
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return names

    return __getattr__, __dir__
