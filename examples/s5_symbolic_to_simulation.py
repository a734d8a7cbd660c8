"""A course problem (notes §5): derive D(q), C(q, qd) and g(q) of a two-link planar arm
in the textbook's symbols (link lengths l_i, centres of mass lc_i from the joints, masses
m_i, moments of inertia I_i, gravity g), then put numbers in and simulate it: the same
arm, not typed twice.

    l1 = 1.0 m, l2 = 0.8 m, lc1 = 0.45 m, lc2 = 0.3 m, m1 = 2 kg, m2 = 1.5 kg,
    I1 = 0.2 kg m^2, I2 = 0.1 kg m^2, g = 9.81 m/s^2 (the arm in a vertical plane)

Run: python examples/s5_symbolic_to_simulation.py
"""

import numpy as np
import sympy as sp

import armkit
import armkit.symbolic as S

l1, l2, lc1, lc2, m1, m2, I1, I2, g = sp.symbols("l1 l2 lc1 lc2 m1 m2 I1 I2 g", positive=True)
arm = S.robot_from_dh(
    [  # frame {i} sits at the far end of link i: its centre of mass is at lc_i - l_i on x_i
        dict(a=l1, mass=m1, com=[lc1 - l1, 0, 0], inertia=[0, I1, I1]),
        dict(a=l2, mass=m2, com=[lc2 - l2, 0, 0], inertia=[0, I2, I2]),
    ],
    gravity=[0, -g, 0],
    name="two-link arm",
)
eom = S.equations_of_motion(arm)
q1, q2 = eom.q
print("d11 =", eom.D[0, 0])
print("d12 =", eom.D[0, 1])
print("d22 =", eom.D[1, 1])
print("g   =", list(eom.g))

values = {"l1": 1.0, "l2": 0.8, "lc1": 0.45, "lc2": 0.3, "m1": 2.0, "m2": 1.5, "I1": 0.2,
          "I2": 0.1, "g": 9.81}  # fmt: skip
# a user's plain Symbol("lc2") is armkit's lc2 (matched by name), here as anywhere
d22 = S.subs(eom.D[1, 1], {sp.Symbol("lc2"): values["lc2"], "m2": 1.5, "I2": 0.1})
print(f"\nwith the numbers: d22 = {float(d22):.4f} kg m^2")

robot = arm.to_robot(values)  # the numeric armkit.Robot of the same arm
print()
print(robot)

q0 = np.array([0.3, 0.4])
D = armkit.mass_matrix(robot, q0)
print(f"\nD(q0) from the numeric robot, q0 = {q0}:\n{np.round(D, 6)}")
f = S.lambdify(eom, values=values)
D_formula, _, g_formula = f(q0, np.zeros(2))
assert np.allclose(D, D_formula, rtol=1e-12)
print("= the formulas' D at q0:", np.allclose(D, D_formula, rtol=1e-12))

# released from rest at q0 for 2 s; the robot has no joint stops (none were given)
tr = armkit.simulate(robot, q0, duration=2.0, dt=0.5, rtol=1e-10, atol=1e-10, progress=False)
print(f"\nreleased from rest at q0 for 2 s: {tr.status[0]}")
for t, q in zip(tr.t, tr.q, strict=True):
    print(f"  t = {t:.1f} s  q = {np.round(q, 4)} rad")
print(tr.energy_balance.explain())
assert tr.energy_balance.ok and tr.status[0] == "completed"
