"""armkit.symbolic dynamics: Spong's closed forms exactly, every quantity of every
built-in robot against the numeric kernels, the identities."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import armkit
import armkit.symbolic as S
from conftest import random_chain
from symbolic_robots import builtin, general_chain, rel

q1, q2 = sp.symbols("q1 q2", real=True)
qd1, qd2 = sp.symbols("qd1 qd2", real=True)


def spong(l1, lc1, lc2, m1, m2, I1, I2, g):
    """Spong, Hutchinson & Vidyasagar, the two-link planar elbow arm: D, C, g."""
    d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * sp.cos(q2)) + I1 + I2
    d12 = m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + I2
    d22 = m2 * lc2**2 + I2
    h = -m2 * l1 * lc2 * sp.sin(q2)
    C = sp.Matrix([[h * qd2, h * qd2 + h * qd1], [-h * qd1, 0]])
    phi1 = (m1 * lc1 + m2 * l1) * g * sp.cos(q1) + m2 * lc2 * g * sp.cos(q1 + q2)
    phi2 = m2 * lc2 * g * sp.cos(q1 + q2)
    return sp.Matrix([[d11, d12], [d12, d22]]), C, sp.Matrix([phi1, phi2])


def is_zero(M: sp.MatrixBase) -> bool:
    return all(sp.simplify(x) == 0 for x in M)


def test_spong_elbow_arm_with_its_own_symbols():
    l1, l2, lc1, lc2, m1, m2, I1, I2, g = sp.symbols("l1 l2 lc1 lc2 m1 m2 I1 I2 g", positive=True)
    arm = S.robot_from_dh(
        [
            dict(a=l1, mass=m1, com=[lc1 - l1, 0, 0], inertia=[0, I1, I1]),
            dict(a=l2, mass=m2, com=[lc2 - l2, 0, 0], inertia=[0, I2, I2]),
        ],
        gravity=[0, -g, 0],
    )
    eom = S.equations_of_motion(arm)
    D, C, G = spong(l1, lc1, lc2, m1, m2, I1, I2, g)
    assert is_zero(eom.D - D) and is_zero(eom.C - C) and is_zero(eom.g - G)
    # and D comes out in the textbook's form: collected on the masses, no longer than it
    assert eom.D[0, 0] == sp.collect(sp.expand(D[0, 0]), [m1, m2])
    assert sp.count_ops(eom.D) <= sp.count_ops(D)
    c = S.christoffel(arm)
    h = -m2 * l1 * lc2 * sp.sin(q2)
    for (i, j, k), want in {
        (0, 1, 0): h,
        (1, 0, 0): h,
        (1, 1, 0): h,
        (0, 0, 1): -h,
        (0, 0, 0): 0,
        (1, 1, 1): 0,
        (0, 1, 1): 0,
    }.items():
        assert sp.simplify(c[i, j, k] - want) == 0, (i, j, k)


def test_spong_elbow_arm_numeric_is_exact():
    eom = S.equations_of_motion(builtin("planar-2r"))
    half, third = sp.Rational(1, 2), sp.Rational(1, 3)
    assert eom.D == sp.Matrix(
        [
            [sp.Rational(5, 3) + sp.cos(q2), third + half * sp.cos(q2)],
            [third + half * sp.cos(q2), third],
        ]
    )
    D, C, G = spong(1, half, half, 1, 1, sp.Rational(1, 12), sp.Rational(1, 12), sp.Float(9.81))
    assert is_zero(eom.D - D) and is_zero(eom.C - C) and is_zero(eom.g - G)


def test_spong_elbow_arm_with_symbolic_parameters():
    """Issue 21, item 5: the textbook's names. The file's centres of mass are at -l/2 in
    frame {i} (its far end): armkit names the distance from joint i ``lc_i = a_i + c_ix``
    and the moment about the joint axis ``I_i``, so D, C, g come out as Spong writes them."""
    robot = builtin("planar-2r")
    eom = S.equations_of_motion(robot, parameters="symbolic")
    p = {s.name: s for s in S.parameter_values(robot)}
    assert {"lc1", "lc2", "I1", "I2", "a1", "m1", "m2", "g"} <= set(p) and "c1x" not in p
    D, C, G = spong(p["a1"], p["lc1"], p["lc2"], p["m1"], p["m2"], p["I1"], p["I2"], p["g"])
    assert is_zero(eom.D - D) and is_zero(eom.C - C) and is_zero(eom.g - G)
    assert not (eom.D.free_symbols & {p["a2"]})  # a2 cancels: lc2 says it all
    values = S.parameter_values(robot)
    assert values[p["I1"]] == pytest.approx(1 / 12) and values[p["lc1"]] == 0.5
    assert S.latex(p["lc1"]) == r"\ell_{c1}"


@pytest.mark.parametrize("name", armkit.robots.names())
def test_every_quantity_equals_the_kernels(name):
    """FK, J, D, c_ijk, C, g, K and P of every built-in robot, as derived (simplify=False;
    the simplified forms are checked on the arms they simplify), compiled together."""
    robot = builtin(name)
    outputs = [S.fk(robot, simplify=False), S.jacobian(robot, simplify=False)]
    if robot.has_inertia:
        outputs += [
            S.mass_matrix(robot, simplify=False),
            S.christoffel(robot, simplify=False),
            S.coriolis_matrix(robot, simplify=False),
            S.gravity_torques(robot, simplify=False),
            S.kinetic_energy(robot, simplify=False),
            S.potential_energy(robot, simplify=False),
        ]
    f = S.lambdify(outputs, robot, backend="python")
    rng = np.random.default_rng(7)
    for q in robot.random_q(3, seed=rng):
        qd = rng.normal(size=robot.n)
        T, J, *dyn = f(q, qd) if robot.has_inertia else f(q)
        assert rel(T, armkit.fk(robot, q)) < 1e-12
        assert rel(J, armkit.jacobian(robot, q)) < 1e-12
        if not dyn:
            continue
        D, c, C, g, K, P = dyn
        assert rel(D, armkit.mass_matrix(robot, q)) < 1e-12
        assert rel(c, armkit.christoffel(robot, q)) < 1e-12
        assert rel(C, armkit.coriolis_matrix(robot, q, qd)) < 1e-12
        assert rel(g[:, 0], armkit.gravity_torques(robot, q)) < 1e-12
        assert rel(K, armkit.kinetic_energy(robot, q, qd)) < 1e-12
        assert rel(P, armkit.potential_energy(robot, q)) < 1e-12


# a 3-joint chain is simplified ("auto"), a 4-joint one is not: both paths, on geometry
# that is neither planar nor exact
CHAINS = {
    "modified-3": lambda: random_chain(12, 3, "modified"),
    "general-4": lambda: general_chain(5),
}


@pytest.mark.parametrize("name", CHAINS)
def test_random_chains_with_base_tool_and_armature(name):
    robot = CHAINS[name]()
    outputs = [
        S.mass_matrix(robot),
        S.christoffel(robot),
        S.coriolis_matrix(robot),
        S.gravity_torques(robot),
        S.kinetic_energy(robot),
        S.potential_energy(robot),
    ]
    f = S.lambdify(outputs, robot)
    rng = np.random.default_rng(8)
    for q in robot.random_q(2, seed=rng):
        qd = rng.normal(size=robot.n)
        D, c, C, g, K, P = f(q, qd)
        assert rel(D, armkit.mass_matrix(robot, q)) < 1e-12
        assert rel(c, armkit.christoffel(robot, q)) < 1e-12
        assert rel(C, armkit.coriolis_matrix(robot, q, qd)) < 1e-12
        assert rel(g[:, 0], armkit.gravity_torques(robot, q)) < 1e-12
        assert rel(K, armkit.kinetic_energy(robot, q, qd)) < 1e-12
        assert rel(P, armkit.potential_energy(robot, q)) < 1e-12


def evaluate(exprs: list, values: dict) -> list[float]:
    """The expressions at numbers, through their common subexpressions (each small)."""
    repl, reduced = S.cse(exprs)
    values = dict(values)
    for s, e in repl:
        values[s] = sp.Float(e.xreplace(values))
    return [float(e.xreplace(values)) for e in reduced]


def test_written_out_expressions_equal_the_kernels():
    # lambdify compiles the tape a robot's results were written out from; here the written-
    # out expressions themselves are evaluated
    robot = builtin("stanford")
    D, C, g = (
        S.mass_matrix(robot, simplify=False),
        S.coriolis_matrix(robot, simplify=False),
        S.gravity_torques(robot, simplify=False),
    )
    q, qd = S.joint_symbols(robot).q, S.joint_symbols(robot).qd
    qv, qdv = robot.random_q(seed=9), np.linspace(-1, 1, 6)
    at = dict(zip(q, map(sp.Float, qv), strict=True)) | dict(
        zip(qd, map(sp.Float, qdv), strict=True)
    )
    got = evaluate([*D, *C, *g], at)
    assert rel(np.reshape(got[:36], (6, 6)), armkit.mass_matrix(robot, qv)) < 1e-12
    assert rel(np.reshape(got[36:72], (6, 6)), armkit.coriolis_matrix(robot, qv, qdv)) < 1e-12
    assert rel(got[72:], armkit.gravity_torques(robot, qv)) < 1e-12


def test_equations_of_motion_compiled_equal_inverse_dynamics():
    robot = builtin("stanford")  # prismatic boom; friction left out, as D qdd + C qd + g has none
    f = S.lambdify(S.equations_of_motion(robot))  # checked against the kernels when made
    Q = robot.random_q(4, seed=3)
    QD = np.random.default_rng(4).normal(size=(4, robot.n))
    QDD = np.random.default_rng(5).normal(size=(4, robot.n))
    tau = f.tau(Q, QD, QDD)
    assert rel(tau, armkit.inverse_dynamics(robot, Q, QD, QDD, friction=False)) < 1e-12


def test_armature_and_no_armature():
    robot = builtin("puma560")
    D = S.mass_matrix(robot)
    D0 = S.mass_matrix(robot, armature=False)
    diff = [float(x) for x in sp.Matrix(D - D0).diagonal()]
    assert diff == pytest.approx([lk.armature for lk in robot.links], rel=1e-15)
    Ia = sp.Symbol("Ia", positive=True)
    arm = S.robot_from_dh([dict(a=1, mass=1, armature=Ia)])
    assert sp.expand(S.mass_matrix(arm)[0, 0] - (1 + Ia)) == 0


def test_the_identities_hold_symbolically():
    robot = builtin("planar-2r")
    eom = S.equations_of_motion(robot, parameters="symbolic")
    Ddot = sp.Matrix(
        2,
        2,
        lambda i, j: sum(sp.diff(eom.D[i, j], q) * qd for q, qd in zip(eom.q, eom.qd, strict=True)),
    )
    N = Ddot - 2 * eom.C
    assert S.simplify(N + N.T) == sp.zeros(2, 2)  # dD/dt - 2C is skew-symmetric
    P = S.potential_energy(robot, parameters="symbolic")
    g = sp.Matrix([sp.diff(P, q) for q in eom.q])
    assert S.simplify(g - eom.g) == sp.zeros(2, 1)  # g = dP/dq
    K = S.kinetic_energy(robot, parameters="symbolic")
    qd = sp.Matrix(eom.qd)
    assert S.simplify(sp.Matrix([K - (qd.T * eom.D * qd)[0] / 2])) == sp.zeros(1, 1)
    assert S.compare(eom.christoffel(), S.christoffel(robot, parameters="symbolic")).equal


def test_potential_energy_sign_and_lagrangian():
    robot = builtin("planar-2r")  # gravity -y; links of 1 kg with centres at 0.5 and 1.5 up
    P = S.potential_energy(robot)
    assert float(P.subs({q1: sp.pi / 2, q2: 0})) == pytest.approx(9.81 * (0.5 + 1.5))
    L = S.lagrangian(robot)
    K = S.kinetic_energy(robot)
    assert S.simplify(sp.Matrix([L - (K - P)])) == sp.zeros(1, 1)


def test_planar_three_link_arm_comes_out_simplified():
    robot = builtin("planar-3r")
    eom = S.equations_of_motion(robot)
    q3 = sp.Symbol("q3", real=True)
    assert eom.g[2].free_symbols == {q1, q2, q3} and eom.g[2].func is sp.Mul  # one cos(q123)
    assert eom.g[2].has(sp.cos(q1 + q2 + q3))
    assert sp.count_ops(eom.D) < 80 and sp.count_ops(eom.C) < 150
    f = S.lambdify(eom, backend="python")
    q, qd = robot.random_q(seed=1), np.array([0.3, -1.0, 2.0])
    D, C, g = f(q, qd)
    assert rel(D, armkit.mass_matrix(robot, q)) < 1e-12
    assert rel(C, armkit.coriolis_matrix(robot, q, qd)) < 1e-12
    assert rel(g, armkit.gravity_torques(robot, q)) < 1e-12


def test_explain_and_latex_show_the_notes_steps():
    eom = S.equations_of_motion(builtin("planar-2r"))
    text = eom.explain()
    assert "d/dt dL/dqd_k - dL/dq_k = tau_k" in text
    assert "dL/dqd1 = " in text and "d/dt dL/dqd2 = " in text and "dL/dq1 = " in text
    assert "c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k)" in text
    tex = eom.latex()
    assert r"\ddot{q}_{1}" in tex and r"&= \tau_{2}" in tex and r"\begin{bmatrix}" in tex
    assert eom._repr_latex_().startswith("$$")
    eqs = eom.equations()
    assert eqs[1].rhs == sp.Symbol("tau2", real=True)


def test_dynamics_needs_inertia():
    with pytest.raises(armkit.ModelError, match="inertial parameters of every link"):
        S.mass_matrix(builtin("scara"))
