"""armkit.symbolic models: joint symbols, robots from tables of expressions, what a table
may not contain (joint-symbol names, non-expressions), printing."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

import armkit
import armkit.symbolic as S
from symbolic_robots import builtin


def test_joint_symbols():
    q, qd, qdd = S.joint_symbols(builtin("puma560"))
    assert [s.name for s in q] == [f"q{i}" for i in range(1, 7)]
    assert qd[0] == sp.Symbol("qd1", real=True) and qdd[5].name == "qdd6"
    assert S.joint_symbols(2).q == (sp.Symbol("q1", real=True), sp.Symbol("q2", real=True))
    with pytest.raises(armkit.InputError, match="number of joints"):
        S.joint_symbols(0)


def test_fk_all_and_cse():
    frames = S.fk_all(builtin("planar-2r"))
    q1, q2 = S.joint_symbols(2).q
    assert len(frames) == 3 and frames[0] == sp.eye(4)
    assert frames[2][0, 3] == sp.cos(q1) + sp.cos(q1 + q2)
    eom = S.equations_of_motion(builtin("cylindrical"), simplify=False)
    repl, (D, C, g) = eom.cse()
    assert D.shape == (3, 3) and C.shape == (3, 3) and g.shape == (3, 1) and len(repl) >= 5
    # substituting the replacements back (last first) gives D again
    d33 = D[2, 2]
    for s, e in reversed(repl):
        d33 = d33.xreplace({s: e})
    assert not d33.free_symbols & {s for s, _ in repl}
    assert S.compare(d33, eom.D[2, 2]).equal


def test_latex_names_and_reprs():
    q1, qd1, qdd1 = sp.symbols("q1 qd1 qdd1", real=True)
    I1zz, c2x = sp.symbols("I1zz c2x")
    tex = S.latex(I1zz * qdd1 + c2x * qd1**2 * sp.sin(q1))
    assert r"I_{1,zz}" in tex and r"\dot{q}_{1}^{2}" in tex and r"\ddot{q}_{1}" in tex
    assert r"c_{2,x}" in tex
    assert S.latex(sp.Matrix([[q1]])).startswith(r"\begin{bmatrix}")
    text = repr(S.symbolic_robot(builtin("planar-2r"), "symbolic"))
    assert "theta = q1, d = 0, a = a1, alpha = 0" in text and "parameters: a1 = 1" in text


def test_robot_from_dh_checks_what_it_is_given():
    l1 = sp.Symbol("l1", positive=True)
    arm = S.robot_from_dh([{"a": l1, "mass": "m", "com": [0, 0, 0], "inertia": [1, 2, 2, 0, 0, 0]}])
    assert arm.links[0].inertia == sp.diag(1, 2, 2) and arm.masses == (sp.Symbol("m", real=True),)
    cases = [
        ([(0, 0, 0)], "4 entries"),
        ([{"alpha": 0, "lenght": 1}], "unknown field"),
        ([{"mass": -1}], "mass must be >= 0"),
        ([{"com": [1, 0, 0]}], "without a mass"),
        ([{"mass": 1, "inertia": [[1, 2, 0], [3, 1, 0], [0, 0, 1]]}], "symmetric"),
        ([{"mass": 1, "inertia": [1, 2]}], "3 principal moments"),
        ([{"mass": 1, "com": [0, 0]}], "expected 3 entries"),
        ([{"a": object()}], "expected a number"),
        ([{"a": [1, 2]}], "expected a number"),
        ([{"a": "l1 +"}], "not a formula"),
        ([{"a": "__import__('os').system('true')"}], "cannot read"),
        ([{"joint": "spherical"}], "'revolute' or 'prismatic'"),
        ([], "at least one row"),
    ]
    for rows, fragment in cases:
        with pytest.raises((armkit.InputError, armkit.ModelError), match=fragment):
            S.robot_from_dh(rows)
    with pytest.raises(armkit.InputError, match="joint types for 1 rows"):
        S.robot_from_dh([{}], joints="RP")
    with pytest.raises(armkit.InputError, match="the last row must be"):
        S.robot_from_dh([{}], base=sp.ones(4, 4))
    with pytest.raises(armkit.InputError, match="expected 3 entries"):
        S.robot_from_dh([{}], gravity=[0, 9.81])
    with pytest.raises(armkit.InputError, match="already a SymbolicRobot"):
        S.fk(arm, parameters="symbolic")


@given(
    name=st.sampled_from(["q", "qd", "qdd"]),
    k=st.integers(1, 12),
    field=st.sampled_from(["a", "alpha", "d", "theta"]),
)
def test_a_table_that_names_a_joint_symbol_is_refused(name, k, field):
    entry = sp.Symbol(f"{name}{k}") + 1  # the user's own q1 clashes with armkit's by name
    with pytest.raises(armkit.InputError, match="name of an armkit joint symbol"):
        S.robot_from_dh([{field: entry}])
    with pytest.raises(armkit.InputError, match="name of an armkit joint symbol"):
        S.robot_from_dh([{"mass": 1, "com": [0, 0, f"2*{name}{k}"]}])


@given(text=st.text(alphabet="l1+-*/()a. pisnco_[]{}'\"", min_size=1, max_size=16))
def test_any_text_entry_is_read_or_refused_clearly(text):
    try:
        S.robot_from_dh([{"a": text}])
    except armkit.InputError as e:
        assert "row 1, a" in str(e)


# ------------------------------------ issue 21, item 5: symbolic and numeric robots meet
def textbook_elbow():
    l1, l2, lc1, lc2, m1, m2, I1, I2, g = sp.symbols("l1 l2 lc1 lc2 m1 m2 I1 I2 g", positive=True)
    return S.robot_from_dh(
        [
            dict(a=l1, mass=m1, com=[lc1 - l1, 0, 0], inertia=[0, I1, I1]),
            dict(a=l2, mass=m2, com=[lc2 - l2, 0, 0], inertia=[0, I2, I2]),
        ],
        gravity=[0, -g, 0],
        name="elbow",
    )


ELBOW_VALUES = {"l1": 1.0, "l2": 0.8, "lc1": 0.45, "lc2": 0.3, "m1": 2.0, "m2": 1.5,
                "I1": 0.2, "I2": 0.1, "g": 9.81}  # fmt: skip


def test_a_symbolic_robot_becomes_a_numeric_one_to_simulate():
    """to_robot(values): the arm of the formulas, with numbers, is an armkit.Robot whose
    kernels agree with the formulas; values matched by name (a plain Symbol, a string)."""
    arm = textbook_elbow()
    given = {sp.Symbol(k) if k.startswith("l") else k: v for k, v in ELBOW_VALUES.items()}
    robot = arm.to_robot(given)
    assert isinstance(robot, armkit.Robot) and robot.name == "elbow" and robot.n == 2
    np.testing.assert_array_equal(robot.gravity, [0, -9.81, 0])
    assert robot.links[0].com.tolist() == [0.45 - 1.0, 0, 0] and robot.links[1].a == 0.8
    eom = S.equations_of_motion(arm)
    f = S.lambdify(eom, values=ELBOW_VALUES)
    for q, qd in zip(robot.random_q(3, seed=4), robot.random_q(3, seed=5), strict=True):
        D, C, g = f(q, qd)
        np.testing.assert_allclose(armkit.mass_matrix(robot, q), D, rtol=1e-12)
        np.testing.assert_allclose(armkit.gravity_torques(robot, q), g, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(armkit.coriolis_matrix(robot, q, qd), C, atol=1e-12)
    with pytest.raises(armkit.InputError, match=r"give a number for I1, I2, g"):
        arm.to_robot({"l1": 1.0})
    with pytest.raises(armkit.InputError, match=r"'c1x' is not a parameter of the model"):
        arm.to_robot({**ELBOW_VALUES, "c1x": 1.0})


@pytest.mark.parametrize("name", armkit.robots.names())
def test_a_robot_and_its_symbolic_model_go_there_and_back(name):
    robot = armkit.load(name)
    for parameters in ("numeric", "symbolic"):
        back = robot.to_symbolic(parameters).to_robot()
        assert back == robot  # limits, friction, inertias: the same robot
    assert robot.to_symbolic() is S.symbolic_robot(robot)


def test_a_plain_symbol_of_the_same_name_is_armkits():
    """A user's sympy.Symbol("lc1") (no assumptions) is armkit's lc1 (positive) in
    subs-style helpers; a name the expression does not use is an error, never ignored."""
    robot = armkit.load("planar-2r")
    eom = S.equations_of_motion(robot, parameters="symbolic")
    lc1 = sp.Symbol("lc1")
    assert lc1 not in eom.D.free_symbols  # sympy's own subs would do nothing
    assert lc1 not in eom.subs({lc1: 0.5}).D.free_symbols
    assert "lc1" not in {s.name for s in eom.subs({lc1: 0.5}).D.free_symbols}
    D = S.subs(eom.D, {"lc1": sp.Rational(1, 2), sp.Symbol("m1"): 1})
    assert {s.name for s in D.free_symbols} == {"I1", "I2", "a1", "lc2", "m2", "q2"}
    with pytest.raises(armkit.InputError, match="'c1x' is not a symbol of the expression"):
        eom.subs({"c1x": 0.5})
    with pytest.raises(armkit.InputError, match="'c1x' is not a symbol"):
        S.subs(eom.D, {sp.Symbol("c1x"): 0.5})
    numbers = S.subs(eom.D, {k.name: v for k, v in S.parameter_values(robot).items()})
    assert S.compare(numbers, S.mass_matrix(robot)).equal


def test_lambdify_takes_one_array_for_the_joint_symbols():
    """Issue 21, item 7: lambdify(expr, args=arm.q) then f(q), as f(q1, q2, q3)."""
    arm = S.symbolic_robot(armkit.load("planar-3r"))
    f = S.lambdify(S.jacobian(arm), args=arm.q)
    q = np.array([0.1, -0.4, 0.7])
    np.testing.assert_allclose(f(q), armkit.jacobian(armkit.load("planar-3r"), q), atol=1e-12)
    np.testing.assert_array_equal(f(q), f(*q))
    assert f(np.stack([q, 2 * q])).shape == (2, 6, 3)
    with pytest.raises(armkit.InputError, match=r"q1, q2, q3\), or one array of 3; got 1"):
        f([1.0, 2.0])
