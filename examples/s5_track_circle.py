"""Past the notes' last page: the PUMA 560's hand tracks a circle by resolved acceleration.

The task-space acceleration is xdd = J qdd + dJ/dt qd (armkit.jacobian,
armkit.bias_acceleration). Asking for xdd = xdd_d + Kd (xd_d - xd) + Kp e and solving for
qdd, then tau = D qdd + C qd + g (inverse dynamics), makes the pose error obey
e'' + Kd e' + Kp e = 0: it dies away however the arm moves."""

import sys
import tempfile
from pathlib import Path

import numpy as np

import armkit

folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="armkit-"))
puma = armkit.load("puma560")
rigid = tuple(lk.replace(viscous=0.0, coulomb=0.0) for lk in puma.links)
robot = puma.replace(links=rigid)  # (friction left out of plant and model alike)
q0 = np.array([0.0, -0.6, 0.4, 0.0, 0.8, 0.0])
T0 = armkit.fk(robot, q0)
radius, period = 0.1, 2.0
w = 2 * np.pi / period
centre = T0[:3, 3] - [radius, 0.0, 0.0]  # the circle starts where the hand is


def circle(t):
    """The hand's pose (orientation held), twist and its rate on the circle at time t."""
    c, s = np.cos(w * t), np.sin(w * t)
    T = T0.copy()
    T[:3, 3] = centre + radius * np.array([c, s, 0.0])
    xd = np.array([-radius * w * s, radius * w * c, 0.0, 0.0, 0.0, 0.0])
    xdd = np.array([-radius * w * w * c, -radius * w * w * s, 0.0, 0.0, 0.0, 0.0])
    return T, xd, xdd


ctrl = armkit.ResolvedAcceleration(robot, circle, kp=400.0, kd=40.0)
print(
    f"{robot.name}: the hand on a circle of radius {radius} m, once every {period:g} s, "
    "orientation held; it starts at rest on the circle"
)
run = armkit.simulate(robot, q0, duration=3.0, method="rk4", dt=2e-3, tau=ctrl,
                      joint_limits="ignore", progress=False)  # fmt: skip
p = armkit.fk(robot, run.q)[:, :3, 3]
p_d = np.array([circle(t)[0][:3, 3] for t in run.t])
error = np.linalg.norm(p - p_d, axis=1)
settled = run.t >= 1.0
print(f"position error: {error.max() * 1e3:.2f} mm at most (the start: the circle moves "
      f"off at {radius * w:.2f} m/s, the hand at rest), {error[settled].max() * 1e6:.3f} um "
      "after 1 s")  # fmt: skip
assert error[settled].max() < 1e-5
late = zip(run.t[settled], run.q[settled], strict=True)
turn = max(np.linalg.norm(ctrl.error(t, q)[3:]) for t, q in late)
print(f"orientation error after 1 s: {turn:.1e} rad")
assert turn < 1e-5
print("the error obeys e'' + Kd e' + Kp e = 0: it dies away, and the hand stays on the circle")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
ax1.plot(p_d[:, 0], p_d[:, 1], "k--", label="circle")
ax1.plot(p[:, 0], p[:, 1], label="hand")
ax1.set(title="the hand's path (x, y)", xlabel="x (m)", ylabel="y (m)", aspect="equal")
ax1.legend()
ax2.semilogy(run.t, np.maximum(error, 1e-12) * 1e3)
ax2.set(title="position error", xlabel="t (s)", ylabel="|p - p_d| (mm)")
ax2.grid(True, alpha=0.3)
fig.tight_layout()
fig.savefig(folder / "track_circle.png", dpi=100)
print(f"wrote {folder / 'track_circle.png'}")
