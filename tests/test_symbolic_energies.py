"""armkit.symbolic.euler_lagrange: the equations from any K and P, and what it says about
energies that are not valid; bad input fuzzed."""

from __future__ import annotations

import warnings

import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

import armkit
import armkit.symbolic as S
from symbolic_robots import builtin

q1, q2 = sp.symbols("q1 q2")  # a user's plain symbols
qd1, qd2 = sp.symbols("qd1 qd2")


def test_the_issue_example():
    with pytest.warns(S.KineticEnergyWarning, match="not positive definite"):
        eom = S.euler_lagrange(qd1**2 + 3 * qd1 * qd2 + 2 * qd2**2, 10 * q2, [q1, q2], [qd1, qd2])
    qdd1, qdd2 = eom.qdd
    assert (qdd1.name, qdd2.name) == ("qdd1", "qdd2")
    assert sp.expand(eom.tau[0] - (2 * qdd1 + 3 * qdd2)) == 0
    assert sp.expand(eom.tau[1] - (3 * qdd1 + 4 * qdd2 + 10)) == 0
    assert eom.D == sp.Matrix([[2, 3], [3, 4]]) and eom.positive_definite is False
    assert "K is not a valid kinetic energy" in eom.explain()
    text = eom.explain()
    assert "dL/dqd1 = 2*qd1 + 3*qd2" in text and "dL/dq2 = -10" in text
    assert "3*qdd1 + 4*qdd2 + 10 = tau2" in text


def test_a_valid_energy_gives_no_warning_and_matches_the_robot():
    # Spong's elbow arm written by hand, with the numbers of armkit's planar-2r
    c2 = sp.cos(q2)
    D = sp.Matrix(
        [
            [sp.Rational(5, 3) + c2, sp.Rational(1, 3) + c2 / 2],
            [sp.Rational(1, 3) + c2 / 2, sp.Rational(1, 3)],
        ]
    )
    qd = sp.Matrix([qd1, qd2])
    K = (qd.T * D * qd)[0] / 2
    g = sp.Float(9.81)
    P = g * (sp.Rational(3, 2) * sp.sin(q1) + sp.sin(q1 + q2) / 2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        eom = S.euler_lagrange(K, P, [q1, q2], [qd1, qd2])
    robot = S.equations_of_motion(builtin("planar-2r"))
    assert S.compare(eom.tau, robot.tau).equal  # by name: the user's q1 is armkit's q1
    assert S.compare(eom.C, robot.C).equal and S.compare(eom.g, robot.g).equal
    assert eom.positive_definite is not False
    # the Euler-Lagrange expression is D qdd + C qd + g
    lhs = eom.D * sp.Matrix(eom.qdd) + eom.C * qd + eom.g
    assert S.simplify(lhs - eom.tau) == sp.zeros(2, 1)


def test_text_and_own_acceleration_names():
    eom = S.euler_lagrange("m*x_dot**2/2", "k*x**2/2", ["x"], ["x_dot"])
    (xdd,) = eom.qdd
    assert xdd.name == "x_ddot"
    m, k, x = (sp.Symbol(n, real=True) for n in "mkx")
    assert sp.expand(eom.tau[0] - (m * xdd + k * x)) == 0
    eom2 = S.euler_lagrange("m*v**2/2", "m*9.81*x", ["x"], ["v"], qdd=["a"])
    assert eom2.qdd[0].name == "a"


@pytest.mark.parametrize(
    "K, P, q, qd, fragment",
    [
        ("qd1**3 + qd2**2", "0", "q1 q2", "qd1 qd2", "degree 3"),
        ("qd1 + qd2**2", "0", "q1 q2", "qd1 qd2", "degree 1"),
        ("5 + qd1**2", "0", "q1", "qd1", "degree 0"),
        ("sqrt(qd1**2 + 1)", "0", "q1", "qd1", "not a polynomial"),
        ("0", "q1", "q1", "qd1", "K is zero"),
        ("qd1**2", "qd1*q1", "q1", "qd1", "P must depend on the joint variables only"),
        ("qd1**2", "q1", "q1", "q1", "appear both in q and in qd"),
        ("qd1**2", "q1", "q1 q1", "qd1 qd2", "repeated"),
        ("qd1**2", "q1", "q1 q2", "qd1", "2 joint variables but 1 velocities"),
        ("qd1**2 + qdd1", "q1", "q1", "qd1", "already used"),
        ("qd1**2", "q1 +", "q1", "qd1", "not a formula"),
        ("qd1**2", "__import__('os')", "q1", "qd1", "cannot read"),
        ("qd1**2", "q1.real", "q1", "qd1", "cannot read"),
        ("qd1**2 < 1", "q1", "q1", "qd1", "cannot read"),
    ],
)
def test_bad_energies_are_clear_errors(K, P, q, qd, fragment):
    with pytest.raises(armkit.InputError, match=fragment):
        S.euler_lagrange(K, P, q.split(), qd.split())


@pytest.mark.parametrize(
    "bad",
    [object(), [1, 2], sp.Matrix([1]), sp.Eq(q1, 1), True, float("nan"), sp.oo, sp.I * q1, None],
)
def test_non_expressions_are_clear_errors(bad):
    with pytest.raises(armkit.InputError, match="euler_lagrange: K"):
        S.euler_lagrange(bad, 0, [q1], [qd1])


def test_symbols_that_are_not_symbols():
    with pytest.raises(armkit.InputError, match="expected a sympy Symbol"):
        S.euler_lagrange(qd1**2, 0, [q1 + 1], [qd1])
    with pytest.raises(armkit.InputError, match="is not a symbol name"):
        S.euler_lagrange(qd1**2, 0, ["1q"], [qd1])


monomials = st.tuples(st.integers(0, 3), st.integers(0, 3)).filter(lambda m: sum(m) != 2)


@given(m=monomials, c=st.integers(1, 9))
def test_any_term_not_quadratic_in_qd_is_refused(m, c):
    K = qd1**2 + qd2**2 + c * qd1 ** m[0] * qd2 ** m[1] * sp.cos(q1)
    with pytest.raises(armkit.InputError, match="quadratic in the velocities"):
        S.euler_lagrange(K, 0, [q1, q2], [qd1, qd2])


@given(k=st.integers(1, 4), c=st.integers(-5, 5).filter(bool))
def test_any_potential_with_velocities_is_refused(k, c):
    with pytest.raises(armkit.InputError, match="velocities"):
        S.euler_lagrange(qd1**2, q1 + c * qd1**k, [q1], [qd1])


@given(text=st.text(alphabet="qd12+-*/()^ .,x_'[]!=<", min_size=1, max_size=20))
def test_any_text_is_an_equation_or_a_clear_error(text):
    try:
        S.euler_lagrange(text, "0", ["q1"], ["qd1"])
    except armkit.InputError as e:
        assert "euler_lagrange" in str(e)
    except S.KineticEnergyWarning:  # pragma: no cover - warnings are not errors here
        pass
