"""Built-in robots, shipped as robot files (YAML) with their sources cited inside.

>>> import armkit
>>> armkit.robots.names()[:3]
['cylindrical', 'panda', 'planar-2r']
>>> robot = armkit.load("puma560")
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["directory", "names", "path"]

directory = Path(__file__).resolve().parent


def names() -> list[str]:
    """Names of the built-in robots, sorted."""
    return sorted(p.stem for p in directory.glob("*.yaml"))


def path(name: str) -> Path | None:
    """The file of a built-in robot, or None. Names ignore case and ``_`` vs ``-``."""
    if not isinstance(name, str) or len(name) > 200:
        return None
    key = name.strip().lower().replace("_", "-")
    p = directory / f"{key}.yaml"
    return p if key and "/" not in key and p.is_file() else None
