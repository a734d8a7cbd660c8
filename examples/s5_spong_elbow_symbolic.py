"""Notes §5 as formulas: Spong's two-link planar elbow arm, D(q), the Christoffel symbols,
C(q, qd) and g(q) derived from its DH table, equal to the textbook's closed forms.

Spong, Hutchinson & Vidyasagar (Robot Modeling and Control, 2nd ed., Sec. 6.4):

    d11 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I1 + I2
    d12 = d21 = m2 (lc2^2 + l1 lc2 cos q2) + I2          d22 = m2 lc2^2 + I2
    c121 = c211 = c221 = -c112 = h,  h = -m2 l1 lc2 sin q2
    phi1 = (m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2)    phi2 = m2 lc2 g cos(q1 + q2)

The arm is written as armkit writes any arm: frame {i} at the far end of link i, so the
centre of mass of link i is at x = lc_i - l_i in frame {i}; I_i about it, gravity along -y.
Then the built-in planar-2r with parameters="symbolic" (a1, c1x, m1, I1zz, g: armkit's
names for the file's numbers), which with their values are the file's arm again.
Everything printed is asserted.

Run: python examples/s5_spong_elbow_symbolic.py
"""

from __future__ import annotations

import sympy as sp

import armkit
import armkit.symbolic as S

l1, l2, lc1, lc2, m1, m2, I1, I2, g = sp.symbols("l1 l2 lc1 lc2 m1 m2 I1 I2 g", positive=True)
arm = S.robot_from_dh(
    [
        dict(a=l1, mass=m1, com=[lc1 - l1, 0, 0], inertia=[0, I1, I1]),
        dict(a=l2, mass=m2, com=[lc2 - l2, 0, 0], inertia=[0, I2, I2]),
    ],
    gravity=[0, -g, 0],
    name="elbow",
)
eom = S.equations_of_motion(arm)
q1, q2 = eom.q
qd1, qd2 = eom.qd
for i in range(2):
    for j in range(i, 2):
        print(f"d{i + 1}{j + 1} = {eom.D[i, j]}")

h = -m2 * l1 * lc2 * sp.sin(q2)
spong_D = sp.Matrix(
    [
        [
            m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * sp.cos(q2)) + I1 + I2,
            m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + I2,
        ],
        [m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + I2, m2 * lc2**2 + I2],
    ]
)
spong_C = sp.Matrix([[h * qd2, h * qd2 + h * qd1], [-h * qd1, 0]])
spong_g = sp.Matrix(
    [
        (m1 * lc1 + m2 * l1) * g * sp.cos(q1) + m2 * lc2 * g * sp.cos(q1 + q2),
        m2 * lc2 * g * sp.cos(q1 + q2),
    ]
)
for name, ours, textbook in (("D", eom.D, spong_D), ("C", eom.C, spong_C), ("g", eom.g, spong_g)):
    zero = all(sp.simplify(x) == 0 for x in ours - textbook)
    print(f"{name} - Spong's closed form simplifies to 0: {zero}")
    assert zero

c = S.christoffel(arm)
print("\nChristoffel symbols c_ijk (Spong's indices: c_ijk multiplies qd_i qd_j in equation k):")
for i in range(2):
    for j in range(i, 2):
        for k in range(2):
            if c[i, j, k] != 0:
                print(f"  c_{i + 1}{j + 1}{k + 1} = {c[i, j, k]}")
assert sp.simplify(c[0, 1, 0] - h) == 0 and sp.simplify(c[0, 0, 1] + h) == 0
print("C(q, qd) =", eom.C.tolist())
print("g(q) =", eom.g.T.tolist())
print("\nthe equations, the notes' steps:")
print(eom.explain().split("k = 1:")[1].split("k = 2:")[0].rstrip())
print("\nLaTeX of tau_2:", S.latex(eom.tau[1]))

# --- the built-in robot, its numbers named
robot = armkit.load("planar-2r")
sym = S.equations_of_motion(robot, parameters="symbolic")
values = S.parameter_values(robot)
print("\nplanar-2r with parameters='symbolic': d22 =", sym.D[1, 1])
print("its values:", {str(k): v for k, v in values.items()})
numbers = {k: sp.Float(v) for k, v in values.items()}  # the names back to the file's numbers
same = S.compare(sym.D.xreplace(numbers), S.mass_matrix(robot))
print(
    f"with those values, D is planar-2r's numeric D(q) = {S.mass_matrix(robot).tolist()}: "
    f"{same.equal}"
)
assert same.equal and S.compare(sym.g.xreplace(numbers), S.gravity_torques(robot)).equal
