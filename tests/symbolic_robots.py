"""The built-in robots, loaded once for all the armkit.symbolic tests, so that their
symbolic models (and the derivations cached on them) are shared between test files."""

from __future__ import annotations

from functools import cache

import numpy as np

import armkit


@cache
def builtin(name: str) -> armkit.Robot:
    return armkit.load(name)


def rel(got: object, want: object) -> float:
    """max |got - want| relative to max(1, max |want|)."""
    want = np.asarray(want, dtype=float)
    err = np.max(np.abs(np.asarray(got, dtype=float) - want))
    return float(err) / max(1.0, float(np.max(np.abs(want))))
