"""armkit.symbolic kinematics: FK, the Jacobian column by column, det J, exact numbers,
symbolic parameters, every convention, against armkit's numeric kernels."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

import armkit
import armkit.symbolic as S
from conftest import random_chain
from symbolic_robots import builtin, general_chain, rel

q1, q2, q3 = sp.symbols("q1 q2 q3", real=True)


def rpr() -> S.SymbolicRobot:
    # the notes' RPR arm: (theta1, 0, 0, 0), (0, 10 + d2, 9, 90 deg) prismatic, (theta3, 0, 5, 0)
    return S.robot_from_dh([(0, 0, 0, 0), (0, 10, 9, sp.pi / 2), (0, 0, 5, 0)], joints="RPR")


def test_rpr_det_jv_is_the_textbook_form():
    det = S.jacobian_det(rpr())
    textbook = -5 * sp.sin(q3) * (9 + 5 * sp.cos(q3))
    assert sp.expand(det - textbook) == 0
    assert det == sp.factor(textbook)  # comes out factored: -5 (5 cos q3 + 9) sin q3
    zeros = dict(S.where_zero(det))
    assert zeros[sp.sin(q3)] == sp.FiniteSet(0, sp.pi)
    assert zeros[5 * sp.cos(q3) + 9] == sp.EmptySet  # |cos q3| <= 1: never


def planar_rpr() -> armkit.Robot:
    """An RPR arm whose motion lies in the plane z = 0.5: joint 2 slides along a
    horizontal axis, joints 1 and 3 turn about vertical ones."""
    return armkit.Robot.from_dh(
        [
            dict(joint="revolute", d=0.5, alpha=-np.pi / 2),
            dict(joint="prismatic", alpha=np.pi / 2),
            dict(joint="revolute", a=0.3),
        ],
        convention="standard",
        name="rpr-planar",
    )


def test_det_jv_of_an_arm_in_a_plane_is_zero_for_every_q():
    """Issue 21, item 1: the notes' det J_v of a 3-joint arm whose J_v has a zero row is 0
    for every q, and the result says which rows it took and why it vanishes (it took
    x, y, wz silently before, and gave -q2)."""
    det = S.jacobian_det(planar_rpr())
    assert det.value == 0 and det.identically_zero and det == 0
    assert det.rows == ("x", "y", "z") and det.block == "J_v" and det.chosen
    assert det.zero_rows == ("z",) and det.nonzero_rows == ("x", "y", "wz")
    assert str(det).startswith("det J_v = 0 for every q (row z of J is 0 at every q")
    assert 'rows="x,y,wz"' in det.explain()
    zeros = S.where_zero(det)
    assert zeros.everywhere and str(zeros) == "0 for every q"
    assert list(zeros) == [(0, sp.UniversalSet)]
    assert S.where_zero(0).everywhere  # any expression 0 for every q
    # numerically: J_v has rank 2 at every configuration
    for q in planar_rpr().random_q(5, seed=1):
        assert armkit.singularity(planar_rpr(), q, rows="position").rank == 2
    # the rows the user names: x, y and wz, the arm's planar task
    other = S.jacobian_det(planar_rpr(), rows="x,y,wz")
    assert other.rows == ("x", "y", "wz") and other.block == "J[x, y, wz]" and not other.chosen
    assert sp.expand(other.value + q2) == 0 and not other.identically_zero
    assert [str(f) for f, _ in S.where_zero(other)] == ["q2"]
    assert str(S.where_zero(other)) == "q2 = 0: q2 in {0}"


def test_a_joint_that_moves_none_of_the_rows_makes_the_determinant_zero():
    det = S.jacobian_det(planar_rpr(), rows="x,y,wz".replace("x", "z"))  # z, y, wz
    assert det.identically_zero and det.zero_rows == ("z",)
    # a turn about z, then a slide along z: the slide moves neither x nor y
    rp = S.robot_from_dh([(0, 0, 1, 0), (0, 0, 0, 0)], joints="RP")
    det = S.jacobian_det(rp, rows="x,y")
    assert det.identically_zero and det.zero_rows == () and det.zero_columns == (2,)
    assert det.why_zero() == "joint 2 moves none of these rows"


def test_the_default_block_is_named_and_the_determinant_behaves_as_its_value():
    det = S.jacobian_det(builtin("planar-2r"))
    assert det.rows == ("x", "y") and det.block == "J[x, y]" and det.chosen
    assert det == sp.sin(q2) and sp.expand(det - sp.sin(q2)) == 0 and det.subs(q2, 0) == 0
    assert (2 * det).equals(2 * sp.sin(q2)) and S.latex(det) == r"\sin{\left(q_{2} \right)}"
    assert str(det) == "det J[x, y] = sin(q2)"
    with pytest.raises(armkit.InputError, match="say which 5 of them"):
        S.jacobian_det(armkit.load("panda").replace(links=armkit.load("panda").links[:5]))


def test_rpr_from_a_numeric_robot_in_degrees_is_exact():
    robot = armkit.Robot.from_dh(
        [
            dict(joint="revolute"),
            dict(joint="prismatic", d=10.0, a=9.0, alpha=np.radians(90)),
            dict(joint="revolute", a=5.0),
        ],
        convention="standard",
    )
    det = S.jacobian_det(robot)
    assert det == sp.factor(-5 * sp.sin(q3) * (9 + 5 * sp.cos(q3)))
    T = S.fk(robot)
    assert not T.atoms(sp.Float)  # alpha = 90 degrees became pi/2: no 6e-17 left over
    assert T[2, 3] == q2 + 5 * sp.sin(q3) + 10


def test_exact_numbers():
    assert S.exact(np.radians(90)) == sp.pi / 2
    assert S.exact(np.radians(170)) == 17 * sp.pi / 18
    assert S.exact(1 / 12) == sp.Rational(1, 12)
    assert S.exact(4.25 * 1.0**2 / 12) == sp.Rational(17, 48)
    assert S.exact(0.5) == sp.Rational(1, 2)
    assert S.exact(np.cos(np.pi / 4), ulps=4) == sp.sqrt(2) / 2
    assert S.exact(-3.0) == -3
    for x in (0.4318, 9.81, 0.1, 1e-3):
        assert isinstance(S.exact(x), sp.Float) and float(S.exact(x)) == x
    assert S.exact(6.123233995736766e-17, ulps=4) == 0  # cos(pi/2) in a transform
    assert S.exact(6.123233995736766e-17) != 0  # ... but a link's number is kept


def test_textbook_forms_of_planar_and_puma_kinematics():
    J = S.jacobian(builtin("planar-2r"))
    assert J[0, 0] == -sp.sin(q1) - sp.sin(q1 + q2)  # angles of parallel axes add
    assert J[1, 1] == sp.cos(q1 + q2)
    T = S.fk(builtin("puma560"))
    assert T[2, 3].has(sp.sin(q2 + q3)) and T[2, 3].has(sp.cos(q2 + q3))  # s23, c23
    assert sp.count_ops(T[2, 3]) <= 12


def test_simplified_kinematics_still_equal_the_kernels():
    # as derived, every built-in robot's: test_symbolic_dynamics.py
    for name in ("stanford", "ur5", "scara"):
        robot = builtin(name)
        f = S.lambdify([S.fk(robot), S.jacobian(robot)])
        for q in robot.random_q(2, seed=2):
            Tq, Jq = f(q)
            assert rel(Tq, armkit.fk(robot, q)) < 1e-12
            assert rel(Jq, armkit.jacobian(robot, q)) < 1e-12


@pytest.mark.parametrize(
    "link, point, frame",
    [
        (None, None, "ee"),
        (3, [0.1, -0.2, 0.3], "world"),
        ("wrist1", [0, 0, 0.1], "local"),
        (2, None, "ee"),
        (None, [0.01, 0.02, 0.03], "local"),
    ],
)
def test_jacobian_of_any_point_in_any_axes(link, point, frame):
    robot = builtin("stanford")
    J = S.jacobian(robot, link, point, frame, simplify=False)
    f = S.lambdify(J, robot, backend="python")  # q of all 6 joints (J of link 3 has 3)
    for q in robot.random_q(2, seed=3):
        want = armkit.jacobian(robot, q, link=link, point=point, frame=frame)
        assert rel(f(q), want) < 1e-12


@pytest.mark.parametrize(
    "make",
    [
        lambda: general_chain(5),
        lambda: random_chain(12, 5, "modified"),
        lambda: random_chain(11, 5, "standard"),
    ],
)
def test_general_and_modified_chains_with_base_and_tool(make):
    robot = make()
    f = S.lambdify(
        [S.fk(robot, simplify=False), S.jacobian(robot, 2, [0.1, 0, 0.2], simplify=False)],
        backend="python",
    )
    for q in robot.random_q(3, seed=4):
        Tq, Jq = f(q)
        assert rel(Tq, armkit.fk(robot, q)) < 1e-12
        assert rel(Jq, armkit.jacobian(robot, q, link=2, point=[0.1, 0, 0.2])) < 1e-12


def test_symbolic_parameters_and_their_values():
    robot = builtin("planar-2r")
    T = S.fk(robot, parameters="symbolic")
    a1, a2 = sp.symbols("a1 a2", real=True)
    assert sp.expand(T[0, 3] - (a1 * sp.cos(q1) + a2 * sp.cos(q1 + q2))) == 0
    values = S.parameter_values(robot)
    assert values[a1] == 1.0 and values[sp.Symbol("m2", positive=True)] == 1.0
    assert values[sp.Symbol("g", positive=True)] == 9.81
    puma = builtin("puma560")
    Tp = S.fk(puma, parameters="symbolic")
    names = {s.name for s in Tp.free_symbols}
    assert {"a2", "a3", "d3", "d4", "alpha1"} <= names  # nonzero DH entries are symbols
    assert "a1" not in names  # a zero one stays 0
    f = S.lambdify(Tp, values=S.parameter_values(puma))
    for q in puma.random_q(2, seed=5):
        assert rel(f(q), armkit.fk(puma, q)) < 1e-12
    assert {"a0", "alpha0", "d1"} & {
        s.name for s in S.fk(builtin("panda"), parameters="symbolic").free_symbols
    }


def test_robot_from_dh_with_sympy_entries():
    l1 = sp.Symbol("l1", positive=True)
    l2 = sp.Symbol("l2", real=True)  # what the text "l2" is read as
    arm = S.robot_from_dh([{"a": l1}, {"a": "l2"}])  # text is read by the restricted parser
    J = S.jacobian(arm)
    assert sp.expand(J[0, 0] + l1 * sp.sin(q1) + l2 * sp.sin(q1 + q2)) == 0
    craig = S.robot_from_dh([(0, 0, "d1", 0), (l1, -sp.pi / 2, 0, 0)], convention="modified")
    T = S.fk(craig)
    assert sp.simplify(T[2, 3] - sp.Symbol("d1", real=True)) == 0


def test_jacobian_of_the_simple_case():
    l1, l2 = sp.symbols("l1 l2")
    a, b = sp.symbols("q1 q2")  # plain symbols: the same q1, q2 by name
    f = [l1 * sp.cos(a) + l2 * sp.cos(a + b), l1 * sp.sin(a) + l2 * sp.sin(a + b)]
    J = S.jacobian_of(f, [a, b])
    assert sp.simplify(J[0, 1] + l2 * sp.sin(a + b)) == 0
    arm = S.robot_from_dh([{"a": l1}, {"a": l2}])
    Jg = S.jacobian(arm)[:2, :]
    assert S.compare(J, Jg).equal  # the simple case = rows vx, vy of the geometric J
    assert S.jacobian_of("q1**2*q2", "q1 q2".split()) == sp.Matrix([[2 * q1 * q2, q1**2]])


@pytest.mark.parametrize(
    "call, fragment",
    [
        (lambda: S.jacobian(builtin("planar-2r"), link=5), "between 1 and 2"),
        (lambda: S.jacobian(builtin("planar-2r"), frame="tool"), "frame must be one of"),
        (lambda: S.jacobian(builtin("planar-2r"), point=[1, 2]), "3 entries"),
        (lambda: S.jacobian_det(builtin("planar-2r"), rows="x,y,z"), "square"),
        (lambda: S.jacobian_det(builtin("planar-2r"), rows="x,q"), "rows are named"),
        (lambda: S.fk(builtin("planar-2r"), parameters="some"), "'numeric' or 'symbolic'"),
        (lambda: S.fk(builtin("planar-2r"), simplify="yes"), "simplify must be"),
        (lambda: S.fk("planar-2r"), "armkit.Robot"),
        (lambda: S.jacobian_of(["q1", "import os"], ["q1"]), "not a formula"),
        (lambda: S.jacobian_of([object()], ["q1"]), "expected a number"),
        (lambda: S.jacobian_of(["q1"], ["q1", "q1"]), "repeated"),
    ],
)
def test_mistakes_are_clear_errors(call, fragment):
    with pytest.raises(armkit.InputError, match=fragment):
        call()


def test_import_armkit_does_not_import_sympy():
    code = (
        "import armkit, sys; assert 'sympy' not in sys.modules; armkit.symbolic.fk; "
        "assert 'sympy' in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
