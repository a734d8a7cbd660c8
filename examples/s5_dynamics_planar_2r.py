"""Notes §5 on Spong's two-link planar elbow arm: the Euler-Lagrange equations, numerically,
beside the textbook's closed forms.

The built-in ``planar-2r`` is that arm: two uniform rods (m_i = 1 kg, l_i = 1 m, centre of
mass lc_i = l_i / 2 from joint i, I_i = m_i l_i^2 / 12 about it), moving in the x-y plane
with gravity along -y. Spong et al., Robot Modeling and Control (2nd ed., Sec. 6.4), derive

    d11 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I1 + I2
    d12 = d21 = m2 (lc2^2 + l1 lc2 cos q2) + I2          d22 = m2 lc2^2 + I2
    c121 = c211 = c221 = -c112 = h,  h = -m2 l1 lc2 sin q2,  the other c_ijk = 0
    phi1 = (m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2)    phi2 = m2 lc2 g cos(q1 + q2)

with K = 1/2 qd^T D qd and P = m1 g lc1 sin q1 + m2 g (l1 sin q1 + lc2 sin(q1 + q2)).
Every number below is printed beside its closed form and asserted.

Run: python examples/s5_dynamics_planar_2r.py
"""

from __future__ import annotations

import numpy as np

import armkit

robot = armkit.load("planar-2r")
m1 = m2 = 1.0
l1 = 1.0
lc1 = lc2 = 0.5
I1 = I2 = 1.0 / 12.0
g = 9.81

q = np.array([0.4, 0.9])  # rad
qd = np.array([1.2, -0.7])  # rad/s
qdd = np.array([0.5, 2.0])  # rad/s^2
c1, c2, c12 = np.cos(q[0]), np.cos(q[1]), np.cos(q[0] + q[1])
s1, s2, s12 = np.sin(q[0]), np.sin(q[1]), np.sin(q[0] + q[1])


def fmt(a: np.ndarray) -> str:
    text = np.array2string(a + 0.0, precision=6, floatmode="fixed", sign=" ", suppress_small=True)
    return text.replace("\n", "\n" + " " * 14)


def show(name: str, armkit_value, closed_form, tol: float = 1e-12) -> None:
    a, b = np.asarray(armkit_value, dtype=float), np.asarray(closed_form, dtype=float)
    err = float(np.abs(a - b).max())
    print(f"{name}\n  armkit      {fmt(a)}\n  closed form {fmt(b)}   (difference {err:.1e})")
    assert err <= tol, f"{name}: armkit and the closed form differ by {err}"


print(robot)
print(f"\nq = {q} rad, qd = {qd} rad/s, qdd = {qdd} rad/s^2\n")

# --- the energies and the Lagrangian L = K - P
D_cf = np.array(
    [
        [m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2,
         m2 * (lc2**2 + l1 * lc2 * c2) + I2],
        [m2 * (lc2**2 + l1 * lc2 * c2) + I2, m2 * lc2**2 + I2],
    ]
)  # fmt: skip
K_cf = 0.5 * qd @ D_cf @ qd
P_cf = m1 * g * lc1 * s1 + m2 * g * (l1 * s1 + lc2 * s12)
show("kinetic energy K = 1/2 qd^T D qd [J]", armkit.kinetic_energy(robot, q, qd), K_cf)
show("potential energy P [J]", armkit.potential_energy(robot, q), P_cf)
show("Lagrangian L = K - P [J]", armkit.lagrangian(robot, q, qd), K_cf - P_cf)

# --- the mass matrix, three ways: CRBA (armkit), the Lagrangian sum over links, the book
D = armkit.mass_matrix(robot, q)
frames = armkit.fk_all(robot, q)
D_sum = np.zeros((2, 2))
for i, link in enumerate(robot.links, start=1):
    J = armkit.jacobian(robot, q, link=i, point=link.com)  # the centre of mass of link i
    R = frames[i][:3, :3]
    D_sum += link.mass * J[:3].T @ J[:3] + J[3:].T @ R @ link.inertia @ R.T @ J[3:]
show("D(q), composite rigid bodies [kg m^2]", D, D_cf)
show("D(q) = sum_i m_i J_vci^T J_vci + J_wi^T R_i I_i R_i^T J_wi", D_sum, D_cf)

# --- the Christoffel symbols c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k)
c = armkit.christoffel(robot, q)  # c[i-1, j-1, k-1] = c_ijk
h = -m2 * l1 * lc2 * s2
book = {(1, 1, 1): 0, (1, 2, 1): h, (2, 1, 1): h, (2, 2, 1): h,
        (1, 1, 2): -h, (1, 2, 2): 0, (2, 1, 2): 0, (2, 2, 2): 0}  # fmt: skip
print("Christoffel symbols c_ijk (armkit, closed form):")
for (i, j, k), value in book.items():
    print(f"  c_{i}{j}{k} = {c[i - 1, j - 1, k - 1]:+.6f}   {value:+.6f}")
    assert abs(c[i - 1, j - 1, k - 1] - value) <= 1e-12

# --- C(q, qd), with C_kj = sum_i c_ijk qd_i, and the gravity vector g(q) = dP/dq
C_cf = np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])
show("C(q, qd)", armkit.coriolis_matrix(robot, q, qd), C_cf)
g_cf = np.array([(m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12, m2 * lc2 * g * c12])
show("g(q) = dP/dq [N m]", armkit.gravity_torques(robot, q), g_cf)

# --- the equations of motion: tau from Newton-Euler, and back to qdd
tau_cf = D_cf @ qdd + C_cf @ qd + g_cf
tau = armkit.inverse_dynamics(robot, q, qd, qdd)
show("tau = D qdd + C qd + g [N m] (recursive Newton-Euler)", tau, tau_cf)
show("qdd = forward_dynamics(tau)", armkit.forward_dynamics(robot, q, qd, tau), qdd)


# --- the boxed equation itself: d/dt dL/dqd_k - dL/dq_k = tau_k, by finite differences
# along the motion q(t) = q + qd t + qdd t^2 / 2 through t = 0.
def dL_dqd(t: float) -> np.ndarray:
    qt, qdt = q + qd * t + 0.5 * qdd * t * t, qd + qdd * t
    return armkit.jacobian_of(lambda v: armkit.lagrangian(robot, qt, v), qdt)[0]


dt = 1e-4
ddt_dL_dqd = (dL_dqd(dt) - dL_dqd(-dt)) / (2 * dt)
dL_dq = armkit.jacobian_of(lambda v: armkit.lagrangian(robot, v, qd), q)[0]
show("d/dt dL/dqd - dL/dq (finite differences of L)", ddt_dL_dqd - dL_dq, tau_cf, tol=1e-5)

print("\nall agree with Spong's closed forms")
