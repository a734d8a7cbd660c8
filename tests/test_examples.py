"""Every script in examples/ runs, checks itself (they assert), and says what the notes say;
the course problems' answers are checked against hand computations here."""

from __future__ import annotations

import functools
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

EXPECTED = {
    "s1_simple_case_jacobian.py": [
        "rows vx, vy of armkit.jacobian(planar-2r) agree",
        "= column 2 of J",
    ],
    "s1_1_square_jacobian.py": [
        "method inverse, exact True",
        "J is invertible only if its columns are independent",
    ],
    "s1_2_tall_jacobian.py": [
        "method left_pinv, exact True",
        "is NOT a solution",
        "the least-squares answer: the best there is, but not a solution",
    ],
    "s1_3_fat_jacobian.py": ["minimum-norm solution", "|qdot| = 0.", "the smallest"],
    "s2_angular_velocity.py": ["v = omega x p", "omega seen from a body frame"],
    "s3_jacobian_column_by_column.py": ["important fact holds"],
    "s5_dynamics_planar_2r.py": [
        "Christoffel symbols c_ijk",
        "d/dt dL/dqd - dL/dq",
        "all agree with Spong's closed forms",
    ],
    "s5_simulate_free_swing.py": [
        "armkit's q(t) agrees with the textbook's equations",
        "energy is conserved in free motion",
        "rk4 at dt = 1 ms",
    ],
    "s5_identify.py": [
        "the identified model predicts the held-out torques within 2x the measurement noise",
        "52 base parameters of 78",
        "the identified robot loads with strict=True",
        "identify_prediction.png",
    ],
    "s5_pd_control.py": [
        "the steady-state error of PD is g(q) / Kp",
        "the closed loop is the linear ODE e'' + Kd e' + Kp e = 0",
        "with |tau| <= 20 N m",
    ],
    "pictures.py": [
        "its semi-axes are the singular values of J_v",
        "the velocity ellipse collapses to a segment, the force ellipse is unbounded",
        "31 frames of the hand moving",
    ],
    "s1_planar_rpr_determinant.py": [
        "det J_v (rows x, y, z) = 0 for every q: row z of J is 0 at every q",
        "where_zero: 0 for every q",
        "det J[x, y, wz] = -q2",
        "rank of rows x, y, wz = 2 of 3",
    ],
    "s4_vertical_arm_massless_links.py": [
        "with the default gravity: tau = [0. 0. 0.] N m, and armkit says:",
        "ModelWarning: robot 'vertical 3R': its gravity is the default [0, 0, -9.81]",
        "robot.replace(gravity=[0, -9.81, 0])",
        "payload_capacity takes them as massless",
    ],
    "s5_rope.py": [
        "a rope of 50 segments of 4 cm and 20 g on free pins",
        "released at 60 degrees, 2 s of RK4 at dt = 1 ms: completed, 2000 steps",
        "RK4's fourth order: half the step, about a sixteenth of the drift",
        "the rope every 0.25 s, drawn through its 51 joints",
    ],
    "s5_rod_arm_released.py": [
        "the run ends at t = 1.04 s (joint limit: joint 2 at its upper stop)",
        "two rods on free pins (RK45, rtol 1e-11): completed after 3.0 s",
        "armkit's q(t) follows Spong's equations for the whole 3 s",
        "energy is conserved",
    ],
    "s5_symbolic_to_simulation.py": [
        "d11 = I1 + I2 + lc1**2*m1 + m2*(l1**2 + 2*l1*lc2*cos(q2) + lc2**2)",
        "d22 = I2 + lc2**2*m2",
        "= the formulas' D at q0: True",
        "released from rest at q0 for 2 s: completed",
    ],
    "s1_rpr_singularities.py": [
        "det J_v = -5*(5*cos(q3) + 9)*sin(q3)  (rows x, y, z of J)",
        "d o_3 / d q equals the column-by-column J_v: True",
        "entry [1, 2] (row 2, column 3)",
        "the rank of J_v is 2",
    ],
    "s5_euler_lagrange_from_energies.py": [
        "3*qdd1 + 4*qdd2 + 10 = tau2",
        "K is not a valid kinetic energy",
        "= armkit's from the DH table: True",
        "refused: euler_lagrange: K must be quadratic",
    ],
    "s5_spong_elbow_symbolic.py": [
        "D - Spong's closed form simplifies to 0: True",
        "C - Spong's closed form simplifies to 0: True",
        "g - Spong's closed form simplifies to 0: True",
        "c_121 = -l1*lc2*m2*sin(q2)",
        "with those values, D is planar-2r's numeric D(q)",
    ],
    "s5_lqr_balance.py": [
        "(upright): an equilibrium: True",
        "upright is unstable; controllable: True",
        "every closed-loop pole has a negative real part",
        "it falls",
        "LQR returns the arm to within 1 mm of upright",
    ],
    "s5_track_circle.py": [
        "the hand on a circle of radius 0.1 m",
        "it dies away, and the hand stays on the circle",
        "wrote ",
    ],
    "s4_statics.py": [
        "sliding the force along its line of action changes no torque",
        "'way two': -F applied to the robot needs the same tau: True",
    ],
}


