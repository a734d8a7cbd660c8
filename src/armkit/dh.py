"""A standard DH table for a serial chain: :func:`dh_from_chain` (``Robot.to_dh()``).

The classic construction (Spong, Hutchinson and Vidyasagar, *Robot Modeling and Control*,
§3.4) from the joint axes as lines in space, at ``q = 0``:

- ``z_{i-1}`` lies along joint i's axis (its positive direction, so ``q`` keeps its sign);
- ``x_i`` lies along the common normal of ``z_{i-1}`` and ``z_i``, from the first to the
  second, and ``o_i`` where it meets ``z_i``; where the axes meet, ``x_i`` is
  ``z_{i-1} x z_i`` and ``o_i`` the point where they meet; where they are parallel,
  ``o_i`` is the foot of the perpendicular from ``o_{i-1}`` (so ``d_i = 0``);
- frame {0} is the chain's own frame {0} when its z is joint 1's axis, otherwise a frame
  on that axis; ``base`` takes up the difference;
- frame {n} is the end effector when it obeys the DH rules, else the chain's frame {n}
  when that does, else a frame at the end effector with ``z_n`` along ``z_{n-1}``;
  ``tool`` takes up the difference.

Each frame {i} is kept where the chain already has a frame that obeys the rules
(``x_i`` perpendicular to ``z_{i-1}`` and meeting it), so a chain made from a DH table
gets that table's frames back. Centres of mass and inertias are re-expressed in the new
frames; ``q``, the limits and everything else stay as they are. A table exists for every
chain of revolute and prismatic joints; what can fail is the arithmetic: two axes within
about 1e-9 rad of parallel but not parallel put the common normal kilometres away, where
DH is ill-conditioned (a small error in an axis moves ``d`` a lot: why Hayati added a
parameter for calibration). The result is checked against the chain at several
configurations, and a table that does not match to 1e-9 is refused with the reason.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import ModelError
from .model import Robot

__all__ = ["dh_from_chain"]

PARALLEL = 1e-9  # sin of the angle under which two axes count as parallel
TOL = 1e-9  # the table must reproduce the chain's frames to this (times the robot's size)


def _frame(o: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 0], T[:3, 2] = x, z
    T[:3, 1] = np.cross(z, x)
    T[:3, 3] = o
    return T


def _unit_perp(v: np.ndarray, z: np.ndarray) -> np.ndarray | None:
    """``v`` made perpendicular to the unit ``z`` and unit length, or None if it is along z."""
    w = v - (v @ z) * z
    n = float(np.linalg.norm(w))
    return w / n if n > 1e-9 else None


def _obeys(
    D_prev: np.ndarray, F: np.ndarray, p: np.ndarray | None, u: np.ndarray | None, size: float
) -> bool:
    """Whether frame ``F`` can be DH frame {i} after ``D_prev``: z along the next axis
    (through ``p`` along ``u``; None for the last frame), x perpendicular to ``z_{i-1}``,
    and ``o_i - o_{i-1}`` in the plane of ``z_{i-1}`` and ``x_i``."""
    z_prev, o_prev = D_prev[:3, 2], D_prev[:3, 3]
    x, z, o = F[:3, 0], F[:3, 2], F[:3, 3]
    if u is not None and p is not None:
        if z @ u < 1 - 1e-12 or np.linalg.norm(np.cross(o - p, u)) > 1e-12 * size:
            return False
    return abs(x @ z_prev) < 1e-12 and abs((o - o_prev) @ np.cross(z_prev, x)) < 1e-12 * size


def _next_frame(D_prev: np.ndarray, p: np.ndarray, u: np.ndarray, size: float) -> np.ndarray:
    """DH frame {i} with z along the line through ``p`` along ``u``."""
    z_prev, o_prev, x_prev = D_prev[:3, 2], D_prev[:3, 3], D_prev[:3, 0]
    w = np.cross(z_prev, u)
    s = float(np.linalg.norm(w))
    if s > PARALLEL:  # skew or meeting: the common normal
        r = p - o_prev
        c = float(z_prev @ u)
        d1, d2 = float(r @ z_prev), float(r @ u)
        t = (c * d1 - d2) / (s * s)  # 1 - c^2, without its cancellation
        o = p + t * u
        return _frame(o, _sign(w / s, x_prev, o - o_prev), u)
    o = p + ((o_prev - p) @ u) * u  # parallel: the foot of the perpendicular from o_{i-1}
    x = _unit_perp(o - o_prev, u) if np.linalg.norm(o - o_prev) > 1e-12 * size else None
    if x is None:
        x = _unit_perp(x_prev, u)
        assert x is not None  # x_prev is perpendicular to z_prev, which is along u
    return _frame(o, _sign(x, x_prev, o - o_prev), u)


def _sign(x: np.ndarray, x_prev: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``x`` or ``-x``: the one nearer ``x_{i-1}`` (so that the table's theta offset is in
    (-pi/2, pi/2)); where both are as near, the one with ``a_i = r . x >= 0``."""
    c = float(x @ x_prev)
    if abs(c) > 1e-12:
        return x if c > 0 else -x
    return x if r @ x >= 0 else -x


