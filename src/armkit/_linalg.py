"""Numerics shared by velocity solving, singularity reports and statics: the thresholds that
decide rank and conditioning, stated once."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InputError

EPS = float(np.finfo(np.float64).eps)
#: Condition numbers are reported up to this cap (1/eps, about 4.5e15): beyond it the
#: smallest singular value is rounding noise and ``rank`` tells the truth.
CONDITION_CAP = 1.0 / EPS
#: A matrix with a condition number above this is reported as ill-conditioned (near a
#: singularity): some task velocity needs joint speeds this many times larger than another
#: of the same size, and relative errors in J or xdot grow by up to this factor. The same
#: 1e3 is where :func:`armkit.resolved_rate` reports samples as near a singularity.
ILL_CONDITIONED = 1e3


def rcond_value(rcond: float | None, m: int, n: int) -> float:
    """The relative threshold below which a singular value counts as zero: ``rcond``, or by
    default ``max(m, n) * eps`` (as ``numpy.linalg.matrix_rank``)."""
    if rcond is None:
        return max(m, n) * EPS
    from .errors import brief

    if isinstance(rcond, (bool, np.bool_)):
        raise InputError(f"rcond must be a number in [0, 1); got {rcond!r}")
    try:
        r = float(rcond)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"rcond must be a number in [0, 1); got {brief(rcond)}") from None
    if not (0.0 <= r < 1.0):
        raise InputError(
            f"rcond must be in [0, 1) (relative to the largest singular value); got {rcond}"
        )
    return r


def power_of_two(x: Any) -> Any:
    """The power of two at or below each ``x > 0``, within a factor 2 (1 for 0): dividing a
    matrix by it before an SVD keeps every square of an entry within float64's range, and is exact,
    so that ordinary matrices give bit for bit the same answer as without it."""
    x = np.asarray(x, dtype=float)
    _, e = np.frexp(np.where(x > 0, x, 1.0))
    return np.where(x > 0, np.ldexp(1.0, e - 1), 1.0)  # 2**(e-1) <= x < 2**e


def condition(s: NDArray[np.float64]) -> NDArray[np.float64]:
    """``s_max / s_min`` with the cap (``s`` descending, ``(..., k)``)."""
    smax, smin = s[..., 0], s[..., -1]
    ok = smin > smax * EPS
    return np.where(ok, smax / np.where(ok, smin, 1.0), CONDITION_CAP)
