"""The robot's own geometry: its URDF's visuals as triangle meshes (trimesh reads STL, OBJ
and, with pycollada, DAE), or a stick figure of cylinders for a robot without them.

A mesh ``filename`` is found the way ROS tools find it: ``package://PKG/path`` under a
folder of ``ROS_PACKAGE_PATH`` named PKG, else ``path`` (or any tail of ``PKG/path``) under
the URDF file's folder or one of its three parents; ``file://`` and plain paths are taken
as written, relative to the URDF file's folder. Only files a visual names are read, at
most :data:`MAX_MESH_BYTES` each. A mesh that cannot be found or read is named in a
:class:`~armkit.viewer.server.ViewerWarning` and drawn as a box (a cube a twentieth of
the arm's size, at the visual's origin).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import brief
from ..model import Robot
from ..urdf import Visual
from .server import ViewerWarning

Array = NDArray[np.float64]

#: The largest mesh file read (a detailed arm's meshes are a few MB each).
MAX_MESH_BYTES = 64 * 2**20

GREY = (170, 174, 180)
JOINT_COLOR = (230, 120, 40)
LINK_COLOR = (80, 110, 170)


@dataclass(frozen=True, eq=False)
class Part:
    """A triangle mesh fixed in frame {k}.

    Attributes:
        frame: k, 0..n.
        T_frame_part: where its vertices are given, in frame {k}, ``(4, 4)``.
        vertices: ``(V, 3)``, faces: ``(F, 3)``.
        color: RGB 0..255; opacity: 1 opaque.
        what: what it is, for the scene's names and messages.
    """

    frame: int
    T_frame_part: Array
    vertices: Array
    faces: NDArray[np.int64]
    color: tuple[int, int, int]
    opacity: float
    what: str


def find(filename: str, urdf_dir: Path) -> Path | None:
    """The file a visual's mesh ``filename`` names, or None (see the module's docstring)."""
    if filename.startswith("file://"):
        filename = filename[len("file://") :]
    if not filename.startswith("package://"):
        p = Path(filename)
        p = p if p.is_absolute() else urdf_dir / p
        return p if p.is_file() else None
    parts = [s for s in filename[len("package://") :].split("/") if s]
    if not parts:
        return None
    for root in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if root and (Path(root) / Path(*parts)).is_file():
            return Path(root) / Path(*parts)
    for folder in [urdf_dir, *urdf_dir.parents][:4]:
        for i in range(len(parts)):
            p = folder / Path(*parts[i:])
            if p.is_file():
                return p
    return None


def _load(path: Path) -> Any:
    import trimesh

    size = path.stat().st_size
    if size > MAX_MESH_BYTES:
        raise ValueError(f"{size / 2**20:.0f} MB, over the {MAX_MESH_BYTES // 2**20} MB read")
    mesh = trimesh.load(str(path), force="mesh")
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError("no triangles in it")
    return mesh


def _color(v: Visual, mesh: Any = None) -> tuple[tuple[int, int, int], float]:
    if v.rgba is not None:
        rgb = tuple(round(255 * c) for c in v.rgba[:3])
        return (rgb[0], rgb[1], rgb[2]), float(v.rgba[3])
    if mesh is not None:
        try:
            c = mesh.visual.main_color
            return (int(c[0]), int(c[1]), int(c[2])), 1.0
        except (AttributeError, IndexError, TypeError, ValueError):
            pass
    return GREY, 1.0


def visual_parts(visuals: tuple[Visual, ...], urdf_dir: Path, size: float) -> list[Part]:
    """The parts of a URDF's visuals; a mesh that cannot be had is drawn as a box."""
    import trimesh

    parts = []
    for i, v in enumerate(visuals):
        what = f"{v.link}/{i}"
        mesh = None
        if v.shape == "box":
            mesh = trimesh.Trimesh(*box(v.size), process=False)
        elif v.shape == "cylinder":
            ends = np.array([[0, 0, -0.5 * v.size[1]], [0, 0, 0.5 * v.size[1]]])
            mesh = trimesh.Trimesh(*cylinder(v.size[0], *ends, sections=32), process=False)
        elif v.shape == "sphere":
            mesh = trimesh.creation.icosphere(subdivisions=2, radius=v.size[0])
        else:
            assert v.filename is not None
            path = find(v.filename, urdf_dir)
            problem = None
            if path is None:
                problem = f"not found (looked beside {urdf_dir} and in its parents)"
            else:
                try:
                    mesh = _load(path)
                    mesh.apply_scale(v.size)
                except Exception as e:  # trimesh raises what its readers raise
                    problem = f"cannot be read ({type(e).__name__}: {brief(str(e), 120)})"
                    mesh = None
            if mesh is None:
                warnings.warn(
                    f"link {brief(v.link)}: the mesh {v.filename[:300]!r} {problem}; "
                    "drawn as a box",
                    ViewerWarning,
                    stacklevel=4,
                )
                mesh = trimesh.Trimesh(*box((size / 20,) * 3), process=False)
                what += " (box: mesh missing)"
        color, opacity = _color(v, mesh if v.shape == "mesh" else None)
        V, F = np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64)
        parts.append(Part(v.frame, v.T_frame_visual, V, F, color, opacity, what))
    return parts


