"""cos and sin of one angle together, for a float and for Lanes alike: ``cos_sin(x)``.

**What it promises** (tests/test_lanes.py): within 1 ulp of the true values (against mpmath
at 160 bits, for |x| up to ``TRIG_LIMIT``); beyond ``TRIG_LIMIT``, and for infinities and
NaN, glibc's own ``cos`` and ``sin``; and in lanes (armkit._kernels.lanes) every lane gets
the bits one configuration gets. It is kept because the batches of the dynamics run in
lanes, where glibc's functions are called lane by lane: the mass matrix of 10^5
configurations from Python is 1.6x faster with it (docs/dev/performance.md).

fdlibm's method: reduce x by the nearest multiple k of pi/2 to ``r + y = x - k pi/2``, a
head r and its tail y, with pi/2 as two 33-bit parts and the rest (each product with k
exact while |k| < 2^20; the subtraction's rounding error carried into y: fdlibm's
``__ieee754_rem_pio2``, two rounds, good to 118 bits), the minimax polynomials of fdlibm's
``__kernel_sin`` and ``__kernel_cos`` on [-pi/4, pi/4] with the tail's correction, then the
quadrant k mod 4 by arithmetic. (Without the tail, r alone, sin was 2 ulps off at x =
4508.06...: the tail is what keeps the promise.) No branch on x but the one beyond
``TRIG_LIMIT``, taken lane by lane (``every``, ``where``), so one code serves a float and
Lanes.
"""

from __future__ import annotations

import math

import numpy as np

from .compile import jit
from .lanes import every, where

TRIG_LIMIT = 1e4
TWO_OVER_PI = 6.36619772367581382433e-01
PIO2_1, PIO2_2 = 1.57079632673412561417e00, 6.07710050630396597660e-11  # pi/2's 33-bit parts
PIO2_2T = 2.02226624879595063154e-21  # pi/2 - PIO2_1 - PIO2_2
ROUND = 6755399441055744.0  # 1.5 * 2^52: x + ROUND - ROUND rounds x to an integer
S1, S2, S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
S4, S5, S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
C1, C2, C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
C4, C5, C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@jit(inline="always")
def reduced(x, k):
    """``(r, y)``: ``x - k pi/2`` as a head and a tail, ``r + y`` to about 118 bits: ``t = x -
    k PIO2_1`` is exact, ``r = t - k PIO2_2`` rounded, and y gathers that rounding error
    (exactly ``(t - r) - k PIO2_2``) and ``-k PIO2_2T``, so ``|y| <= ulp(r) / 2 + |k| PIO2_2T``.
    fdlibm renormalises the pair (``r + y`` rounded as the head) before the polynomials; they
    need only a tail that small, and those three more steps on the way to ``r * r`` cost
    about a fifth of the time (11.4 against 14.0 ns an angle; tests/test_lanes.py holds the
    1-ulp promise, beside every multiple of pi/2 included)."""
    t = x - k * PIO2_1
    w = k * PIO2_2
    r = t - w
    return r, ((t - r) - w) - k * PIO2_2T


@jit(inline="always")
def cos_sin(x):
    """``(cos x, sin x)``."""
    k = (x * TWO_OVER_PI + ROUND) - ROUND
    r, y = reduced(x, k)  # r + y = x - k pi/2, |r| <= pi/4
    z = r * r
    v = z * r
    p = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))
    s = r - ((z * (0.5 * y - v * p) - y) - v * S1)  # sin(r + y)
    hz = 0.5 * z
    w = 1.0 - hz
    p = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))))
    c = w + (((1.0 - w) - hz) + (z * p - r * y))  # cos(r + y)
    # the quadrant k mod 4 = 2 half + odd: (cos, sin) = (c, s), (-s, c), (-c, -s), (s, -c)
    q = k - 4.0 * np.floor(0.25 * k)
    half = np.floor(0.5 * q)
    odd = q - 2.0 * half
    sin_x = ((1.0 - odd) * s + odd * c) * (1.0 - 2.0 * half)
    flip = odd + half - 2.0 * odd * half  # quadrants 1 and 2
    cos_x = ((1.0 - odd) * c + odd * s) * (1.0 - 2.0 * flip)
    inside = abs(x) < TRIG_LIMIT
    if not every(inside):  # (in some lane)
        return where(inside, cos_x, math.cos(x)), where(inside, sin_x, math.sin(x))
    return cos_x, sin_x
