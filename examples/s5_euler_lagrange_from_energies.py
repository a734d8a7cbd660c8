"""Notes §5 from any energies: the Euler-Lagrange equations of a K and a P you write.

    d/dt dL/dqd_k - dL/dq_k = tau_k,   L = K - P

armkit.symbolic.euler_lagrange takes K and P in your own symbols, takes the notes' three
steps for each k (dL/dqd_k, its time derivative by the chain rule, dL/dq_k) and shows
them, and says when K is not a valid kinetic energy. Everything printed is asserted.

Run: python examples/s5_euler_lagrange_from_energies.py
"""

from __future__ import annotations

import warnings

import sympy as sp

import armkit
import armkit.symbolic as S

q1, q2, qd1, qd2 = sp.symbols("q1 q2 qd1 qd2")

# --- 1. K = qd1^2 + 3 qd1 qd2 + 2 qd2^2, P = 10 q2
K = qd1**2 + 3 * qd1 * qd2 + 2 * qd2**2
P = 10 * q2
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    eom = S.euler_lagrange(K, P, [q1, q2], [qd1, qd2])
print(eom.explain())
qdd1, qdd2 = eom.qdd
assert sp.expand(eom.tau[0] - (2 * qdd1 + 3 * qdd2)) == 0
assert sp.expand(eom.tau[1] - (3 * qdd1 + 4 * qdd2 + 10)) == 0
# D = [[2, 3], [3, 4]] has det -1: this K is not the kinetic energy of any mechanism
assert eom.positive_definite is False and caught
assert issubclass(caught[0].category, S.KineticEnergyWarning)
print(f"warning: {str(caught[0].message)[:90]}...")

# --- 2. a pendulum of mass m on a rod of length l, angle th from the downward vertical
m, l, g = sp.symbols("m l g", positive=True)
th, thd = sp.symbols("th th_dot")
pend = S.euler_lagrange(m * l**2 * thd**2 / 2, -m * g * l * sp.cos(th), [th], [thd])
print("\n" + pend.explain())
(thdd,) = pend.qdd
assert sp.simplify(pend.tau[0] - (m * l**2 * thdd + m * g * l * sp.sin(th))) == 0
print("LaTeX:", pend.latex().splitlines()[1])

# --- 3. Spong's elbow arm written by hand equals armkit's derivation from its DH table
c2 = sp.cos(q2)
D = sp.Matrix(
    [
        [sp.Rational(5, 3) + c2, sp.Rational(1, 3) + c2 / 2],
        [sp.Rational(1, 3) + c2 / 2, sp.Rational(1, 3)],
    ]
)
qd = sp.Matrix([qd1, qd2])
K_arm = (qd.T * D * qd)[0] / 2
P_arm = sp.Float(9.81) * (sp.Rational(3, 2) * sp.sin(q1) + sp.sin(q1 + q2) / 2)
mine = S.euler_lagrange(K_arm, P_arm, [q1, q2], [qd1, qd2])
robot = S.equations_of_motion(armkit.load("planar-2r"))
same = S.compare(mine.tau, robot.tau)
print(f"\nthe elbow arm from K and P by hand = armkit's from the DH table: {same.equal}")
assert same.equal and mine.positive_definite is not False
print("tau_1 =", mine.tau[0])

# --- 4. what is not an energy is refused, with the reason
for bad_K, bad_P in ((qd1**2 + qd1, 0), (qd1**2, q1 * qd1)):
    try:
        S.euler_lagrange(bad_K, bad_P, [q1], [qd1])
    except armkit.InputError as e:
        print("refused:", str(e)[:100])
    else:  # pragma: no cover
        raise AssertionError("accepted an invalid K or P")
