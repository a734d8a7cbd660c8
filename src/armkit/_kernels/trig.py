"""cos and sin of one angle together, for a float and for Lanes alike: ``cos_sin(x)``.

**What it promises** (tests/test_lanes.py): within 1 ulp of the true values (against mpmath
at 160 bits, for |x| up to ``TRIG_LIMIT``); beyond ``TRIG_LIMIT``, and for infinities and
NaN, glibc's own ``cos`` and ``sin``; and in lanes (armkit._kernels.lanes) every lane gets
the bits one configuration gets. It is kept because the batches of the dynamics run in
lanes, where glibc's functions are called lane by lane: the mass matrix of 10^5
configurations from Python is 1.6x faster with it (docs/dev/performance.md).

fdlibm's method: reduce x by the nearest multiple k of pi/2, ``r = x - k pi/2`` with pi/2 in
three 33-bit parts (each product with k exact while |k| < 2^20), the minimax polynomials of
fdlibm's ``__kernel_sin`` and ``__kernel_cos`` on [-pi/4, pi/4], then the quadrant k mod 4
by arithmetic. No branch on x but the one beyond ``TRIG_LIMIT``, taken lane by lane
(``every``, ``where``), so one code serves a float and Lanes.
"""

from __future__ import annotations

import math

import numpy as np

from .compile import jit
from .lanes import every, where

TRIG_LIMIT = 1e4
TWO_OVER_PI = 6.36619772367581382433e-01
PIO2_1, PIO2_2 = 1.57079632673412561417e00, 6.07710050630396597660e-11
PIO2_3 = 2.02226624871116645580e-21
ROUND = 6755399441055744.0  # 1.5 * 2^52: x + ROUND - ROUND rounds x to an integer
S1, S2, S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
S4, S5, S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
C1, C2, C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
C4, C5, C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@jit(inline="always")
def cos_sin(x):
    """``(cos x, sin x)``."""
    k = (x * TWO_OVER_PI + ROUND) - ROUND
    r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3  # |r| <= pi/4
    z = r * r
    s = r + (z * r) * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + (z * z) * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))))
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
