"""The lanes (armkit._kernels.lanes) and the batch kernels built on them: every operation
a kernel step uses gives, lane by lane, the bits the same operation gives a float; the
shared cos/sin is within an ulp of the true values; and the dynamics kernels that run
blocks of configurations in lanes (``*_blocks``) give the one-at-a-time kernels' results
bit for bit, on drawn chains of every kind, any batch length, shared rows and a singular
mass matrix in one lane."""

from __future__ import annotations

import math
import operator

import mpmath
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from numba import njit

import armkit
from armkit._kernels import dynamics as dyn
from armkit._kernels.lanes import LANES, every, lane_array, sign, where
from armkit._kernels.trig import TRIG_LIMIT, cos_sin
from conftest import random_chain
from test_chains import general_chain

OPS = {
    "add": operator.add,
    "sub": operator.sub,
    "mul": operator.mul,
    "div": operator.truediv,
}


@njit
def _binary(x, y, s, out):
    """Each operation with lanes on both sides, a float on the left and on the right."""
    X, Y, O = lane_array(x), lane_array(y), lane_array(out)
    a, b = X[0], Y[0]
    O[0] = a + b
    O[1] = a - b
    O[2] = a * b
    O[3] = a / b
    O[4] = s + b
    O[5] = s - b
    O[6] = s * b
    O[7] = s / b
    O[8] = a + s
    O[9] = a - s
    O[10] = a * s
    O[11] = a / s
    c = a
    c += b
    c -= s
    c *= b
    c /= s
    O[12] = c
    O[13] = -a


@njit
def _unary(x, out):
    X, O = lane_array(x), lane_array(out)
    a = X[0]
    O[0] = abs(a)
    O[1] = math.sqrt(abs(a))
    O[2] = np.floor(a)
    O[3] = math.sin(a)
    O[4] = math.cos(a)
    O[5] = sign(a)
    O[6] = max(a, 0.25)
    O[7] = min(0.25, a)
    O[8] = max(a, -a)
    O[9] = 2  # a float (an integer) stored in every lane


@njit
def _tests(x, y):
    X, Y = lane_array(x), lane_array(y)
    a, b = X[0], Y[0]
    return (every(a < b), every(a <= b), every(a > b), every(a >= b), every(a > 0.5),
            every(0.5 < a), every(math.isfinite(a)))  # fmt: skip


@njit
def _where(x, y, out):
    X, Y, O = lane_array(x), lane_array(y), lane_array(out)
    a, b = X[0], Y[0]
    O[0] = where(a < b, a, b)  # min, lane by lane
    O[1] = where(math.isfinite(a), a, 0.0)
    O[2] = where(a > 0.5, 1, -1.5)  # numbers of other types, in every lane


@njit
def _scalar_sign(v):
    return sign(v)


@njit
def _cos_sin_lanes(x, c, s):
    X, C, S = lane_array(x), lane_array(c), lane_array(s)
    for i in range(x.shape[0]):
        C[i], S[i] = cos_sin(X[i])


@njit
def _cos_sin(x):
    return cos_sin(x)


lane_values = st.lists(
    st.floats(-1e6, 1e6, allow_nan=False, allow_subnormal=False), min_size=LANES, max_size=LANES
)


@given(x=lane_values, y=lane_values, s=st.floats(-1e3, 1e3).filter(lambda v: v != 0.0))
def test_arithmetic_is_lane_by_lane(x, y, s):
    x, y = np.array([x]), np.array([y])
    y[y == 0.0] = 1.0
    out = np.empty((14, LANES))
    _binary(x, y, s, out)
    a, b = x[0], y[0]
    with np.errstate(all="ignore"):  # a quotient may overflow: to inf in both
        expected = [a + b, a - b, a * b, a / b, s + b, s - b, s * b, s / b,
                    a + s, a - s, a * s, a / s, ((a + b - s) * b) / s, -a]  # fmt: skip
    for k, e in enumerate(expected):
        np.testing.assert_array_equal(out[k], e, err_msg=str(k))


@given(x=lane_values)
def test_functions_are_lane_by_lane(x):
    a = np.array([x])
    out = np.empty((10, LANES))
    _unary(a, out)
    a = a[0]
    expected = [np.abs(a), np.sqrt(np.abs(a)), np.floor(a), [math.sin(v) for v in a],
                [math.cos(v) for v in a], np.sign(a), np.maximum(a, 0.25), np.minimum(0.25, a),
                np.abs(a), np.full(LANES, 2.0)]  # fmt: skip
    for k, e in enumerate(expected):
        np.testing.assert_array_equal(out[k], e, err_msg=str(k))
    assert [_scalar_sign(v) for v in (2.0, -3.0, 0.0)] == [1.0, -1.0, 0.0]


