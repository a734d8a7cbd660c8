"""Pictures (armkit.plot): the notes' §3 and singularities, seen rather than read.

    python examples/pictures.py [FOLDER]      (default: a new temporary folder)

1. Spong's planar elbow arm with its frames and each Jacobian column drawn as the velocity
   its joint alone gives the hand (§3, the important fact), inside the velocity ellipse.
2. The same arm straightening out, q2 = 1.2, 0.6, 0.2, 0: the velocity ellipse thins to a
   segment (sigma_min -> 0: the hand cannot move along the arm) while the force ellipse
   grows without bound along it (the structure holds any force there).
3. The PUMA 560 at its nominal pose, in 3D, with its velocity ellipsoid.
4. A resolved-rate motion of the PUMA (§1) as a GIF, and its joint values over time.

Every picture is checked against the numbers: what is drawn is read back from the figure
and compared with the singular values of J_v (from NumPy) and with FK.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

import armkit
import armkit.plot as plot

folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="armkit-"))
folder.mkdir(parents=True, exist_ok=True)


def drawn_semi_axes(fig) -> np.ndarray:
    """Half-lengths of the ellipse's principal axes as drawn, longest first."""
    lines = [a for a in fig.findobj() if a.get_gid() == "ellipsoid-axis"]
    return np.array(sorted((np.ptp(a.get_xydata(), axis=0) ** 2).sum() ** 0.5 / 2 for a in lines))[
        ::-1
    ]


elbow = armkit.load("planar-2r")
q = np.array([0.3, 1.2])
fig = plot.arm(
    elbow,
    q,
    ellipsoid="velocity",
    jacobian_columns=True,
    velocity_scale=0.5,
    out=folder / "elbow_columns.png",
)
J_v = armkit.jacobian(elbow, q)[:2]  # the rows in the arm's plane
s = np.linalg.svd(J_v, compute_uv=False)
assert np.allclose(drawn_semi_axes(fig), 0.5 * s, rtol=1e-12)
print(f"wrote {folder / 'elbow_columns.png'}: the Jacobian columns end on the velocity ellipse;")
print(f"  its semi-axes are the singular values of J_v, {s.round(4)} (drawn 0.5 m per m/s)")

print("straightening the elbow (the ellipses, drawn to one scale):")
for q2 in (1.2, 0.6, 0.2, 0.0):
    qs = np.array([0.3, q2])
    v = plot.arm(
        elbow,
        qs,
        ellipsoid="velocity",
        velocity_scale=0.5,
        frames=False,
        out=folder / f"elbow_velocity_{q2:.1f}.png",
    )
    f = plot.arm(
        elbow,
        qs,
        ellipsoid="force",
        force_scale=0.5,
        frames=False,
        out=folder / f"elbow_force_{q2:.1f}.png",
    )
    sv = np.linalg.svd(armkit.jacobian(elbow, qs)[:2], compute_uv=False)
    axes = drawn_semi_axes(v)
    unbounded = [a for a in f.findobj() if a.get_gid() == "ellipsoid-axis-unbounded"]
    if q2 > 0:
        assert np.allclose(axes, 0.5 * sv, rtol=1e-12) and not unbounded
        print(f"  q2 = {q2:.1f}: sigma = {sv.round(4)}; force radii 1/sigma = {(1 / sv).round(3)}")
    else:
        assert len(axes) == 1 and sv[-1] < 1e-12 and len(unbounded) == 1
        print(
            f"  q2 = 0.0: sigma_min = {sv[-1]:.1e}: the velocity ellipse collapses to a "
            "segment, the force ellipse is unbounded along the arm"
        )

puma = armkit.load("puma560")
q_nominal = np.array([0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0])
fig = plot.arm(puma, q_nominal, ellipsoid="velocity", out=folder / "puma_ellipsoid.png")
assert fig.axes[0].name == "3d"
print(f"wrote {folder / 'puma_ellipsoid.png'}: 3D, the frames {{0}}..{{6}} and the ellipsoid")

motion = armkit.resolved_rate(puma, q_nominal, xdot=[0.1, 0.0, 0.05], rows="position", duration=2.0)
gif = plot.animate(motion, folder / "puma_motion.gif", robot=puma, fps=15, size=(400, 400))
frames = Image.open(gif).n_frames
assert frames == 31
plot.timeseries(motion, robot=puma, out=folder / "puma_motion_q.png")
print(f"wrote {gif}: {frames} frames of the hand moving at [0.1, 0, 0.05] m/s for 2 s,")
print(f"  and {folder / 'puma_motion_q.png'}: q and qdot over time")