def test_every_example_is_listed():
    assert {p.name for p in EXAMPLES.glob("*.py")} == set(EXPECTED)


@functools.cache
def output(name: str) -> str:
    """What the script prints (run once per test process); it must exit 0."""
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name)], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_example_runs(name):
    out = output(name)
    for text in EXPECTED[name]:
        assert text in out


def numbers(line: str) -> list[float]:
    return [float(x) for x in re.findall(r"[-+]?\d+\.\d+(?:e[-+]?\d+)?|[-+]?\d+", line)]


def line_with(out: str, start: str) -> str:
    (line,) = [x for x in out.splitlines() if x.strip().startswith(start)]
    return line


# ------------------------------- the course problems (issue 21), checked by hand here
def test_planar_rpr_determinant_by_hand():
    """Rows x, y, wz of J by hand: x = q2 cos q1 + 0.3 cos(q1 + q3) - ..., so the block is
    [[-q2 s1 - 0.3 s13, c1, -0.3 s13], [q2 c1 + 0.3 c13, s1, 0.3 c13], [1, 0, 1]] up to the
    DH frame's signs; its determinant expands to -q2."""
    out = output("s1_planar_rpr_determinant.py")
    for q in ([0.2, 0.5, -0.7], [1.0, -0.25, 2.0]):
        q1, q2, q3 = q
        s13, c13 = np.sin(q1 + q3), np.cos(q1 + q3)
        block = np.array(
            [
                [-q2 * np.cos(q1) - 0.3 * s13, -np.sin(q1), -0.3 * s13],
                [-q2 * np.sin(q1) + 0.3 * c13, np.cos(q1), 0.3 * c13],
                [1.0, 0.0, 1.0],
            ]
        )
        hand = np.linalg.det(block)
        assert hand == pytest.approx(-q2, abs=1e-12)
        printed = numbers(line_with(out, f"at q = {q}"))[-1]
        assert printed == pytest.approx(hand, abs=1e-6)


def test_vertical_arm_massless_links_by_hand():
    """A point mass m at the tip, massless links: tau_i = m g x_i, x_i the horizontal
    distance from joint i to the tip; the capacity is 20 N m over joint 1's lever."""
    out = output("s4_vertical_arm_massless_links.py")
    q = np.radians([30.0, 20.0, -40.0])
    x = np.array([1.0, 1.0, 0.5]) * np.cos(np.cumsum(q))
    lever = np.array([x.sum(), x[1:].sum(), x[2]])
    tau = numbers(line_with(out, "the torques that hold it"))
    assert tau == pytest.approx(2.0 * 9.81 * lever, abs=1e-4)
    cap = numbers(line_with(out, "with |tau_i| <= 20 N m"))
    assert cap[1] == pytest.approx(20 / (9.81 * lever[0]), abs=1e-4) and cap[2] == 1


