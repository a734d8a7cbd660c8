"""The arm as world-frame geometry, computed from armkit's public API (no drawing here).

:func:`scene` turns configurations into what a picture shows: the DH frames {0} ... {n}
(``armkit.fk_all``), the end effector (``armkit.fk``), each joint's axis, and the links as
one polyline through the frame origins. :func:`plane_of` decides whether an arm is planar
(every revolute axis parallel to one normal, every prismatic axis perpendicular to it) and
gives the plane's axes for a 2D picture.

Joint i's axis is the z axis of ``T_world_{i-1} @ pre_i`` (``Robot.joint_placements``:
``T_{i-1,i} = pre_i @ M(q_i) @ post_i`` with ``M`` a turn about or a slide along z). For a
DH robot the polyline also passes through the corner of the common normal, so a picture
shows the table's lengths: standard DH goes ``d_i`` along ``z_{i-1}``, then ``a_i`` along
``x_i``; modified DH goes ``a_{i-1}`` along ``x_{i-1}``, then ``d_i`` along ``z_i``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..kinematics import fk_all
from ..model import Robot
from . import checks

Array = NDArray[np.float64]

#: Axes within this (radians, about) count as parallel or perpendicular for planarity.
PLANAR_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class ArmScene:
    """World-frame geometry of an arm at configurations ``q (..., n)``.

    Attributes:
        q: the configurations, ``(..., n)``.
        frames: ``T_world_i`` of frames {0} ... {n}, ``(..., n+1, 4, 4)``.
        ee: ``T_world_ee`` (the tool included), ``(..., 4, 4)``.
        joints: joint i's frame before it moves, ``T_world_{i-1} @ pre_i``,
            ``(..., n, 4, 4)``: its z axis is the joint axis, its origin a point of it.
        sliders: where each joint's moving side is, ``(..., n, 3)``: the joint's origin
            moved ``q_i`` along its axis for a prismatic joint, the origin itself otherwise.
        path: the links as one polyline, ``(..., P, 3)``.
        path_frame: for each vertex of ``path``, the index of the frame whose origin it is,
            or -1 (the world origin, a corner of a common normal, a joint point, the tool).
        joint_types: ``"revolute"`` or ``"prismatic"`` per joint.
        base_moved: the base transform is not the identity (world and {0} differ).
        tool_moved: the tool transform is not the identity (ee and {n} differ).
    """

    q: Array
    frames: Array
    ee: Array
    joints: Array
    sliders: Array
    path: Array
    path_frame: NDArray[np.int64]
    joint_types: tuple[str, ...]
    base_moved: bool
    tool_moved: bool

    def at(self, index: int | tuple[int, ...]) -> ArmScene:
        """The scene of one configuration of the batch."""
        return ArmScene(
            q=self.q[index],
            frames=self.frames[index],
            ee=self.ee[index],
            joints=self.joints[index],
            sliders=self.sliders[index],
            path=self.path[index],
            path_frame=self.path_frame,
            joint_types=self.joint_types,
            base_moved=self.base_moved,
            tool_moved=self.tool_moved,
        )

    def size(self) -> float:
        """A length scale of the picture: the longest polyline of the batch (m), at least
        1 mm (a robot folded onto one point still gets visible triads)."""
        seg = np.linalg.norm(np.diff(self.path, axis=-2), axis=-1).sum(axis=-1)
        return float(max(np.max(seg), 1e-3))


def scene(robot: Robot, q: Any) -> ArmScene:
    """The geometry of ``robot`` at configurations ``q (..., n)``."""
    checks.check_robot(robot, "armkit.plot.scene")
    q = checks.check_configurations(robot, q, "armkit.plot.scene")
    F = fk_all(robot, q)  # (..., n+1, 4, 4): T_world_0 ... T_world_n
    T_ee = F[..., -1, :, :] @ robot.tool  # (..., 4, 4): T_world_ee = T_world_n T_n_ee
    pre, _ = robot.joint_placements  # (n, 4, 4)
    J = F[..., :-1, :, :] @ pre  # (..., n, 4, 4): joint i's frame, z = its axis
    prismatic = np.array([t == "prismatic" for t in robot.joint_types])
    o, x = F[..., :3, 3], F[..., :3, 0]  # (..., n+1, 3): origins o_i and x axes x_i
    p_joint, z = J[..., :3, 3], J[..., :3, 2]  # (..., n, 3): a point of axis i, its direction
    sliders = p_joint + np.where(prismatic, q, 0.0)[..., None] * z

    verts: list[Array] = []
    ids: list[int] = []

    def add(p: Array, frame: int = -1) -> None:
        verts.append(p)
        ids.append(frame)

    base_moved = not np.allclose(robot.base, np.eye(4), rtol=0, atol=1e-12)
    tool_moved = not np.allclose(robot.tool, np.eye(4), rtol=0, atol=1e-12)
    if base_moved:
        add(np.zeros(o[..., 0, :].shape))  # the world origin
    add(o[..., 0, :], 0)
    for i in range(robot.n):  # joint i+1 moves link i+1; o[..., i] is o_{i}
        if robot.convention == "modified":  # a_{i-1} along x_{i-1}, then d_i along z_i
            a = np.sum((p_joint[..., i, :] - o[..., i, :]) * x[..., i, :], axis=-1)
            add(o[..., i, :] + a[..., None] * x[..., i, :])
        add(p_joint[..., i, :])
        add(sliders[..., i, :])
        if robot.convention == "standard":  # d_i along z_{i-1}, then a_i along x_i
            d = np.sum((o[..., i + 1, :] - sliders[..., i, :]) * z[..., i, :], axis=-1)
            add(sliders[..., i, :] + d[..., None] * z[..., i, :])
        add(o[..., i + 1, :], i + 1)
    if tool_moved:
        add(T_ee[..., :3, 3])
    return ArmScene(
        q=q,
        frames=F,
        ee=T_ee,
        joints=J,
        sliders=sliders,
        path=np.stack(verts, axis=-2),
        path_frame=np.array(ids, dtype=np.int64),
        joint_types=robot.joint_types,
        base_moved=base_moved,
        tool_moved=tool_moved,
    )


@dataclass(frozen=True, eq=False)
class Plane:
    """The plane of a planar arm's picture.

    Attributes:
        normal: unit vector toward the viewer, ``(3,)``; ``normal = e1 x e2``.
        e1, e2: the picture's horizontal and vertical axes in world coordinates, ``(3,)``.
        labels: axis labels of the picture.
    """

    normal: Array
    e1: Array
    e2: Array
    labels: tuple[str, str]

    @property
    def basis(self) -> Array:
        """``[e1; e2]``, ``(2, 3)``: picture coordinates are ``basis @ p_world``."""
        return np.stack([self.e1, self.e2])

    def project(self, p: Array) -> Array:
        """World points ``(..., 3)`` -> picture coordinates ``(..., 2)``."""
        return np.asarray(p) @ self.basis.T


_WORLD = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}


def plane_from_normal(k: Array) -> Plane:
    """The picture plane with normal ``±k``: the world's x-y, x-z or y-z plane when ``k``
    is a world axis (looking down z, or along y or x with z up), otherwise with world z
    (or y) projected onto the plane pointing up."""
    k = np.asarray(k, dtype=float) / np.linalg.norm(k)
    for a, b, c in (("x", "y", "z"), ("x", "z", "y"), ("y", "z", "x")):
        if abs(k @ _WORLD[c]) > 1 - 1e-9:
            e1, e2 = _WORLD[a], _WORLD[b]
            return Plane(np.cross(e1, e2), e1, e2, (f"{a} (m)", f"{b} (m)"))
    up = _WORLD["z"] - (_WORLD["z"] @ k) * k
    if np.linalg.norm(up) < 1e-6:  # pragma: no cover - k is z, handled above
        up = _WORLD["y"] - (_WORLD["y"] @ k) * k
    e2 = up / np.linalg.norm(up)
    e1 = np.cross(e2, k)
    names = tuple("along [" + ", ".join(f"{v:.3g}" for v in e + 0.0) + "] (m)" for e in (e1, e2))
    return Plane(k, e1, e2, (names[0], names[1]))


def planarity_samples(robot: Robot, q: Any = None) -> Array:
    """The configurations :func:`plane_of` looks at, ``(S, n)``: up to 8 of ``q`` (any
    batch shape, evenly spread), then three fixed random ones within the joint limits."""
    samples = []
    if q is not None:
        Q = checks.check_configurations(robot, q, "armkit.plot.plane_of").reshape(-1, robot.n)
        if len(Q):
            samples.append(Q[np.linspace(0, len(Q) - 1, min(len(Q), 8)).astype(int)])
    samples.append(robot.random_q(3, seed=20260101))
    return np.concatenate(samples)


def plane_of(robot: Robot, q: Any = None) -> Plane | None:
    """The plane of a planar arm, or None.

    An arm is planar when, at ``q`` (any batch shape) and at three fixed random
    configurations within its limits, every revolute axis is parallel to one normal and
    every prismatic axis perpendicular to it (a chain of prismatic joints only: when their
    axes span at most a plane). Its links then move in parallel planes, drawn as one.
    """
    checks.check_robot(robot, "armkit.plot.plane_of")
    return plane_from_scene(robot, scene(robot, planarity_samples(robot, q)))


def plane_from_scene(robot: Robot, sc: ArmScene) -> Plane | None:
    """:func:`plane_of` from the scene of :func:`planarity_samples` (or more)."""
    z = sc.joints[..., :3, 2].reshape(-1, robot.n, 3)  # (S, n, 3): joint axes in the world
    revolute = np.array([t == "revolute" for t in robot.joint_types])
    if revolute.any():
        k = z[0, int(np.argmax(revolute))]
        if np.any(np.linalg.norm(np.cross(z[:, revolute], k), axis=-1) > PLANAR_TOL):
            return None
        if np.any(np.abs(z[:, ~revolute] @ k) > PLANAR_TOL):
            return None
        return plane_from_normal(k)
    dirs = z.reshape(-1, 3)  # prismatic only: the axes never turn
    _, s, Vt = np.linalg.svd(dirs)
    if s.size >= 3 and s[2] > PLANAR_TOL * s[0]:
        return None
    if s.size >= 2 and s[1] > PLANAR_TOL * s[0]:
        k = Vt[-1]  # the SVD's sign is arbitrary (it changes with the samples): fix it
        return plane_from_normal(k if k[np.argmax(np.abs(k))] > 0 else -k)
    u = dirs[0]  # one direction: a plane containing it, a world plane if one does
    for c in ("z", "y", "x"):
        if abs(u @ _WORLD[c]) < PLANAR_TOL:
            return plane_from_normal(_WORLD[c])
    return plane_from_normal(np.cross(u, _WORLD["x"] if abs(u[0]) < 0.9 else _WORLD["y"]))
