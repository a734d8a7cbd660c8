"""Numerics shared by velocity solving, singularity reports and statics: the thresholds that
decide rank and conditioning, stated once."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .errors import InputError

EPS = float(np.finfo(np.float64).eps)
#: Condition numbers are reported up to this cap (1/eps, about 4.5e15): beyond it the
#: smallest singular value is rounding noise and ``rank`` tells the truth.
CONDITION_CAP = 1.0 / EPS


def rcond_value(rcond: float | None, m: int, n: int) -> float:
    """The relative threshold below which a singular value counts as zero: ``rcond``, or by
    default ``max(m, n) * eps`` (as ``numpy.linalg.matrix_rank``)."""
    if rcond is None:
        return max(m, n) * EPS
    if isinstance(rcond, (bool, np.bool_)):
        raise InputError(f"rcond must be a number in [0, 1); got {rcond!r}")
    try:
        r = float(rcond)
    except (TypeError, ValueError):
        raise InputError(f"rcond must be a number in [0, 1); got {rcond!r}") from None
    if not (0.0 <= r < 1.0):
        raise InputError(
            f"rcond must be in [0, 1) (relative to the largest singular value); got {rcond}"
        )
    return r


def condition(s: NDArray[np.float64]) -> NDArray[np.float64]:
    """``s_max / s_min`` with the cap (``s`` descending, ``(..., k)``)."""
    smax, smin = s[..., 0], s[..., -1]
    ok = smin > smax * EPS
    return np.where(ok, smax / np.where(ok, smin, 1.0), CONDITION_CAP)