def spong_rhs(l1, lc1, lc2, m1, m2, I1, I2, g):
    """Spong's two-link planar arm (Sec. 6.4), written out: qdd = D^-1 (-C qd - phi)."""

    def f(t, y):
        q1, q2, d1, d2 = y
        h = -m2 * l1 * lc2 * np.sin(q2)
        d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * np.cos(q2)) + I1 + I2
        d12 = m2 * (lc2**2 + l1 * lc2 * np.cos(q2)) + I2
        d22 = m2 * lc2**2 + I2
        p1 = (m1 * lc1 + m2 * l1) * g * np.cos(q1) + m2 * lc2 * g * np.cos(q1 + q2)
        p2 = m2 * lc2 * g * np.cos(q1 + q2)
        rhs = [-(2 * h * d1 * d2 + h * d2 * d2) - p1, h * d1 * d1 - p2]
        return [d1, d2, *np.linalg.solve([[d11, d12], [d12, d22]], rhs)]

    return f


def test_rod_arm_released_by_hand():
    out = output("s5_rod_arm_released.py")
    q0 = [np.pi / 2 - 0.1, 0.0]
    # P = -m g^T c summed: the centres of mass at heights 1/2 s1 and s1 + 1/2 s12
    energy = numbers(line_with(out, "K + P ="))[0]
    assert energy == pytest.approx(9.81 * (0.5 + 1.0 + 0.5) * np.sin(q0[0]), abs=1e-6)
    ref = solve_ivp(spong_rhs(1, 0.5, 0.5, 1, 1, 1 / 12, 1 / 12, 9.81), (0, 3), [*q0, 0, 0],
                    method="DOP853", rtol=1e-12, atol=1e-12, t_eval=[1.0, 3.0])  # fmt: skip
    for k, t in enumerate(("1.0", "3.0")):
        q = numbers(line_with(out, f"t = {t} s"))[1:3]
        assert q == pytest.approx(ref.y[:2, k], abs=2e-4)


def test_rope_by_hand():
    """Released straight at 60 degrees from hanging down: the rope's centre of mass is
    L/2 cos 60 below the pin, so ``K + P = -M g L/2 cos 60`` (2 m, 1 kg); its tip is never
    further than L from the pin."""
    out = output("s5_rope.py")
    energy = numbers(line_with(out, "rope: K + P ="))[0]
    assert energy == pytest.approx(-1.0 * 9.81 * 1.0 * np.cos(np.radians(60)), abs=1e-4)
    assert numbers(line_with(out, "the tip falls to"))[0] >= -2.0


def test_symbolic_arm_turned_numeric_by_hand():
    out = output("s5_symbolic_to_simulation.py")
    p = dict(l1=1.0, lc1=0.45, lc2=0.3, m1=2.0, m2=1.5, I1=0.2, I2=0.1, g=9.81)
    q2 = 0.4
    d11 = (p["m1"] * p["lc1"] ** 2 + p["m2"] * (1 + 0.09 + 2 * 0.3 * np.cos(q2)) + p["I1"]
           + p["I2"])  # fmt: skip
    d12 = p["m2"] * (0.09 + 0.3 * np.cos(q2)) + p["I2"]
    d22 = p["m2"] * 0.09 + p["I2"]
    rows = out.split("D(q0) from the numeric robot")[1].splitlines()[1:3]
    D = np.array([numbers(r) for r in rows])
    assert D == pytest.approx(np.array([[d11, d12], [d12, d22]]), abs=1e-6)
    assert numbers(line_with(out, "with the numbers: d22"))[1] == pytest.approx(d22, abs=1e-4)
    ref = solve_ivp(spong_rhs(**p), (0, 2), [0.3, 0.4, 0, 0], method="DOP853", rtol=1e-12,
                    atol=1e-12, t_eval=[2.0])  # fmt: skip
    q = numbers(line_with(out, "t = 2.0 s"))[1:3]
    assert q == pytest.approx(ref.y[:2, 0], abs=2e-4)
