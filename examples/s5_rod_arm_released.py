"""A course problem: a two-link arm of uniform rods, held nearly upright and released from
rest. What does it do in its first 3 s? (Notes §5: D(q) qdd + C(q, qd) qd + g(q) = 0.)

The built-in planar-2r is Spong's two-link elbow arm, two 1 m, 1 kg rods swinging in the
vertical x-y plane (gravity -y). Released at q = [pi/2 - 0.1, 0] (0.1 rad from straight
up), it falls and the forearm swings round, over and over: the motion is chaotic, so
what can be checked is that armkit solves the textbook's own equations (integrated here
with scipy from Spong's closed forms) and that no energy appears or vanishes while nothing
pushes or rubs.

Run: python examples/s5_rod_arm_released.py
"""

import numpy as np
from scipy.integrate import solve_ivp

import armkit

robot = armkit.load("planar-2r")
q0 = np.array([np.pi / 2 - 0.1, 0.0])
print(f"q(0) = {np.round(q0, 4)} rad, qd(0) = [0, 0], tau(t) = 0, for 3 s")

# The built-in arm has joint stops at +-pi (a real elbow cannot fold through its upper
# arm), and simulate stops a run at a stop by default (joint_limits="stop"). Released
# near upright, the forearm reaches its stop after about 1 s:
stopped = armkit.simulate(robot, q0, duration=3.0, progress=False)
event = stopped.events[0]
print(f"with the built-in's stops at +-pi: the run ends at t = {stopped.t[-1]:.2f} s "
      f"({stopped.status[0]}: joint {event.joint} at its {event.side} stop)")  # fmt: skip

# The course's arm is two rods on free pins: no stops. Take the limits off the model
# (rather than ignore them in the call) so that the arm simulated is the one asked about.
rods = robot.replace(name="two rods", links=[lk.replace(qlim=None) for lk in robot.links])
tr = armkit.simulate(rods, q0, duration=3.0, dt=0.5, rtol=1e-11, atol=1e-11, progress=False)
print(f"\ntwo rods on free pins ({tr.method}, rtol 1e-11): {tr.status[0]} after {tr.t[-1]:.1f} s")
for t, q, qd in zip(tr.t, tr.q, tr.qd, strict=True):
    print(f"  t = {t:3.1f} s  q = {np.round(q, 4)} rad  qd = {np.round(qd, 3)} rad/s")


# The textbook's closed forms (Spong, Sec. 6.4): l = 1, lc = 1/2, m = 1, I = 1/12
def spong(t, y):
    q1, q2, d1, d2 = y
    h = -0.5 * np.sin(q2)  # -m2 l1 lc2 sin q2
    D = [[5 / 3 + np.cos(q2), 1 / 3 + 0.5 * np.cos(q2)], [1 / 3 + 0.5 * np.cos(q2), 1 / 3]]
    phi = [1.5 * 9.81 * np.cos(q1) + 0.5 * 9.81 * np.cos(q1 + q2), 0.5 * 9.81 * np.cos(q1 + q2)]
    rhs = [-(2 * h * d1 * d2 + h * d2 * d2) - phi[0], h * d1 * d1 - phi[1]]
    return [d1, d2, *np.linalg.solve(D, rhs)]


ref = solve_ivp(spong, (0, 3), [*q0, 0, 0], method="DOP853", rtol=1e-12, atol=1e-12,
                t_eval=tr.t)  # fmt: skip
gap = np.abs(tr.q - ref.y[:2].T).max(axis=1)
print(f"\n|q - q_Spong| at each sample: {np.array2string(gap, precision=1)}")
assert gap.max() < 1e-7
print("armkit's q(t) follows Spong's equations for the whole 3 s")

bal = tr.energy_balance
print(f"\nK + P = {tr.energy[0]:.6f} J at release; {bal.explain()}")
assert bal.passive and bal.ok and bal.relative < 1e-8
print("energy is conserved: nothing pushes, nothing rubs")