def test_where_chooses_lane_by_lane():
    x = np.array([[0.0, 1.0, -2.0, np.inf, 3.0, 0.75, -0.5, np.nan]])
    y = np.array([[1.0, 0.5, -3.0, 2.0, 3.0, 0.25, 0.0, 1.0]])
    out = np.empty((3, LANES))
    _where(x, y, out)
    np.testing.assert_array_equal(out[0], np.where(x[0] < y[0], x[0], y[0]))
    np.testing.assert_array_equal(out[1], np.where(np.isfinite(x[0]), x[0], 0.0))
    np.testing.assert_array_equal(out[2], np.where(x[0] > 0.5, 1.0, -1.5))


@njit
def _branchy(x):
    return 1.0 if x > 0.0 else -1.0


@njit
def _negated(x):
    return not x > 0.0


@njit
def _both(x, y):
    return x > 0.0 and y > 0.0


@njit
def _branchy_lanes(a):
    return _branchy(lane_array(a)[0])


@njit
def _negated_lanes(a):
    return _negated(lane_array(a)[0])


@njit
def _both_lanes(a):
    return _both(lane_array(a)[0], 1.0)


@njit
def _every_lane_positive(a):
    return every(lane_array(a)[0] > 0.0)


def test_a_branch_on_lanes_does_not_compile():
    """The safety rule by construction: a comparison of Lanes has no truth value, so a step
    that branches on a configuration's numbers (``if x > 0``, ``not``, ``and``) fails to
    compile for lanes instead of taking one branch for the whole block; ``every`` and
    ``where`` say which is meant (and for a float's comparison, a bool, both are plain)."""
    from numba.core.errors import TypingError

    a = np.ones((1, LANES))
    for f in (_branchy_lanes, _negated_lanes, _both_lanes):
        with pytest.raises(TypingError):
            f(a)
    assert (_branchy(0.5), _negated(0.5), _both(0.5, 1.0)) == (1.0, False, True)
    assert _every_lane_positive(a) is True
    a[0, 3] = -1.0
    assert _every_lane_positive(a) is False


def test_a_test_holds_when_it_holds_in_every_lane():
    x = np.arange(LANES, dtype=float)[None]
    y = x + 1.0
    assert _tests(x, y) == (True, True, False, False, False, False, True)
    y[0, 3] = x[0, 3]  # one lane equal: a < b fails there, a <= b holds
    assert _tests(x, y)[:2] == (False, True)
    x[0, 5] = np.inf
    assert _tests(x, x)[6] is False
    x[0, 5] = np.nan  # NaN compares false: no test holds
    assert _tests(x, x) == (False,) * 7


def test_lane_arrays_index_by_all_but_the_lane_axis():
    @njit
    def use(a):
        A = lane_array(a)
        row = A[1]  # a LaneArray of one axis less
        row[2] = A[0, 0] + 1.0
        return A.shape, row.shape

    a = np.random.default_rng(0).normal(size=(2, 3, LANES))
    before = a.copy()
    assert use(a) == ((2, 3), (3,))
    np.testing.assert_array_equal(a[1, 2], before[0, 0] + 1.0)
    np.testing.assert_array_equal(a[0], before[0])


# ------------------------------------------------------------------------ cos and sin
def _ulps(value: float, exact: mpmath.mpf) -> float:
    true = float(exact)
    return abs(value - true) / math.ulp(abs(true)) if true else abs(value) / math.ulp(0.0)


@settings(max_examples=300)
@given(x=st.floats(-TRIG_LIMIT, TRIG_LIMIT, allow_nan=False))
@example(x=4508.0602186864235)  # sin was 2 ulps off here while the reduction had no tail
def test_cos_sin_is_within_an_ulp(x):
    c, s = _cos_sin(x)
    with mpmath.workprec(160):
        assert _ulps(c, mpmath.cos(mpmath.mpf(x))) <= 1.0
        assert _ulps(s, mpmath.sin(mpmath.mpf(x))) <= 1.0


def test_cos_sin_is_within_an_ulp_beside_every_multiple_of_half_pi():
    """Where the reduction cancels most: the doubles nearest k pi/2 for every k below the
    limit, and their neighbours."""
    worst = 0.0
    with mpmath.workprec(160):
        for k in range(1, int(TRIG_LIMIT / (math.pi / 2)) + 1):
            x = float(mpmath.mpf(k) * mpmath.pi / 2)
            for z in (x, math.nextafter(x, 0.0), -math.nextafter(x, math.inf)):
                c, s = _cos_sin(z)
                exact = mpmath.mpf(z)
                worst = max(worst, _ulps(c, mpmath.cos(exact)), _ulps(s, mpmath.sin(exact)))
    assert worst <= 1.0


def test_cos_sin_at_the_quadrants_and_beyond_the_limit():
    for k in range(-8, 9):  # multiples of pi/2, where the quadrant changes
        c, s = _cos_sin(k * math.pi / 2)
        assert abs(c - math.cos(k * math.pi / 2)) <= 2 * math.ulp(1.0)
        assert abs(s - math.sin(k * math.pi / 2)) <= 2 * math.ulp(1.0)
    assert _cos_sin(0.0) == (1.0, 0.0)
    for x in (TRIG_LIMIT, TRIG_LIMIT * 1.5, -1e300):  # glibc's own from the limit on
        assert _cos_sin(x) == (math.cos(x), math.sin(x))
    for x in (np.inf, -np.inf, np.nan):
        assert all(np.isnan(_cos_sin(x)))


