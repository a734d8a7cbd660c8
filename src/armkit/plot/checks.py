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

from .._inputs import as_float_array, check_finite, flag, number
from ..errors import InputError, brief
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
    """Numbers as a float array (armkit's own check: no booleans, complex numbers, text,
    dates or masked entries); an InputError that names ``what``."""
    try:
        return as_float_array(x, name)
    except InputError as e:
        raise InputError(f"{what}: {e}") from None


def check_q(robot: Robot, q: Any, what: str) -> np.ndarray:
    """One configuration ``(n,)``, finite, as a float array."""
    arr = float_array(q, "q", what)
    if arr.shape != (robot.n,):
        hint = " (armkit.plot.animate draws a sequence)" if arr.ndim == 2 else ""
        raise InputError(
            f"{what}: q must be one configuration of {brief(robot.name, 40)}, shape ({robot.n},) "
            f"({robot.n} joints: {robot.structure}); got shape {arr.shape}{hint}"
        )
    check_finite(arr, "q", what)
    return arr


def check_configurations(robot: Robot, q: Any, what: str) -> np.ndarray:
    """Configurations ``(n,)`` or ``(..., n)``, finite, as a float array."""
    arr = float_array(q, "q", what)
    if arr.ndim == 0 or arr.shape[-1] != robot.n:
        raise InputError(
            f"{what}: q must have shape ({robot.n},) or (..., {robot.n}) for "
            f"{brief(robot.name, 40)}; got shape {arr.shape}"
        )
    check_finite(arr, "q", what)
    return arr


def check_flag(value: Any, name: str, what: str) -> bool:
    """True or False (Python or NumPy), nothing else: the API's one check of a boolean
    option, its message led by ``what``."""
    return flag(value, f"{what}: {name}")


def check_choice(value: Any, name: str, choices: tuple[Any, ...], what: str) -> Any:
    if not any(value is c or (isinstance(value, str) and value == c) for c in choices):
        listed = ", ".join(repr(c) for c in choices)
        raise InputError(f"{what}: {name} must be one of {listed}; got {_short(value)}")
    return value


#: The largest scale, length, rate or resolution a picture takes: beyond it the picture's
#: coordinates leave the range matplotlib draws in.
MAXIMUM = 1e6


def check_positive(
    value: Any, name: str, what: str, allow_none: bool = True, maximum: float = MAXIMUM
) -> float | None:
    if value is None and allow_none:
        return None
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )
    try:
        v = number(value, name, above=0.0, maximum=maximum) if ok else math.nan
    except InputError:
        v = math.nan
    if not math.isfinite(v):
        raise InputError(
            f"{what}: {name} must be a positive finite number (at most {maximum:g}); got "
            f"{_short(value)}"
        )
    return v


def check_text(value: Any, name: str, what: str) -> str | None:
    """A title or a label: None or a string that can be drawn (Unicode, at most 1,000
    characters)."""
    if value is None:
        return None
    if not isinstance(value, str) or len(value) > 1000:
        raise InputError(f"{what}: {name} must be text (at most 1,000 characters); got "
                         f"{_short(value)}")  # fmt: skip
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        raise InputError(f"{what}: {name} has a character that is not Unicode: "
                         f"{_short(value)}") from None  # fmt: skip
    return value


def check_colormap(value: Any, what: str) -> str:
    """The name of one of matplotlib's colormaps."""
    import matplotlib

    if not isinstance(value, str) or value not in matplotlib.colormaps:
        raise InputError(
            f"{what}: cmap must be the name of a matplotlib colormap ('viridis', 'plasma', "
            f"...); got {_short(value)}"
        )
    return value


def check_figure(fig: Any, what: str) -> Any:
    """A matplotlib figure (what armkit.plot's functions return)."""
    from matplotlib.figure import Figure

    if not isinstance(fig, Figure):
        raise InputError(f"{what}: fig must be a matplotlib Figure (what armkit.plot.arm "
                         f"returns); got {type(fig).__name__}")  # fmt: skip
    return fig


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
    if kind not in ("picture", "animation"):
        raise InputError(f"{brief(what, 60)}: kind must be 'picture' or 'animation'; got "
                         f"{_short(kind)}")  # fmt: skip
    if not isinstance(what, str):
        what = "armkit.plot"
    what = what if len(what) <= 60 else what[:57] + "..."
    formats = PICTURE_FORMATS if kind == "picture" else ANIMATION_FORMATS
    if not isinstance(path, (str, Path)) or not str(path):
        raise InputError(f"{what}: the output must be a file name; got {_short(path)}")
    p = Path(path)
    shown = _short(str(p))
    ext = p.suffix.lower().lstrip(".")
    listed = ", ".join("." + f for f in formats)
    if ext not in formats:
        got = f"extension {_short(p.suffix)}" if p.suffix else "no extension"
        raise InputError(f"{what}: output file {shown} has {got}; {kind}s are written as {listed}")
    try:
        is_dir, parent_ok = p.is_dir(), p.parent.is_dir()
    except (OSError, ValueError):  # a name the system refuses (too long, a NUL in it)
        raise InputError(f"{what}: output file {shown}: not a name this system can write") from None
    if is_dir:
        raise InputError(f"{what}: output file {shown} is a folder; give a file name ({listed})")
    if not parent_ok:
        raise InputError(
            f"{what}: output file {shown}: the folder {_short(str(p.parent))} does not exist "
            "(create it first)"
        )
    if ext == "mp4" and shutil.which("ffmpeg") is None:
        raise InputError(
            f"{what}: output file {shown}: writing .mp4 needs ffmpeg on PATH, which is not "
            "there; write a .gif instead (or install ffmpeg)"
        )
    return p


def _short(x: Any) -> str:
    return brief(x, 60)
