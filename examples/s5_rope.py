"""A long chain: a rope of 50 rigid segments, hanging from a pin and released sideways.

    python examples/s5_rope.py [FOLDER]      (the picture; default: a new temporary folder)

A rope or a cable is often modelled as a chain of short rigid segments joined by free
pins: a serial chain like an arm's, of 50 links here, moving in the vertical x-y plane
(gravity -y). Its equations of motion are the notes' §5 ones, D(q) qdd + C(q, qd) qd +
g(q) = 0, with a 50 x 50 mass matrix. armkit's forward dynamics takes Featherstone's
articulated-body algorithm for a chain this long (O(n) per step rather than the O(n^3)
of factoring D), so 2 s of RK4 at 1 ms (8,000 evaluations of qdd) take a fraction of a
second.

Nothing pushes and nothing rubs, so K + P stays what it was at the release: how well it
stays is the integrator's error. It is far larger than a six-joint arm's at the same step:
the rope's short segments and its tip, which whips round (the pins by it turn at over
100 rad/s), make motions much faster than an arm's, and RK4's error grows with the fourth
power of the step times their speed (halving the step cuts it sixteenfold: checked below).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

import armkit

folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="armkit-"))
folder.mkdir(parents=True, exist_ok=True)

SEGMENTS, LENGTH, MASS = 50, 2.0, 1.0  # a 2 m, 1 kg rope
l, m = LENGTH / SEGMENTS, MASS / SEGMENTS
segment = dict(
    joint="revolute", a=l, alpha=0.0, d=0.0, theta=0.0, mass=m, com=[-l / 2, 0.0, 0.0],
    inertia=np.diag([0.0, m * l * l / 12, m * l * l / 12]),  # a thin rod about its middle
)  # fmt: skip
rope = armkit.Robot.from_dh([segment] * SEGMENTS, convention="standard", name="rope",
                            gravity=[0.0, -9.81, 0.0])  # fmt: skip
print(f"a rope of {rope.n} segments of {100 * l:.0f} cm and {1000 * m:.0f} g on free pins")

# Held straight out at 60 degrees from hanging straight down, and let go: the first joint
# sets the rope's angle, the others (the bends between segments) start straight.
q0 = np.zeros(rope.n)
q0[0] = -np.pi / 2 + np.radians(60.0)
opts = dict(method="rk4", dt=1e-3, friction=False, joint_limits="ignore", progress=False)
tr = armkit.simulate(rope, q0, duration=2.0, **opts)
print(f"released at 60 degrees, 2 s of RK4 at dt = 1 ms: {tr.status[0]}, {tr.steps} steps")

# Where the tip went, and the energy: passive, so the balance is the drift of K + P.
tip = armkit.fk(rope, tr.q)[:, :2, 3]
low = tip[:, 1].argmin()
print(f"the tip falls to y = {tip[low, 1]:.3f} m at t = {tr.t[low]:.2f} s "
      f"(the rope is {LENGTH:.0f} m long: it cannot go below -{LENGTH:.0f} m)")  # fmt: skip
assert tr.completed and tip[:, 1].min() >= -LENGTH - 1e-9
bal = tr.energy_balance
print(f"rope: K + P = {tr.energy[0]:.4f} J at release; {bal.explain()}")
assert bal.passive and bal.ok

# The same step on a six-joint arm: the PUMA 560 without its friction, released from a
# pose held out against gravity; and the rope again at half the step.
puma = armkit.load("puma560")
arm = armkit.simulate(puma, [0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0], duration=2.0, **opts)
finer = armkit.simulate(rope, q0, duration=2.0, **{**opts, "dt": 5e-4})
drift_rope, drift_arm = bal.relative, arm.energy_balance.relative
drift_finer = finer.energy_balance.relative
print(f"relative energy drift at dt = 1 ms: rope {drift_rope:.1e}, PUMA 560 {drift_arm:.1e}; "
      f"the rope at 0.5 ms {drift_finer:.1e} ({drift_rope / drift_finer:.0f}x less)")  # fmt: skip
print(f"the rope's pins turn at up to {np.abs(tr.qd).max():.0f} rad/s (the bends by the "
      f"whipping tip), the PUMA's joints at up to {np.abs(arm.qd).max():.1f} rad/s")  # fmt: skip
assert drift_rope / drift_finer > 12  # RK4: fourth order
assert drift_rope > drift_arm  # said above: the rope is the harder problem
print("RK4's fourth order: half the step, about a sixteenth of the drift")

# The picture: the rope every 0.25 s (the pin at the origin), drawn from its joints'
# positions (armkit.fk_all: the origins of frames {0} ... {n}).
import matplotlib  # noqa: E402  (after the numbers: the picture is the last thing)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

times = np.arange(0.0, 2.0 + 1e-9, 0.25)
rows = [int(np.argmin(abs(tr.t - t))) for t in times]
points = armkit.fk_all(rope, tr.q[rows])[:, :, :2, 3]  # (instants, n + 1, xy)
fig, ax = plt.subplots(figsize=(7.5, 4.5), dpi=100, layout="constrained")
colours = plt.cm.viridis(np.linspace(0, 1, len(rows)))
for k, (row, xy) in enumerate(zip(rows, points, strict=True)):
    ax.plot(xy[:, 0], xy[:, 1], "-", color=colours[k], lw=1.5, label=f"t = {tr.t[row]:.2f} s",
            gid="rope")  # fmt: skip
ax.plot([0], [0], "ks", ms=6)
ax.set_aspect("equal")
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.set_title(f"a {rope.n}-segment rope released at 60 degrees (RK4, dt = 1 ms)")
ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
picture = folder / "rope.png"
fig.savefig(picture)
drawn = [line.get_xydata() for line in ax.get_lines() if line.get_gid() == "rope"]
assert all(np.array_equal(d, xy) for d, xy in zip(drawn, points, strict=True))
assert np.allclose(points[:, -1], tip[rows], atol=1e-12)  # its last point is the tip
print(f"wrote {picture}: the rope every 0.25 s, drawn through its {rope.n + 1} joints")