def cylinder(radius: float, a: Array, b: Array, sections: int = 16) -> tuple[Array, NDArray]:
    """``(vertices, faces)`` of a closed cylinder of ``radius`` from point ``a`` to ``b``
    (numpy: the stick figure needs no trimesh, whose import is a second of the start)."""
    axis = b - a
    z = axis / np.linalg.norm(axis)
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    t = np.linspace(0, 2 * np.pi, sections, endpoint=False)
    ring = radius * (np.cos(t)[:, None] * x + np.sin(t)[:, None] * y)  # (k, 3)
    V = np.concatenate([a + ring, b + ring, [a, b]])
    k = np.arange(sections)
    j = (k + 1) % sections
    bottom, top = 2 * sections, 2 * sections + 1
    F = np.concatenate([
        np.c_[k, j, sections + k], np.c_[j, sections + j, sections + k],  # the side
        np.c_[np.full(sections, bottom), j, k],  # the caps, facing out
        np.c_[np.full(sections, top), sections + k, sections + j],
    ])  # fmt: skip
    return V, F


def box(extents: Any) -> tuple[Array, NDArray]:
    """``(vertices, faces)`` of a box of ``extents`` centred at the origin."""
    half = 0.5 * np.asarray(extents, dtype=float)
    V = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])  # fmt: skip
    return V, F


def stick_parts(robot: Robot, size: float) -> list[Part]:
    """A stick figure: each joint a cylinder along its axis (a box for a prismatic joint),
    fixed to the link before it, and the links as bars through the frames' origins.

    ``T_{i-1,i} = pre_i @ M(q_i) @ post_i`` (``Robot.joint_placements``): the bar from
    o_{i-1} to the axis point of joint i (``pre_i``'s origin) is fixed in frame {i-1}; the
    bar from the end of joint i's travel to o_i (``post_i``: first along the joint axis,
    then the rest, as a DH table's ``d`` then ``a``) is fixed in frame {i}. A prismatic
    joint's travel between them changes with q (:func:`travel_pose`)."""
    r = size / 60
    pre, post = robot.joint_placements
    parts: list[Part] = []
    origin = np.zeros(3)

    def bar(k: int, a: Array, b: Array, what: str, radius: float = r, color: Any = LINK_COLOR):
        if np.linalg.norm(b - a) > 1e-9:
            parts.append(Part(k, np.eye(4), *cylinder(radius, a, b), color, 1.0, what))

    if not np.allclose(robot.base, np.eye(4)):  # a pedestal: the world origin to o_0
        bar(0, np.linalg.inv(robot.base)[:3, 3], origin, "pedestal", 2 * r, GREY)
    for i in range(robot.n):
        bar(i, origin, pre[i][:3, 3], f"bar {i}-{i + 1}a")
        if robot.joint_types[i] == "prismatic":
            V, F = box((3 * r, 3 * r, 3 * r))
        else:
            V, F = cylinder(2 * r, np.array([0, 0, -3 * r]), np.array([0, 0, 3 * r]), 24)
        parts.append(Part(i, pre[i].copy(), V, F, JOINT_COLOR, 1.0, f"joint {i + 1}"))
        # in frame {i+1}: the end of the travel is inv(post) @ 0; the bar runs to o_{i+1}
        inv = np.linalg.inv(post[i])
        start, corner = inv[:3, 3], (inv @ np.array([0.0, 0.0, post[i][2, 3], 1.0]))[:3]
        bar(i + 1, start, corner, f"bar {i}-{i + 1}b")
        bar(i + 1, corner, origin, f"bar {i}-{i + 1}c")
    bar(robot.n, origin, robot.tool[:3, 3], "tool")
    return parts


def travel_pose(T_world_prev: Array, pre: Array, q: float) -> tuple[Array, float]:
    """Where a prismatic joint's travel bar is: ``(T_world_bar, length)``, the bar along
    its z axis from the joint's axis point to ``q`` along the axis, centred."""
    T = T_world_prev @ pre
    T = T.copy()
    T[:3, 3] = T[:3, 3] + 0.5 * q * T[:3, 2]
    return T, abs(q)


def unit_bar(radius: float) -> tuple[NDArray[np.float32], NDArray[np.uint32]]:
    """``(vertices, faces)`` of a cylinder along z from -1/2 to 1/2."""
    V, F = cylinder(radius, np.array([0.0, 0.0, -0.5]), np.array([0.0, 0.0, 0.5]))
    return V.astype(np.float32), F.astype(np.uint32)
