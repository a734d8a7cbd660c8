"""The 3D scene of a view: one viser node per link and per frame, posed from a
:class:`~armkit.viewer.readouts.Readouts`.

Nodes (names are the browser test's handles on them):

- ``/armkit/links/k`` (k = 0..n): at ``T_world_k``; under it the link's meshes (the URDF's
  visuals, ``.../mesh/j``) or its stick figure (``.../stick/j``), fixed in frame {k}, and
  frame {k} itself, ``.../frame``: x/y/z axes in red/green/blue, labelled ``{k}``; under
  link n also the tool frame ``.../ee`` (at ``Robot.tool``). A move poses the n + 1 link
  nodes and nothing under them.
- ``/armkit/travel/i``: the travel of prismatic joint i, posed and stretched per move.
- ``/armkit/jacobian/linear`` and ``/angular``: the columns of ``J_v`` and ``J_omega`` as
  arrows from the end effector (column i is the end effector's velocity when joint i
  alone moves at unit speed, notes §3).
- ``/armkit/ellipsoids/velocity`` and ``/force``: ``{J_v qd : |qd| <= 1}`` and
  ``{f : |J_v^T f| <= 1}`` at the end effector (same axes, inverse radii).
- ``/armkit/workspace``: reachable positions, sampled once in a batch, coloured by the
  manipulability of the position rows.

The scales of the arrows and ellipsoids are fixed for the session (so that a change of
configuration shows as a change of size) and shown in the panel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..kinematics import fk
from ..model import Robot
from ..singularity import manipulability
from .meshes import LINK_COLOR, Part, travel_pose, unit_bar
from .readouts import Readouts

Array = NDArray[np.float64]

#: Workspace samples (one batch of fk and manipulability).
WORKSPACE_SAMPLES = 4000
LINEAR_COLOR = (197, 27, 125)
ANGULAR_COLOR = (0, 150, 160)
VELOCITY_COLOR = (123, 50, 148)
FORCE_COLOR = (230, 97, 1)

TOGGLES = ("frames", "jacobian", "velocity_ellipsoid", "force_ellipsoid", "workspace", "meshes")


def round_scale(x: float) -> float:
    """``x`` rounded down to 1, 2 or 5 times a power of ten (a scale a reader takes in)."""
    if not (x > 0 and math.isfinite(x)):
        return 1.0
    ten = 10.0 ** math.floor(math.log10(x))
    return ten * max(m for m in (1, 2, 5) if m * ten <= x * (1 + 1e-12))


@dataclass(frozen=True)
class Scales:
    """Metres drawn per unit: ``velocity`` per m/s (J_v columns, velocity ellipsoid),
    ``angular`` per rad/s (J_omega columns), ``force`` per newton (force ellipsoid);
    ``size`` the arm's length scale, m."""

    size: float
    velocity: float
    angular: float
    force: float


def choose_scales(robot: Robot, r: Readouts, size: float) -> Scales:
    s = r.report.linear.singular_values if r.report.linear is not None else r.report.singular_values
    v = round_scale(0.3 * size / max(float(s[0]), 1e-12))
    finite = r.force.radii[np.isfinite(r.force.radii)]
    f = round_scale(0.3 * size / float(finite.max())) if finite.size else 1.0
    return Scales(size=size, velocity=v, angular=round_scale(0.25 * size), force=f)


def wxyz(R: Array) -> Array:
    """Unit quaternions ``(..., 4)`` (w first, viser's order) of rotations ``(..., 3, 3)``."""
    from viser.transforms import SO3

    return np.asarray(SO3.from_matrix(R).wxyz, dtype=float)


def _proper(U: Array) -> Array:
    """``U`` with its last column flipped if needed, so that it is a rotation."""
    return U if np.linalg.det(U) > 0 else U * np.array([1.0, 1.0, -1.0])


