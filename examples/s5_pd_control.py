"""Notes §5 with a controller choosing tau(t): PD, PD with gravity compensation and
computed torque on Spong's planar elbow arm, holding a set point against gravity."""

import numpy as np

import armkit

robot = armkit.load("planar-2r")
q0 = np.array([-np.pi / 2, 0.0])  # hanging straight down
q_d = np.array([0.0, np.pi / 2])  # upper arm level, forearm up
kp, kd = 100.0, 20.0
print(f"from q0 = {np.round(q0, 3)} to q_d = {np.round(q_d, 3)}, Kp = {kp:g}, Kd = {kd:g}")


def run(ctrl):
    # joint_limits="ignore": the moves stay well inside the arm's +-pi stops, and the
    # closed-loop ODE compared below (e'' + Kd e' + Kp e = 0) has no stops in it either
    return armkit.simulate(robot, q0, duration=4.0, method="rk4", dt=1e-3, tau=ctrl,
                           joint_limits="ignore")  # fmt: skip


# 1. PD alone: tau = Kp e + Kd ed. At rest Kp e = g(q): gravity leaves an offset.
pd = run(armkit.PD(kp, kd, q_d))
e = q_d - pd.q[-1]
g = armkit.gravity_torques(robot, pd.q[-1])
print(f"\nPD: final error e = {np.round(e, 4)} rad; Kp e = {np.round(kp * e, 4)}, "
      f"g(q) = {np.round(g, 4)}")  # fmt: skip
assert np.allclose(kp * e, g, atol=1e-4)
print("the steady-state error of PD is g(q) / Kp")

# 2. PD + gravity compensation: tau = Kp e + Kd ed + g(q): no offset
pdg = run(armkit.PDGravity(kp, kd, q_d))
print(f"\nPD + g(q): final error {np.abs(q_d - pdg.q[-1]).max():.1e} rad")
assert np.abs(q_d - pdg.q[-1]).max() < 1e-6

# 3. Computed torque: tau = D(q)(qdd_d + Kd ed + Kp e) + C qd + g; the error obeys
#    e'' + Kd e' + Kp e = 0, here critically damped: e(t) = e0 (1 + w t) exp(-w t)
ct = run(armkit.ComputedTorque(kp, kd, q_d))
w = np.sqrt(kp)
closed = (q_d - q0) * ((1 + w * ct.t) * np.exp(-w * ct.t))[:, None]
gap = np.abs((q_d - ct.q) - closed).max()
print(f"\ncomputed torque: |e(t) - e0 (1 + w t) exp(-w t)| <= {gap:.1e} (w = {w:g} rad/s)")
assert gap < 1e-8
print("the closed loop is the linear ODE e'' + Kd e' + Kp e = 0")

# 4. Motors have limits: saturate at 20 N m and it still gets there, more slowly
sat = run(armkit.PDGravity(kp, kd, q_d, tau_max=20.0))
print(f"\nPD + g(q) with |tau| <= 20 N m: max |tau| = {np.abs(sat.tau).max():.1f} N m, "
      f"final error {np.abs(q_d - sat.q[-1]).max():.1e} rad")  # fmt: skip
assert np.abs(sat.tau).max() <= 20.0 and np.abs(q_d - sat.q[-1]).max() < 1e-3
for name, tr in (("PD", pd), ("PD + g", pdg), ("computed torque", ct), ("saturated", sat)):
    print(f"  {name:16s} work done by tau: {tr.work[-1]:7.3f} J; {tr.energy_balance.explain()}")
    assert tr.energy_balance.ok
