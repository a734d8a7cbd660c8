"""The symbolic regressor (armkit.symbolic.regressor) equals the compiled one, and the
planar 2R's base parameters worked out by hand hold in symbols."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import armkit
from armkit.identification import parameter_names
from armkit.symbolic import joint_symbols
from armkit.symbolic.regressor import regressor as symbolic_regressor


def rpr() -> armkit.Robot:
    """An RPR arm: a vertical revolute joint, a slide across it, a wrist joint."""
    return armkit.Robot.from_dh(
        [dict(joint="revolute", d=0.4, alpha=-np.pi / 2),
         dict(joint="prismatic", d=0.2, alpha=np.pi / 2, theta=np.pi / 2),
         dict(joint="revolute", a=0.3)],
        convention="standard", name="rpr",
    )  # fmt: skip


@pytest.mark.parametrize("make", [lambda: armkit.load("planar-2r"), rpr], ids=["2R", "RPR"])
def test_the_symbolic_regressor_is_the_numeric_one(make):
    robot = make()
    Y, pi = symbolic_regressor(robot)
    assert Y.shape == (robot.n, 10 * robot.n)
    assert tuple(str(s) for s in pi) == parameter_names(robot.n)
    q, qd, qdd = joint_symbols(robot)
    f = sp.lambdify([*q, *qd, *qdd], Y, "numpy")
    rng = np.random.default_rng(4)
    for _ in range(5):
        x = rng.normal(size=3 * robot.n)
        numeric = armkit.regressor(robot, x[: robot.n], x[robot.n : 2 * robot.n], x[2 * robot.n :])
        np.testing.assert_allclose(np.array(f(*x), dtype=float), numeric, rtol=0, atol=1e-12)


def test_planar_2r_base_parameters_by_hand_in_symbols():
    """tau = Y pi = Y_b beta with beta the hand-worked combinations (tests/test_identify.py:
    I1_zz - a1^2 (m1 + m2), mc1_x + a1 (m1 + m2), mc1_y, I2_zz - a2^2 m2, mc2_x + a2 m2,
    mc2_y; the planar-2r file has a1 = a2 = 1), exactly, at every q, qd, qdd."""
    robot = armkit.load("planar-2r")
    Y, pi = symbolic_regressor(robot)
    p = dict(zip([str(s) for s in pi], pi, strict=True))
    col = {k: i for i, k in enumerate(p)}
    beta = {
        "I1_zz": p["I1_zz"] - (p["m1"] + p["m2"]),
        "mc1_x": p["mc1_x"] + p["m1"] + p["m2"],
        "mc1_y": p["mc1_y"],
        "I2_zz": p["I2_zz"] - p["m2"],
        "mc2_x": p["mc2_x"] + p["m2"],
        "mc2_y": p["mc2_y"],
    }
    by_base = sum((Y[:, col[k]] * b for k, b in beta.items()), sp.zeros(2, 1))
    difference = sp.expand(Y * sp.Matrix(pi) - by_base)
    assert difference == sp.zeros(2, 1)


def test_a_vertical_rpr_base_parameters_by_hand_in_symbols():
    """The vertical RPR of tests/test_identify.py: tau = Y_b beta with its hand-worked
    base parameters, exactly."""
    from test_identify import vertical_rpr

    a1, a3 = sp.Rational(1, 2), sp.Rational(1, 4)
    robot = vertical_rpr(0.5, 0.3, 0.25)
    Y, pi = symbolic_regressor(robot)
    p = dict(zip([str(s) for s in pi], pi, strict=True))
    col = {k: i for i, k in enumerate(p)}
    beta = {
        "I1_zz": p["I1_zz"] + 2 * a1 * p["mc1_x"] + a1**2 * p["m1"] + p["I2_zz"]
        + 2 * a1 * p["mc2_x"],
        "m2": p["m2"] + p["m3"],
        "I3_zz": p["I3_zz"] - a3**2 * p["m3"],
        "mc3_x": p["mc3_x"] + a3 * p["m3"],
        "mc3_y": p["mc3_y"],
    }  # fmt: skip
    by_base = sum((Y[:, col[k]] * b for k, b in beta.items()), sp.zeros(3, 1))
    assert sp.expand(Y * sp.Matrix(pi) - by_base) == sp.zeros(3, 1)
