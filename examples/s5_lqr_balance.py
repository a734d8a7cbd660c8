"""Past the notes' last page: balance Spong's planar elbow arm upright with LQR.

The equilibrium q = (pi/2, 0) with gravity -y (both links straight up) is unstable: the
linear model about it (armkit.linearize, from the exact derivatives of the dynamics) has
a pole in the right half-plane, and the arm released 0.1 rad from it falls. An LQR gain
designed on that model, tau = tau0 - K (x - x0), brings it back."""

import sys
import tempfile
from pathlib import Path

import numpy as np

import armkit

folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="armkit-"))
robot = armkit.load("planar-2r")  # gravity [0, -9.81, 0]: "up" is +y
q_up = np.array([np.pi / 2, 0.0])

# 1. the linear model about the upright state: xdot = A dx + B du, x = [q; qd]
lin = armkit.linearize(robot, q_up)
print(f"about q0 = {np.round(q_up, 4)} (upright): an equilibrium: {lin.is_equilibrium}, "
      f"holding torque tau0 = {np.round(lin.tau0, 12) + 0.0}")  # fmt: skip
print("A =\n", np.round(lin.A, 4))
print("B =\n", np.round(lin.B, 4))
print(f"poles of the open loop: {np.round(lin.eigenvalues, 3)}")
assert lin.is_equilibrium and lin.eigenvalues[0].real > 0
print(f"a pole at {lin.eigenvalues[0].real:.3f} > 0: upright is unstable; "
      f"controllable: {lin.controllable}")  # fmt: skip

# 2. the LQR gain on that model, and the poles it gives the linear arm
lqr = armkit.LQR(lin, Q=np.diag([100.0, 100.0, 1.0, 1.0]), R=np.eye(2))
closed = lqr.closed_loop_eigenvalues
print("K =\n", np.round(lqr.K, 3))
print(f"poles of the closed loop A - B K: {np.round(closed, 3)}")
assert np.all(closed.real < 0)
print("every closed-loop pole has a negative real part")

# 3. the nonlinear arm, released 0.1 rad from upright: alone, and with the LQR
q0 = q_up + np.array([0.1, 0.0])
runs = {}
for name, tau in (("no control", None), ("LQR", lqr)):
    runs[name] = armkit.simulate(robot, q0, duration=4.0, method="rk4", dt=2e-3, tau=tau,
                                 joint_limits="ignore", progress=False)  # fmt: skip
p_up = armkit.fk(robot, q_up)[:3, 3]
fell = runs["no control"]
drop = p_up[1] - armkit.fk(robot, fell.q)[:, 1, 3].min()
print(f"\nno control: the tip drops {drop:.2f} m below upright within {fell.t[-1]:.0f} s: it falls")
assert drop > 1.0
held = runs["LQR"]
miss = np.linalg.norm(armkit.fk(robot, held.q[-1])[:3, 3] - p_up)
print(f"LQR: after {held.t[-1]:.0f} s the tip is {miss * 1e3:.3f} mm from upright "
      f"(max |tau| = {np.abs(held.tau).max():.1f} N m)")  # fmt: skip
assert miss < 1e-3
print("LQR returns the arm to within 1 mm of upright")

# 4. the picture: q1 - pi/2 and q2 for both runs
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, axes = plt.subplots(1, 2, figsize=(10, 3.5), sharex=True)
for ax, (name, tr) in zip(axes, runs.items(), strict=True):
    ax.plot(tr.t, tr.q[:, 0] - np.pi / 2, label="q1 - pi/2")
    ax.plot(tr.t, tr.q[:, 1], label="q2")
    ax.set(title=f"planar-2r from 0.1 rad off upright: {name}", xlabel="t (s)",
           ylabel="rad")  # fmt: skip
    ax.grid(True, alpha=0.3)
    ax.legend()
fig.tight_layout()
fig.savefig(folder / "lqr_balance.png", dpi=100)
print(f"wrote {folder / 'lqr_balance.png'}")