def _chain_frames(robot: Robot, q: np.ndarray) -> list[np.ndarray]:
    """Frames {0}..{n} in frame {0}'s coordinates at ``q`` (numpy, from the factors)."""
    pre, post = robot.joint_placements
    T = np.eye(4)
    out = [T]
    for i, lk in enumerate(robot.links):
        M = np.eye(4)
        if lk.is_revolute:
            c, s = math.cos(q[i]), math.sin(q[i])
            M[:2, :2] = [[c, -s], [s, c]]
        else:
            M[2, 3] = q[i]
        T = T @ pre[i] @ M @ post[i]
        out.append(T)
    return out


def dh_from_chain(robot: Robot) -> Robot:
    """An equivalent standard-DH robot: the same ``q``, FK, Jacobians and dynamics.

    A standard-DH robot is returned as it is. Link i of the result is link i of ``robot``
    (its name, limits, friction, armature; its centre of mass and inertia re-expressed in
    the new frame {i}); ``base`` and ``tool`` change so that ``T_world_ee`` does not.

    Raises:
        ModelError: the table would not reproduce the chain to 1e-9 (two joint axes nearly,
            but not exactly, parallel); the message names the joints.
    """
    if robot.convention == "standard":
        return robot
    n = robot.n
    pre, _ = robot.joint_placements
    F = _chain_frames(robot, np.zeros(n))
    size = 1.0 + max(float(np.abs(T[:3, 3]).max()) for T in F)
    size = max(size, 1.0 + float(np.abs(robot.tool[:3, 3]).max()))
    axes = [(F[i] @ pre[i])[:, [3, 2]][:3].T for i in range(n)]  # per joint: (point, dir)
    p1, u1 = axes[0]
    if F[0][:3, 2] @ u1 > 1 - 1e-12 and np.linalg.norm(np.cross(-p1, u1)) < 1e-12 * size:
        D = [np.eye(4)]
    else:
        o = p1 + ((-p1) @ u1) * u1
        x = _unit_perp(np.array([1.0, 0, 0]), u1)
        if x is None:
            x = _unit_perp(np.array([0, 1.0, 0]), u1)
        D = [_frame(o, x, u1)]
    for i in range(1, n):
        p, u = axes[i]
        D.append(F[i] if _obeys(D[-1], F[i], p, u, size) else _next_frame(D[-1], p, u, size))
    ee = F[n] @ robot.tool
    if _obeys(D[-1], ee, None, None, size):
        D.append(ee)
    elif _obeys(D[-1], F[n], None, None, size):
        D.append(F[n])
    else:
        z, o_prev = D[-1][:3, 2], D[-1][:3, 3]
        o = ee[:3, 3]
        x = _unit_perp(o - o_prev, z) if np.linalg.norm(o - o_prev) > 1e-12 * size else None
        if x is None:
            x = _unit_perp(ee[:3, 0], z)
        if x is None:
            x = D[-1][:3, 0]
        D.append(_frame(o, _sign(x, D[-1][:3, 0], o - o_prev), z))
    rows = []
    for i, lk in enumerate(robot.links, start=1):
        A = np.linalg.inv(D[i - 1]) @ D[i]
        theta = _snap(math.atan2(A[1, 0], A[0, 0]), 1.0)
        alpha = _snap(math.atan2(A[2, 1], A[2, 2]), 1.0)
        a = _snap(A[0, 3] * math.cos(theta) + A[1, 3] * math.sin(theta), size)
        X = np.linalg.inv(D[i]) @ F[i]  # frame {i} of the chain in the new frame {i}
        R = X[:3, :3]
        row = {
            "joint": lk.joint,
            "name": lk.name,
            "a": a,
            "alpha": alpha,
            "d": _snap(A[2, 3], size),
            "theta": theta,
            "qlim": lk.qlim,
            "armature": lk.armature,
            "viscous": lk.viscous,
            "coulomb": lk.coulomb,
            "qd_max": lk.qd_max,
            "tau_max": lk.tau_max,
        }
        if lk.mass is not None:
            row.update(mass=lk.mass, com=R @ lk.com + X[:3, 3], inertia=R @ lk.inertia @ R.T)
        rows.append(row)
    table = Robot.from_dh(
        rows,
        convention="standard",
        name=robot.name,
        base=_snap_matrix(robot.base @ D[0], size),
        tool=_snap_matrix(np.linalg.inv(D[n]) @ F[n] @ robot.tool, size),
        gravity=robot.gravity,
        description=robot.description,
        sources=robot.sources,
    )
    _check(robot, table, D, F, size)
    return table


