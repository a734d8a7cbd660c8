"""armkit's environment settings (``ARMKIT_THREADS``, ``ARMKIT_KEEP_MB``): read when used,
and a value that is not what the setting takes is named in a warning (once per value) and
left out, instead of being ignored without a word."""

from __future__ import annotations

import os
import warnings

_told: set[tuple[str, str]] = set()


def setting(name: str, expected: str, *, integer: bool, minimum: float) -> float | None:
    """The number in the environment variable ``name``, or None when it is unset or empty;
    a value that is not a number (an integer when ``integer``) of at least ``minimum``
    warns, naming the variable, its value and ``expected``, and gives None."""
    text = os.environ.get(name, "").strip()
    if not text:
        return None
    try:
        value = int(text) if integer else float(text)
    except ValueError:
        value = None
    if value is None or not minimum <= value < float("inf"):  # (NaN fails both)
        if (name, text) not in _told:
            _told.add((name, text))
            warnings.warn(
                f"{name}={text!r} is left out (armkit uses its default): expected {expected}",
                RuntimeWarning,
                stacklevel=3,
            )
        return None
    return value
