"""Input checks for the pictures: every one runs before anything is drawn.

Each raises :class:`armkit.InputError` naming the function, the argument, what it got and
what it expected, so that a mistake never leaves a half-drawn figure or a partial file.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..model import Robot

#: Output formats by kind of output (file extensions, lower case, without the dot).
PICTURE_FORMATS = ("png", "svg", "pdf", "jpg", "jpeg")
ANIMATION_FORMATS = ("gif", "mp4")
ELLIPSOIDS = ("velocity", "force")
VIEWS = ("auto", "2d", "3d")


def check_robot(robot: Any, what: str) -> Robot:
    if not isinstance(robot, Robot):
        raise InputError(
            f"{what}: robot must be an armkit.Robot (armkit.load('puma560'), Robot.from_dh, "
            f"...); got {type(robot).__name__}"
        )
    return robot


def float_array(x: Any, name: str, what: str) -> np.ndarray:
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{what}: {name} must be numeric; got {_short(x)}") from None
    return arr


def check_finite(arr: np.ndarray, name: str, what: str) -> None:
    if not np.all(np.isfinite(arr)):
        where = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        idx = ", ".join(map(str, where))
        raise InputError(f"{what}: {name} must be finite; {name}[{idx}] is {arr[where]}")


def check_q(robot: Robot, q: Any, what: str) -> np.ndarray:
    """One configuration ``(n,)``, finite, as a float array."""
    arr = float_array(q, "q", what)
    if arr.shape != (robot.n,):
        hint = " (armkit.plot.animate draws a sequence)" if arr.ndim == 2 else ""
        raise InputError(
            f"{what}: q must be one configuration of {robot.name!r}, shape ({robot.n},) "
            f"({robot.n} joints: {robot.structure}); got shape {arr.shape}{hint}"
        )
    check_finite(arr, "q", what)
    return arr


def check_choice(value: Any, name: str, choices: tuple[Any, ...], what: str) -> Any:
    if not any(value is c or (isinstance(value, str) and value == c) for c in choices):
        listed = ", ".join(repr(c) for c in choices)
        raise InputError(f"{what}: {name} must be one of {listed}; got {_short(value)}")
    return value


def check_positive(value: Any, name: str, what: str, allow_none: bool = True) -> float | None:
    if value is None and allow_none:
        return None
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )
    if not ok or not math.isfinite(float(value)) or float(value) <= 0:
        raise InputError(f"{what}: {name} must be a positive finite number; got {_short(value)}")
    return float(value)


def check_count(value: Any, name: str, what: str, lo: int, hi: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{what}: {name} must be a whole number; got {_short(value)}")
    if not lo <= int(value) <= hi:
        raise InputError(f"{what}: {name} must be between {lo} and {hi}; got {value}")
    return int(value)


def check_size(size: Any, what: str) -> tuple[int, int]:
    """A picture size in pixels, ``(width, height)``, each 16 .. 8000."""
    try:
        w, h = size
    except (TypeError, ValueError):
        raise InputError(
            f"{what}: size must be (width, height) in pixels; got {_short(size)}"
        ) from None
    w = check_count(w, "size width", what, 16, 8000)
    return w, check_count(h, "size height", what, 16, 8000)


def output_path(path: Any, kind: str = "picture", what: str = "armkit.plot") -> Path:
    """Check an output file name before anything is drawn; returns it as a ``Path``.

    ``kind`` is ``"picture"`` (.png, .svg, .pdf, .jpg) or ``"animation"`` (.gif; .mp4 when
    ffmpeg is on PATH). Raises :class:`armkit.InputError` for an unknown extension, a folder
    that does not exist, a path that is a folder, or .mp4 without ffmpeg.
    """
    formats = PICTURE_FORMATS if kind == "picture" else ANIMATION_FORMATS
    if not isinstance(path, (str, Path)) or not str(path):
        raise InputError(f"{what}: the output must be a file name; got {_short(path)}")
    p = Path(path)
    ext = p.suffix.lower().lstrip(".")
    listed = ", ".join("." + f for f in formats)
    if ext not in formats:
        got = f"extension {p.suffix!r}" if p.suffix else "no extension"
        raise InputError(f"{what}: output file '{p}' has {got}; {kind}s are written as {listed}")
    if p.is_dir():
        raise InputError(f"{what}: output file '{p}' is a folder; give a file name ({listed})")
    parent = p.parent
    if not parent.is_dir():
        raise InputError(
            f"{what}: output file '{p}': the folder '{parent}' does not exist (create it first)"
        )
    if ext == "mp4" and shutil.which("ffmpeg") is None:
        raise InputError(
            f"{what}: output file '{p}': writing .mp4 needs ffmpeg on PATH, which is not "
            "there; write a .gif instead (or install ffmpeg)"
        )
    return p


def _short(x: Any) -> str:
    text = repr(x)
    return text if len(text) <= 60 else text[:57] + "..."
