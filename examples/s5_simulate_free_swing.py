"""Notes §5, the end: "given q(0), qd(0) and tau(t) ... we can solve the Euler-Lagrange
equations to get q(t), qd(t) and qdd(t)" -- "it is easy to find approximate solutions using
numerical methods". Spong's two-link planar elbow arm (two unit rods), released from rest.
"""

import numpy as np
from scipy.integrate import solve_ivp

import armkit

robot = armkit.load("planar-2r")
q0 = np.array([0.0, 0.0])  # both links straight out along x, at rest: it falls
print("q(0) =", q0, " qd(0) = [0 0]  tau(t) = 0 (released from rest)")

# 1. The ODEs, solved: D(q) qdd + C(q, qd) qd + g(q) = 0. joint_limits="ignore": the
# built-in arm has stops at +-pi (its elbow cannot fold through the upper arm), which this
# swing reaches; the notes' equations, the reference below, know no stops.
tr = armkit.simulate(robot, q0, duration=3.0, dt=0.01, rtol=1e-11, atol=1e-11,
                     joint_limits="ignore")  # fmt: skip
print(f"\narmkit.simulate (RK45, rtol 1e-11): {len(tr.t)} samples, {tr.steps} steps")
for i in (0, 50, 100, 200, 300):
    print(f"  t = {tr.t[i]:4.2f} s  q = {np.round(tr.q[i], 4)}  qd = {np.round(tr.qd[i], 4)}")


# 2. The same from Spong's closed forms (d_ij, the Christoffel symbols, phi_k), by hand
def spong(t, y):
    q1, q2, d1, d2 = y
    h = -0.5 * np.sin(q2)  # -m2 l1 lc2 sin q2
    D = [[1 / 4 + 1 + 1 / 4 + np.cos(q2) + 2 / 12, 1 / 4 + 0.5 * np.cos(q2) + 1 / 12],
         [1 / 4 + 0.5 * np.cos(q2) + 1 / 12, 1 / 4 + 1 / 12]]  # fmt: skip
    phi = [1.5 * 9.81 * np.cos(q1) + 0.5 * 9.81 * np.cos(q1 + q2), 0.5 * 9.81 * np.cos(q1 + q2)]
    rhs = [-(2 * h * d1 * d2 + h * d2 * d2) - phi[0], h * d1 * d1 - phi[1]]
    return [d1, d2, *np.linalg.solve(D, rhs)]


ref = solve_ivp(spong, (0, 3), [*q0, 0, 0], method="DOP853", rtol=1e-12, atol=1e-12, t_eval=tr.t)
gap = np.abs(tr.q - ref.y[:2].T).max()
print(
    f"\nSpong's closed-form equations of motion, integrated by scipy: max |q - q_Spong| = {gap:.1e}"
)
assert gap < 1e-7
print("armkit's q(t) agrees with the textbook's equations")

# 3. Nothing pushes, nothing rubs: K + P stays where it started
bal = tr.energy_balance
print(f"\n{bal.explain()}")
assert bal.passive and bal.ok and bal.relative < 1e-8
print(f"K + P stays at {tr.energy[0]:.6f} J: energy is conserved in free motion")

# 4. A compiled fixed-step integrator: classic RK4 at 1 ms, no Python per step (the same
# stops ignored, for the same reason)
fast = armkit.simulate(robot, q0, duration=3.0, method="rk4", dt=1e-3, joint_limits="ignore")
print(f"\nrk4 at dt = 1 ms: {fast.elapsed * 1e3:.1f} ms for {fast.steps} steps; "
      f"|q - q_RK45| at 3 s = {np.abs(fast.q[-1] - tr.q[-1]).max():.1e}")  # fmt: skip
assert np.abs(fast.q[-1] - tr.q[-1]).max() < 1e-6
print(repr(fast))
