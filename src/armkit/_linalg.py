"""Numerics shared by velocity solving, singularity reports and statics: the thresholds that
decide rank and conditioning, stated once."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InputError

EPS = float(np.finfo(np.float64).eps)
TINY, HUGE = float(np.finfo(np.float64).smallest_subnormal), 2.0**1023  # powers of two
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
    """A power of two within a factor 2 of each ``x > 0`` (1 for ``x <= 0``): dividing a
    matrix by it before an SVD keeps every square of an entry within float64's range, and is
    exact, so that ordinary matrices give bit for bit the same answer as without it. For a
    float or an array of them, and the same function in the kernels (numba compiles it:
    ``_kernels/velocity.py``), so it is written in operations both know."""
    positive = x > 0.0  # (a NaN is not: 1; an infinity gets the largest power of two)
    return 2.0 ** np.floor(np.log2(np.fmin(np.fmax(x, TINY), HUGE))) * positive + (1 - positive)


def condition(s: NDArray[np.float64]) -> NDArray[np.float64]:
    """``s_max / s_min`` with the cap (``s`` descending, ``(..., k)``)."""
    smax, smin = s[..., 0], s[..., -1]
    ok = smin > smax * EPS
    return np.where(ok, smax / np.where(ok, smin, 1.0), CONDITION_CAP)