class Scene:
    """The scene's nodes for ``robot``, built at ``r`` (see the module's docstring)."""

    def __init__(
        self,
        server: Any,
        robot: Robot,
        meshes: list[Part],
        stick: list[Part],
        r: Readouts,
        scales: Scales,
    ):
        self.server, self.robot, self.scales = server, robot, scales
        sc = server.scene
        size = scales.size
        n = robot.n
        self.links = [sc.add_frame(f"/armkit/links/{k}", show_axes=False) for k in range(n + 1)]
        self.meshes = [self._part(p, f"mesh/{j}") for j, p in enumerate(meshes)]
        self.stick = [self._part(p, f"stick/{j}") for j, p in enumerate(stick)]
        if self.meshes:  # the meshes stand for the links; the stick figure is a toggle away
            for h in self.stick:
                h.visible = False
        self.prismatic = [i for i, t in enumerate(robot.joint_types) if t == "prismatic"]
        bar = unit_bar(size / 60)  # along z, 1 long: stretched to the travel
        self.travel = {
            i: sc.add_mesh_simple(f"/armkit/travel/{i + 1}", *bar, color=LINK_COLOR)
            for i in self.prismatic
        }
        axes = dict(axes_length=0.12 * size, axes_radius=0.006 * size, origin_radius=0.01 * size)
        self.frames = [sc.add_frame(f"/armkit/links/{k}/frame", **axes) for k in range(n + 1)]
        T = robot.tool
        self.ee = sc.add_frame(f"/armkit/links/{n}/ee", axes_length=0.18 * size,
                               axes_radius=0.008 * size, origin_radius=0.014 * size,
                               wxyz=wxyz(T[:3, :3]), position=T[:3, 3])  # fmt: skip
        for k in range(n + 1):
            sc.add_label(f"/armkit/links/{k}/frame/label", f"{{{k}}}", font_screen_scale=0.7)
        sc.add_label(f"/armkit/links/{n}/ee/label", "ee", font_screen_scale=0.7)
        head = 0.04 * size
        arrows = dict(shaft_radius=0.006 * size, head_radius=0.015 * size, head_length=head)
        zero = np.zeros((n, 2, 3))
        self.linear = sc.add_arrows("/armkit/jacobian/linear", zero, LINEAR_COLOR, **arrows)
        self.angular = sc.add_arrows("/armkit/jacobian/angular", zero, ANGULAR_COLOR, **arrows)
        self.velocity = sc.add_icosphere("/armkit/ellipsoids/velocity", radius=1.0,
                                         color=VELOCITY_COLOR, opacity=0.35)  # fmt: skip
        self.force = sc.add_icosphere("/armkit/ellipsoids/force", radius=1.0, color=FORCE_COLOR,
                                      opacity=0.25)  # fmt: skip
        self.workspace: Any = None
        self.shown = {name: False for name in TOGGLES}
        self.shown["frames"] = True
        self.shown["meshes"] = bool(self.meshes)
        for h in (self.linear, self.angular, self.velocity, self.force):
            h.visible = False
        self.update(r)

    def _part(self, p: Part, name: str) -> Any:
        T = p.T_frame_part
        return self.server.scene.add_mesh_simple(
            f"/armkit/links/{p.frame}/{name}",
            p.vertices.astype(np.float32),
            p.faces.astype(np.uint32),
            color=p.color,
            opacity=None if p.opacity >= 1 else p.opacity,
            wxyz=wxyz(T[:3, :3]),
            position=T[:3, 3],
        )

    # ------------------------------------------------------------------------- per move
    def update(self, r: Readouts) -> None:
        """Pose every node for ``r``."""
        n = self.robot.n
        F = r.frames
        Q = wxyz(F[:, :3, :3])
        for k in range(n + 1):  # the frames, meshes and sticks ride on these
            self.links[k].wxyz = Q[k]
            self.links[k].position = F[k, :3, 3]
        pre, _ = self.robot.joint_placements
        for i in self.prismatic:
            T, length = travel_pose(F[i], pre[i], float(r.q[i]))
            h = self.travel[i]
            h.visible = length > 1e-9
            h.wxyz = wxyz(T[:3, :3])
            h.position = T[:3, 3]
            h.scale = (1.0, 1.0, max(length, 1e-9))
        p = r.T_world_ee[:3, 3]
        s = self.scales
        if self.shown["jacobian"]:
            self.linear.points = np.stack([np.tile(p, (n, 1)), p + s.velocity * r.J[:3].T], 1)
            self.angular.points = np.stack([np.tile(p, (n, 1)), p + s.angular * r.J[3:].T], 1)
        if self.shown["velocity_ellipsoid"] or self.shown["force_ellipsoid"]:
            U = _proper(r.force.axes)
            q_axes = wxyz(U)
            radii = r.force.radii  # 1 / sigma along the columns of U (inf where sigma ~ 0)
            tiny = s.size / 500
            with np.errstate(divide="ignore"):
                sigma = np.where(np.isfinite(radii), 1.0 / radii, 0.0)
            for h, axes, on in (
                (self.velocity, s.velocity * sigma, self.shown["velocity_ellipsoid"]),
                (
                    self.force,
                    np.minimum(s.force * radii, 3 * s.size),
                    self.shown["force_ellipsoid"],
                ),
            ):
                if on:
                    h.wxyz = q_axes
                    h.position = p
                    h.scale = tuple(float(x) for x in np.maximum(axes, tiny))

    def show(self, name: str, on: bool, r: Readouts) -> None:
        """Show or hide a toggle's nodes (posing them first)."""
        self.shown[name] = on
        if name == "frames":
            for h in (*self.frames, self.ee):
                h.visible = on
        elif name == "jacobian":
            self.linear.visible = self.angular.visible = on
        elif name == "velocity_ellipsoid":
            self.velocity.visible = on
        elif name == "force_ellipsoid":
            self.force.visible = on
        elif name == "meshes":
            for h in self.meshes:
                h.visible = on
            for h in self.stick:
                h.visible = not on or not self.meshes
        elif name == "workspace":
            if on and self.workspace is None:
                self.workspace = self._workspace()
            if self.workspace is not None:
                self.workspace.visible = on
        self.update(r)

    def _workspace(self) -> Any:
        """The reachable positions of WORKSPACE_SAMPLES configurations within the limits,
        one batch of fk and of manipulability (position rows), yellow where it is high."""
        Q = self.robot.random_q(WORKSPACE_SAMPLES, seed=20261222)
        P = fk(self.robot, Q)[:, :3, 3]
        w = manipulability(self.robot, Q, rows="position")
        t = w / w.max() if w.max() > 0 else w
        low, high = np.array([40, 60, 170]), np.array([250, 220, 40])
        colors = (low + t[:, None] * (high - low)).astype(np.uint8)
        return self.server.scene.add_point_cloud(
            "/armkit/workspace", P.astype(np.float32), colors, point_size=self.scales.size / 120
        )
