"""Every script in examples/ runs, checks itself (they assert), and says what the notes say."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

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
    "s1_rpr_singularities.py": [
        "det J_v = -5*(5*cos(q3) + 9)*sin(q3)",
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
    "s4_statics.py": [
        "sliding the force along its line of action changes no torque",
        "'way two': -F applied to the robot needs the same tau: True",
    ],
}


def test_every_example_is_listed():
    assert {p.name for p in EXAMPLES.glob("*.py")} == set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_example_runs(name):
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name)], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    for text in EXPECTED[name]:
        assert text in proc.stdout
