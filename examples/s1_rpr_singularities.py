"""Notes §1 and §3 as formulas: "find J, and where is det J = 0" for an RPR arm.

The arm (standard DH, Spong's column order theta, d, a, alpha; the joint variables' entries
are offsets, as in armkit):

    link 1: (theta1,   0,       0, 0)     revolute
    link 2: (0,        10 + d2, 9, 90 deg) prismatic
    link 3: (theta3,   0,       5, 0)     revolute

armkit.symbolic builds the Jacobian column by column as in §3, checks it against the
direct differentiation of §3.2 (J_v = d o_n / d q), and factors det J_v:

    det J_v = -5 sin q3 (9 + 5 cos q3),

which vanishes only where sin q3 = 0 (link 3 folded onto link 2, or stretched along it):
9 + 5 cos q3 >= 4 is never zero. Everything printed is asserted.

Run: python examples/s1_rpr_singularities.py
"""

from __future__ import annotations

import numpy as np
import sympy as sp

import armkit
import armkit.symbolic as S

arm = S.robot_from_dh([(0, 0, 0, 0), (0, 10, 9, sp.pi / 2), (0, 0, 5, 0)], joints="RPR", name="rpr")
q1, q2, q3 = arm.q
print(arm)

# --- forward kinematics and the Jacobian, column by column (§3)
T = S.fk(arm)
o_n = T[:3, 3]
print("\no_3^0 =", list(o_n))
J = S.jacobian(arm)
J_v = J[:3, :]
print("J_v =")
sp.pprint(J_v)
print("J_w =", J[3:, :].tolist(), "(the prismatic joint turns nothing: column 2 is 0)")

# --- the same J_v by direct differentiation (§3.2): J_v = d o_n / d q
J_direct = S.jacobian_of(list(o_n), arm.q)
check = S.compare(J_direct, J_v)
print("\nd o_3 / d q equals the column-by-column J_v:", check.equal)
assert check.equal

# --- "check my answer": a hand-derived J_v with one typo
mine = sp.Matrix(
    [
        [-sp.sin(q1) * (9 + 5 * sp.cos(q3)), 0, -5 * sp.cos(q1) * sp.sin(q3)],
        [sp.cos(q1) * (9 + 5 * sp.cos(q3)), 0, -5 * sp.cos(q1) * sp.sin(q3)],  # typo: cos q1
        [0, 1, 5 * sp.cos(q3)],
    ]
)
result = S.compare(mine, J_v)
print("\nA hand-derived J_v, compared:")
print(result.explain())
assert not result.equal and [d.index for d in result.differences] == [(1, 2)]

# --- where is det J_v = 0?
det = S.jacobian_det(arm)
print(f"\n{det}  (rows {', '.join(det.rows)} of J)")
assert sp.expand(det - (-5 * sp.sin(q3) * (9 + 5 * sp.cos(q3)))) == 0
for factor, solutions in S.where_zero(det):
    if solutions == sp.S.EmptySet:
        print(f"  {factor} = 0: never ({factor} >= 4)")
    else:
        print(f"  {factor} = 0 at {q3} in {solutions}: a singularity")
print("LaTeX:", S.latex(det))

# --- the formulas and armkit's numbers agree; at q3 = 0 the rank drops
robot = armkit.Robot.from_dh(
    [
        dict(joint="revolute"),
        dict(joint="prismatic", d=10.0, a=9.0, alpha=np.pi / 2),
        dict(joint="revolute", a=5.0),
    ],
    convention="standard",
    name="rpr",
)
f = S.lambdify(J_v, robot)
for q in ([0.3, 0.2, 1.1], [-1.0, 0.5, 2.5]):
    assert np.allclose(f(np.array(q)), armkit.jacobian(robot, q)[:3], atol=1e-12)
report = armkit.singularity(armkit.jacobian(robot, [0.3, 0.2, 0.0])[:3])
print(f"\nat q3 = 0 the rank of J_v is {report.rank} (of 3): det J_v = 0, as the formula says")
assert report.rank == 2