@given(x=st.lists(st.floats(-2 * TRIG_LIMIT, 2 * TRIG_LIMIT), min_size=LANES, max_size=LANES))
def test_cos_sin_in_lanes_gives_the_bits_of_one(x):
    a = np.array([x])
    c, s = np.empty_like(a), np.empty_like(a)
    _cos_sin_lanes(a, c, s)
    for lane, v in enumerate(x):
        assert (c[0, lane], s[0, lane]) == _cos_sin(v)


# ------------------------------------------------------------------- the batch kernels
def _chain(kind: str, seed: int, n: int) -> armkit.Robot:
    if kind == "general":
        return general_chain(seed, n)
    return random_chain(seed, n=n, convention=kind)


def _cases(robot: armkit.Robot, N: int, shared: bool, seed: int):
    n, m = robot.n, robot.packed
    rng = np.random.default_rng(seed)
    Q = robot.random_q(N, seed=seed)
    QD = rng.normal(size=(1 if shared else N, n))
    X = rng.normal(size=(N, n))
    F = rng.normal(size=(1 if shared else N, 6))
    return {
        "mass_matrix": ((m, Q), (N, n, n)),
        "inverse_dynamics": ((m, Q, QD, X, F), (N, n)),
        "forward_dynamics": ((m, Q, QD, X, F), (N, n)),
        "coriolis_matrix": ((m, Q, QD), (N, n, n)),
    }


@settings(max_examples=25, deadline=None)
@given(
    kind=st.sampled_from(["standard", "modified", "general"]),
    seed=st.integers(0, 10_000),
    n=st.integers(1, 7),
    N=st.sampled_from([1, LANES - 1, LANES, LANES + 3, 3 * LANES + 5]),
    shared=st.booleans(),
)
def test_blocks_give_the_bits_of_one_at_a_time(kind, seed, n, N, shared):
    robot = _chain(kind, seed, n)
    for name, (args, shape) in _cases(robot, N, shared, seed).items():
        one, blocks = np.full(shape, -7.0), np.full(shape, -7.0)
        assert getattr(dyn, name)(*args, one) == 0
        assert getattr(dyn, name + "_blocks")(*args, blocks) == 0
        np.testing.assert_array_equal(blocks, one, err_msg=name)


def test_blocks_check_shapes_like_the_kernels():
    robot = random_chain(1, n=3)
    for name, (args, shape) in _cases(robot, 2 * LANES, False, 1).items():
        wrong = np.empty((shape[0] - 1, *shape[1:]))
        assert getattr(dyn, name + "_blocks")(*args, wrong) == -1, name


def test_a_singular_mass_matrix_in_one_lane():
    """The planar 2R arm of test_dynamics whose D is singular folded back (q2 = pi): in a
    block of LANES configurations with one folded, the others are solved as one at a
    time solves them and the status names the folded row."""
    tip = dict(joint="revolute", a=1.0, mass=1.0, inertia=np.zeros((3, 3)))
    robot = armkit.Robot.from_dh([{**tip, "mass": 0.0}, tip], convention="standard")
    N = 2 * LANES + 1
    Q = np.random.default_rng(3).uniform(-1, 1, (N, 2))
    Q[LANES + 2] = [0.3, np.pi]
    QD, TAU, F = np.zeros((1, 2)), np.ones((N, 2)), np.zeros((1, 6))
    one, blocks = np.zeros((N, 2)), np.zeros((N, 2))
    status = dyn.forward_dynamics(robot.packed, Q, QD, TAU, F, one)
    assert status == 1 + LANES + 2
    assert dyn.forward_dynamics_blocks(robot.packed, Q, QD, TAU, F, blocks) == status
    np.testing.assert_array_equal(blocks, one)
    with pytest.raises(armkit.SingularityError, match=rf"at configuration \({LANES + 2},\)"):
        armkit.forward_dynamics(robot, Q, np.zeros(2), np.ones(2))


def test_the_api_uses_blocks_for_a_batch_and_equals_a_loop():
    robot = armkit.load("puma560")
    Q = robot.random_q(LANES + 3, seed=5)
    qd = np.linspace(-1, 1, 6)  # one row shared by all
    batch = armkit.inverse_dynamics(robot, Q, qd, qd)
    C = armkit.coriolis_matrix(robot, Q, qd)
    for b in range(Q.shape[0]):
        np.testing.assert_array_equal(batch[b], armkit.inverse_dynamics(robot, Q[b], qd, qd))
        np.testing.assert_array_equal(C[b], armkit.coriolis_matrix(robot, Q[b], qd))
    from armkit._dispatch import dynamics_kernel

    assert dynamics_kernel("mass_matrix", LANES) is dyn.mass_matrix_blocks
    assert dynamics_kernel("mass_matrix", LANES - 1) is dyn.mass_matrix