def _snap(x: float, scale: float) -> float:
    """0 for rounding noise (``|x| < 1e-15 scale``), so that the table reads cleanly."""
    return 0.0 if abs(x) < 1e-15 * scale else float(x)


def _snap_matrix(T: np.ndarray, size: float) -> np.ndarray:
    T = T.copy()
    T[:3, :3][np.abs(T[:3, :3]) < 1e-15] = 0.0
    T[:3, 3][np.abs(T[:3, 3]) < 1e-15 * size] = 0.0
    return T


def _check(
    robot: Robot, table: Robot, D: list[np.ndarray], F0: list[np.ndarray], size: float
) -> None:
    """Refuse a table whose frames do not follow the chain's (see the module docstring)."""
    rng = np.random.default_rng(0)
    worst = 0.0
    for q in [np.zeros(robot.n), *rng.uniform(-2.0, 2.0, (4, robot.n))]:
        F = _chain_frames(robot, q)
        G = _chain_frames(table, q)
        for i in range(robot.n + 1):
            want = robot.base @ F[i] @ np.linalg.inv(F0[i]) @ D[i]
            got = table.base @ G[i]
            worst = max(worst, float(np.abs(want - got).max()))
        ee = robot.base @ F[-1] @ robot.tool
        worst = max(worst, float(np.abs(ee - table.base @ G[-1] @ table.tool).max()))
    if worst <= TOL * size:
        return
    pre, _ = robot.joint_placements
    dirs = [(F0[i] @ pre[i])[:3, 2] for i in range(robot.n)]
    sines = [float(np.linalg.norm(np.cross(dirs[i], dirs[i + 1]))) for i in range(robot.n - 1)]
    near = [i for i, s in enumerate(sines) if 0 < s < 1e-6]
    why = (
        "; joint axes "
        + ", ".join(f"{i + 1} and {i + 2} ({sines[i]:.1e} rad from parallel)" for i in near)
        + " are nearly but not exactly parallel, so their common normal is far away and "
        "the DH parameters are ill-conditioned"
        if near
        else ""
    )
    raise ModelError(
        f"robot {robot.name!r}: no standard DH table reproduces this chain to "
        f"{TOL:g} (the table built is off by {worst:.1e}){why}"
    )
