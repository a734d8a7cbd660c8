"""A course problem (notes §1, §3): an RPR arm whose motion lies in the plane z = 0.5.
Find det J_v and its singularities.

    link 1: theta1 + q1, d = 0.5, a = 0,   alpha = -90 deg   revolute about z0 (vertical)
    link 2: theta = 0,   d = q2,  a = 0,   alpha = +90 deg   prismatic along z1 (horizontal)
    link 3: theta = q3,  d = 0,   a = 0.3, alpha = 0         revolute about z2 (vertical)

Every point of the arm moves in the plane z = 0.5, so the z row of J_v is 0 at every
configuration: J_v (3 x 3) has rank 2 at most, and det J_v = 0 for every q. The arm's own
task is its planar pose (x, y and the turn wz about z), whose 3 x 3 block has
det = -q2: singular only when the slider is at 0 (joint 1's and joint 3's axes coincide).

Run: python examples/s1_planar_rpr_determinant.py
"""

import numpy as np
import sympy as sp

import armkit
import armkit.symbolic as S

arm = armkit.Robot.from_dh(
    [
        dict(joint="revolute", d=0.5, alpha=-np.pi / 2),
        dict(joint="prismatic", alpha=np.pi / 2),
        dict(joint="revolute", a=0.3),
    ],
    convention="standard",
    name="planar RPR",
)
q1, q2, q3 = S.joint_symbols(arm).q
J = S.jacobian(arm)
print("J = [J_v; J_w] =")
sp.pprint(J)

det = S.jacobian_det(arm)  # the notes' det J_v for a 3-joint arm
print(f"\n{det.explain()}")
print(f"where_zero: {S.where_zero(det)}")
assert det.identically_zero and det.rows == ("x", "y", "z") and det.zero_rows == ("z",)

ranks = {armkit.singularity(arm, q, rows="position").rank for q in arm.random_q(20, seed=1)}
print(f"numerically: rank J_v at 20 random configurations = {sorted(ranks)} (of 3)")
assert ranks == {2}

planar = S.jacobian_det(arm, rows="x,y,wz")  # the rows the arm does move along
print(f"\n{planar.explain()}")
for line in str(S.where_zero(planar)).splitlines():
    print(f"  {line}: the slider at 0 puts joint 3's axis on joint 1's")
assert sp.expand(planar.value + q2) == 0

f = S.lambdify(planar.value, args=[q2])
for q in ([0.2, 0.5, -0.7], [1.0, -0.25, 2.0]):
    block = armkit.jacobian(arm, q)[[0, 1, 5]]
    print(f"  at q = {q}: numeric det of rows x, y, wz = {np.linalg.det(block):+.6f}, "
          f"-q2 = {f(q[1]):+.6f}")  # fmt: skip
    assert abs(np.linalg.det(block) - f(q[1])) < 1e-12
report = armkit.singularity(arm, [0.2, 0.0, -0.7], rows="x,y,wz")
print(f"at q2 = 0: rank of rows x, y, wz = {report.rank} of 3")
assert report.rank == 2
