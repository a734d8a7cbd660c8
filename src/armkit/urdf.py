"""URDF robot descriptions, in and out: :func:`read_urdf`, :func:`loads_urdf`,
:func:`load_urdf`, :func:`dumps_urdf`, :func:`save_urdf` (``armkit.load`` and
``armkit.save`` call them for ``.urdf`` files).

What is read, from the ``<link>`` and ``<joint>`` elements (everything else, meshes,
visuals, collisions, materials, transmissions and plugins, is skipped unread, except the
visuals and their materials when :func:`read_urdf` is asked for them, ``visuals=True``,
for a picture of the robot: :class:`Visual`):

- joints ``revolute``, ``continuous`` (a revolute joint without position limits) and
  ``prismatic``, with any ``origin`` (``xyz``, ``rpy``: ``Rz(yaw) Ry(pitch) Rx(roll)``)
  and any ``axis`` (default ``1 0 0``, as URDF says; made unit length); ``fixed`` joints,
  whose child is merged into its parent;
- ``limit``: ``lower``/``upper`` -> ``qlim``, ``velocity`` -> ``qd_max``, ``effort`` ->
  ``tau_max`` (a value of 0 means "not given");
- ``dynamics``: ``damping`` -> ``viscous``, ``friction`` -> ``coulomb``;
- ``inertial``: ``mass``, and ``inertia`` about the centre of mass in the axes of the
  ``inertial/origin`` frame, moved and turned into the link's frame (armkit's convention:
  centre of mass in frame {i}, tensor about it in frame {i} axes).

A URDF is a tree; armkit models the chain from ``base`` (default: the root link) to
``tip`` (default: the only leaf below the base; with several, an error lists them). Frame
{0} is the link that the chain's first moving joint hangs from, placed in the base link's
frame by ``Robot.base`` (the base link's frame is the world); frame {i} is the child link
of the chain's i-th moving joint; ``Robot.tool`` places the tip link in frame {n}. Links
joined to the chain by fixed joints are merged into the chain link they hang from, and so
are the bodies off the chain (a hand's fingers, say), their joints locked at zero (a mimic
joint at its offset): their masses and inertias are added to that link's. Links above the
base are not part of the model. :class:`UrdfChain` says which link went where.

Refused with a :class:`~armkit.FileFormatError` that names the file and the line: a
DOCTYPE (so no entities, external or not, and no billion laughs), a file over
:data:`MAX_BYTES` or with over :data:`MAX_ITEMS` XML elements and text pieces, XML that is
not well formed (a truncated file, say), a joint whose parent or child is not a link, a
link that is the child of two joints, a cycle, two roots, a negative or non-finite mass,
an inertia tensor that is not that of a real body (symmetric positive semi-definite,
triangle inequality), a mimic joint or a floating or planar joint on the chain, and
anything else armkit cannot model. A file gives a whole robot or an error, never part of
one.

Written by :func:`dumps_urdf`: a general chain's joints as they are (URDF's link frame is
armkit's frame {i}); a DH robot as the general chain it is (URDF link i's frame is joint
i's frame, z along the joint axis; centres of mass and inertias are re-expressed in it),
so reading the file back gives a general chain with the same kinematics and dynamics
(``Robot.to_dh()`` gives a DH table again). What URDF has no element for, armkit writes in
its own namespace (``xmlns:armkit="urn:armkit:urdf"``), which other readers skip: the
gravity, the description, the sources and each joint's armature. The base becomes a fixed
joint from a ``world`` link, the tool a fixed joint to an ``ee`` link.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._inputs import flag
from .errors import ChainError, FileFormatError, InputError, ModelError, brief
from .model import (
    Link,
    Robot,
    check_inertia,
    implausible_inertia,
    validate_link,
)
from .transforms import rpy_from_matrix

__all__ = [
    "MAX_BYTES",
    "MAX_ITEMS",
    "MAX_JOINTS",
    "MAX_PARTS",
    "Lumped",
    "UrdfChain",
    "Visual",
    "dumps_urdf",
    "is_urdf",
    "load_urdf",
    "loads_urdf",
    "read_urdf",
    "save_urdf",
]

MAX_BYTES = 10 * 2**20
"""Largest URDF file read (10 MiB; real robot descriptions are a few hundred kB at most)."""
MAX_ITEMS = 200_000
"""Most XML elements and text pieces read (a large robot has some 20,000; parsing 200,000
takes about 0.3 s)."""

MAX_PARTS = 10_000
"""Most ``<link>`` and ``<joint>`` elements read (a humanoid has a few hundred)."""
MAX_JOINTS = 500
"""Most moving joints on the chain."""

NAMESPACE = "urn:armkit:urdf"
MOVING = ("revolute", "continuous", "prismatic")
JOINT_TYPES = (*MOVING, "fixed", "floating", "planar")

# The elements read, by parent; every other element (and all it holds) is skipped.
_KEEP = {
    "robot": {"link", "joint", "armkit:gravity", "armkit:description", "armkit:source"},
    "link": {"inertial"},
    "inertial": {"origin", "mass", "inertia"},
    "joint": {"origin", "parent", "child", "axis", "limit", "dynamics", "mimic", "armkit:armature"},
}
#: With ``visuals=True``: also each link's visuals, their materials and the named ones.
_KEEP_VISUALS = {
    **_KEEP,
    "robot": _KEEP["robot"] | {"material"},
    "link": _KEEP["link"] | {"visual"},
    "visual": {"origin", "geometry", "material"},
    "geometry": {"mesh", "box", "cylinder", "sphere"},
    "material": {"color"},
}
_TEXT = {"armkit:description", "armkit:source"}
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


# ---------------------------------------------------------------------------------- report
@dataclass(frozen=True)
class Lumped:
    """A URDF link merged into a link of the chain.

    Attributes:
        link: the URDF link's name.
        into: the index of the chain link it joined (1..n; 0 for frame {0}, fixed to the
            world, whose inertia does not matter).
        locked: the moving joints between the chain and it, locked at zero (empty when
            only fixed joints join it to the chain).
    """

    link: str
    into: int
    locked: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class Visual:
    """A ``<visual>`` of a URDF link, placed on the chain (:func:`read_urdf` with
    ``visuals=True``).

    Attributes:
        link: the URDF link it belongs to.
        frame: the frame {k} it moves with, 0..n (0: frame {0}, fixed to the world).
        T_frame_visual: its placement in frame {k}, ``(4, 4)``: the link's placement there
            (fixed joints and locked ones between) times the visual's ``origin``.
        shape: ``"mesh"``, ``"box"``, ``"cylinder"`` (along its z axis) or ``"sphere"``.
        size: the box's edges ``(x, y, z)``; the cylinder's ``(radius, length)``; the
            sphere's ``(radius,)``; the mesh's ``scale`` ``(sx, sy, sz)``.
        filename: the mesh's ``filename`` as the file writes it (``package://...``, a
            relative or absolute path), None for the other shapes. Nothing is read from it.
        rgba: the material's colour, 4 numbers in [0, 1], or None.
        line: the ``<visual>``'s line in the file.
    """

    link: str
    frame: int
    T_frame_visual: np.ndarray
    shape: str
    size: tuple[float, ...]
    filename: str | None
    rgba: tuple[float, float, float, float] | None
    line: int


@dataclass(frozen=True)
class UrdfChain:
    """A robot read from a URDF file, and how its tree became a chain.

    Attributes:
        robot: the model (``convention="general"``); its link i is the child link of
            ``joints[i - 1]``.
        source: the file (or ``"<string>"``).
        base, tip: the links the chain runs between.
        joints: the URDF names of the chain's moving joints, joint 1 first.
        leaves: the leaf links below the base (the candidates for ``tip``).
        lumped: the URDF links merged into a chain link (fixed joints, or off the chain).
        outside: links not below the base, left out of the model.
        visuals: the visuals of the links below the base (``visuals=True``; else empty).
    """

    robot: Robot
    source: str
    base: str
    tip: str
    joints: tuple[str, ...]
    leaves: tuple[str, ...]
    lumped: tuple[Lumped, ...]
    outside: tuple[str, ...]
    visuals: tuple[Visual, ...] = field(default=(), compare=False, repr=False)

    def explain(self) -> list[str]:
        """The reading in words, one line each (``armkit info`` prints them)."""
        r = self.robot
        lines = [
            f"URDF {self.source}: the chain from {brief(self.base)} to {brief(self.tip)}, "
            f"{r.n} moving joints ({', '.join(self.joints)})"
        ]
        if len(self.leaves) > 1:
            lines.append(f"  other leaves (tip= to choose): {_names(self.leaves, self.tip)}")
        for k in range(r.n + 1):
            into = [lp for lp in self.lumped if lp.into == k]
            if not into:
                continue
            fixed = [lp.link for lp in into if not lp.locked]
            locked = [lp for lp in into if lp.locked]
            where = (
                "frame {0} (fixed to the world)"
                if k == 0
                else (f"link {k} ({r.links[k - 1].name})")
            )
            parts = []
            if fixed:
                parts.append(f"{', '.join(fixed)} (fixed joints)")
            if locked:
                joints = sorted({j for lp in locked for j in lp.locked})
                parts.append(
                    f"{', '.join(lp.link for lp in locked)} (off the chain; joints "
                    f"{', '.join(joints)} locked at 0)"
                )
            lines.append(f"  lumped into {where}: {'; '.join(parts)}")
        if self.outside:
            lines.append(f"  not below the base, left out: {', '.join(self.outside)}")
        return lines


def _names(names: Sequence[str], skip: str = "") -> str:
    return ", ".join(n for n in names if n != skip)


# ---------------------------------------------------------------------------------- XML
class _El:
    """An element kept from the file: tag, attributes, line, children, text."""

    __slots__ = ("attrs", "children", "line", "tag", "text")

    def __init__(self, tag: str, attrs: dict[str, str], line: int):
        self.tag, self.attrs, self.line = tag, attrs, line
        self.children: list[_El] = []
        self.text: list[str] = []

    def all(self, tag: str) -> list[_El]:
        return [c for c in self.children if c.tag == tag]


class _TooMuch(Exception):
    pass


class _TooMany(Exception):
    pass


def _parse_xml(data: bytes | str, source: str, keep: dict[str, set[str]] = _KEEP) -> _El:
    """The kept elements of the document, parsed by expat with defusedxml's guards (no
    DOCTYPE, so no entity of any kind; no external reference) and limits on size.

    The guards are those defusedxml's parsers install (``DefusedExpatParser.reset``), set
    on a ``pyexpat`` parser directly, with defusedxml's exceptions: its SAX and ElementTree
    front ends import ``xml.sax.saxutils`` (which imports ``urllib.request``, ``http``,
    ``ssl`` and ``email``: 25 ms) or a second, pure-Python ElementTree (10 ms), against a
    whole URDF read of 3 ms.
    """
    import pyexpat

    from defusedxml import DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden

    p, data = _guarded_parser(data, source)
    root = _build_on(p, keep)
    try:
        p.Parse(data, True)  # one buffer: expat < 2.6 rescans long tokens split across two
    except pyexpat.ExpatError as e:
        problem = pyexpat.ErrorString(e.code)
        raise FileFormatError(
            f"{source}, line {e.lineno}: not well-formed XML: {problem}"
        ) from None
    except (DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden) as e:
        what = {
            DTDForbidden: "a DOCTYPE (document type declaration)",
            EntitiesForbidden: "an ENTITY declaration",
            ExternalReferenceForbidden: "a reference to an external entity",
        }[type(e)]
        raise FileFormatError(
            f"{source}, line {p.CurrentLineNumber}: {what} is refused: URDF needs none, and "
            "entities can expand without bound or read other files"
        ) from None
    except _TooMuch:
        raise FileFormatError(
            f"{source}, line {p.CurrentLineNumber}: more than {MAX_ITEMS:,} XML elements and "
            "text pieces; not read (a robot description has a few thousand)"
        ) from None
    except _TooMany:
        raise FileFormatError(
            f"{source}, line {p.CurrentLineNumber}: more than {MAX_PARTS:,} links and joints; "
            "not read (a humanoid has a few hundred)"
        ) from None
    except (UnicodeError, ValueError) as e:
        raise FileFormatError(f"{source}: not readable as XML: {e}") from None
    finally:  # the handlers hold the parser (for its line): free it now, not at a gc pass
        p.StartElementHandler = p.EndElementHandler = p.CharacterDataHandler = None
    if not root:
        raise FileFormatError(f"{source}: no XML element in the file")
    return root[0]


def _guarded_parser(data: bytes | str, source: str) -> tuple[Any, bytes]:
    """An expat parser with defusedxml's guards (a DOCTYPE, an entity or an external
    reference raises), and the document as bytes."""
    import pyexpat

    from defusedxml import DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden

    # Without namespace processing (a URDF often uses an undeclared xacro: or gazebo:
    # prefix); the encoding of text already decoded is UTF-8 whatever it declares.
    if isinstance(data, str):
        try:
            data = data.encode("utf-8")
        except UnicodeError as e:
            raise FileFormatError(f"{source}: not valid text: {e}") from None
        p = pyexpat.ParserCreate("utf-8")
    else:
        p = pyexpat.ParserCreate()

    def doctype(name: str, sysid: Any, pubid: Any, internal: bool) -> None:
        raise DTDForbidden(name, sysid, pubid)

    def entity(name: str, *args: Any) -> None:
        raise EntitiesForbidden(name, *([None] * 5))

    def external(context: Any, base: Any, sysid: Any, pubid: Any) -> None:
        raise ExternalReferenceForbidden(context, base, sysid, pubid)

    p.StartDoctypeDeclHandler = doctype
    p.EntityDeclHandler = entity
    p.UnparsedEntityDeclHandler = entity
    p.ExternalEntityRefHandler = external
    p.SetParamEntityParsing(pyexpat.XML_PARAM_ENTITY_PARSING_NEVER)
    p.buffer_text = True  # a text piece in one call, not split at each entity reference
    return p, data


def _build_on(p: Any, keep: dict[str, set[str]]) -> list[_El]:
    """Set the handlers of the parser ``p`` that build the tree of the kept elements
    (counting items, links and joints against the limits); returns the list its root
    goes into."""
    root: list[_El] = []
    stack: list[_El | None] = []
    count = [0, 0]  # XML items (elements and text pieces), links and joints

    def start(name: str, attrs: dict[str, str]) -> None:
        count[0] += 1
        if count[0] > MAX_ITEMS:
            raise _TooMuch
        el: _El | None = None
        if not stack:
            el = _El(name, attrs, p.CurrentLineNumber)
            root.append(el)
        else:
            parent = stack[-1]
            if parent is not None and name in keep.get(parent.tag, ()):
                if parent is root[0] and name in ("link", "joint"):
                    count[1] += 1
                    if count[1] > MAX_PARTS:
                        raise _TooMany
                el = _El(name, attrs, p.CurrentLineNumber)
                parent.children.append(el)
        stack.append(el)

    def end(name: str) -> None:
        stack.pop()

    def text(content: str) -> None:
        count[0] += 1
        if count[0] > MAX_ITEMS:
            raise _TooMuch
        el = stack[-1] if stack else None
        if el is not None and el.tag in _TEXT:
            el.text.append(content)

    p.StartElementHandler = start
    p.EndElementHandler = end
    p.CharacterDataHandler = text
    return root


# ------------------------------------------------------------------------------ values
class _Ctx:
    """Messages that name the file, the line and the element."""

    def __init__(self, source: str):
        self.source = source

    def error(self, el: _El | int | None, problem: str) -> FileFormatError:
        line = el.line if isinstance(el, _El) else el
        at = f", line {line}" if line else ""
        return FileFormatError(f"{self.source}{at}: {problem}")

    def number(self, el: _El, attr: str, what: str, default: float | None = None) -> float:
        raw = el.attrs.get(attr)
        if raw is None:
            if default is None:
                raise self.error(el, f"{what}: <{el.tag}> needs the attribute {brief(attr)}")
            return default
        return self._number(el, raw.strip(), attr, what)

    def _number(self, el: _El, s: str, attr: str, what: str) -> float:
        if not _NUMBER.fullmatch(s):
            raise self.error(el, f"{what}: {attr}={brief(s[:40])} is not a number")
        v = float(s)
        if not math.isfinite(v):
            raise self.error(el, f"{what}: {attr}={brief(s[:40])} is not a finite number")
        return v

    def vector(self, el: _El, attr: str, what: str, default: Sequence[float]) -> np.ndarray:
        raw = el.attrs.get(attr)
        if raw is None:
            return np.array(default, dtype=float)
        parts = raw.split(maxsplit=3)
        if len(parts) != 3:
            raise self.error(
                el, f"{what}: {attr}={brief(raw[:60])} must be 3 numbers separated by spaces"
            )
        return np.array([self._number(el, p, attr, what) for p in parts])

    def one(self, el: _El, tag: str, what: str) -> _El | None:
        found = el.all(tag)
        if len(found) > 1:
            raise self.error(
                found[1], f"{what}: a second <{tag}> (the first is on line {found[0].line})"
            )
        return found[0] if found else None

    def name(self, el: _El, what: str) -> str:
        name = el.attrs.get("name", "")
        if not name.strip():
            raise self.error(el, f"<{el.tag}> {what}needs a non-empty name")
        return name

    def origin(self, el: _El, what: str) -> np.ndarray:
        o = self.one(el, "origin", what)
        if o is None:
            return np.eye(4)
        xyz = self.vector(o, "xyz", what, (0, 0, 0))
        rpy = self.vector(o, "rpy", what, (0, 0, 0))
        return _xyz_rpy(xyz, rpy)


def _xyz_rpy(xyz: np.ndarray, rpy: np.ndarray) -> np.ndarray:
    """``[Rz(yaw) Ry(pitch) Rx(roll), xyz; 0, 1]`` (URDF's origin), ``(4, 4)``."""
    cr, sr = math.cos(rpy[0]), math.sin(rpy[0])
    cp, sp = math.cos(rpy[1]), math.sin(rpy[1])
    cy, sy = math.cos(rpy[2]), math.sin(rpy[2])
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr, xyz[0]],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr, xyz[1]],
            [-sp, cp * sr, cp * cr, xyz[2]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _check_body_inertia(I: np.ndarray, where: str) -> None:
    """The check of :func:`armkit.model.check_inertia` (finite, symmetric by construction,
    positive semi-definite; a tensor that breaks the triangle inequality warned about, or
    refused when reading strictly), as a FileFormatError."""
    try:
        check_inertia(I, where)
    except ModelError as e:
        raise FileFormatError(str(e)) from None


class _Body:
    """A URDF link: its inertial parameters in its own frame (mass None: no <inertial>)."""

    __slots__ = ("com", "inertia", "line", "mass", "name")

    def __init__(self, name: str, line: int):
        self.name, self.line = name, line
        self.mass: float | None = None
        self.com: Any = None
        self.inertia: Any = None


class _Joint:
    """A URDF joint: type, parent and child links, origin, unit axis, its element."""

    __slots__ = ("axis", "child", "el", "line", "name", "origin", "parent", "type")

    def __init__(
        self,
        name: str,
        line: int,
        type: str,
        parent: str,
        child: str,
        origin: np.ndarray,
        axis: np.ndarray,
        el: _El,
    ):
        self.name, self.line, self.type, self.el = name, line, type, el
        self.parent, self.child, self.origin, self.axis = parent, child, origin, axis


def _body(el: _El, c: _Ctx) -> _Body:
    name = c.name(el, "")
    b = _Body(name, el.line)
    inertial = c.one(el, "inertial", f"link {brief(name)}")
    if inertial is None:
        return b
    what = f"link {brief(name)}: inertial"
    T = c.origin(inertial, what)
    m_el = c.one(inertial, "mass", what)
    if m_el is None:
        raise c.error(inertial, f"{what}: <inertial> needs a <mass value=...>")
    mass = c.number(m_el, "value", what + " mass")
    if mass < 0:
        raise c.error(m_el, f"{what}: mass must be >= 0; got {mass}")
    i_el = c.one(inertial, "inertia", what)
    if i_el is None:
        raise c.error(inertial, f"{what}: <inertial> needs an <inertia ixx=... .../>")
    # all six, as URDF says (urdfdom, Pinocchio's parser, drops an inertial missing one)
    v = {
        k: c.number(i_el, k, what + " inertia") for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    }
    I = np.array(
        [
            [v["ixx"], v["ixy"], v["ixz"]],
            [v["ixy"], v["iyy"], v["iyz"]],
            [v["ixz"], v["iyz"], v["izz"]],
        ]
    )
    _check_body_inertia(I, f"{c.source}, line {i_el.line}: {what}")
    R = T[:3, :3]
    I = R @ I @ R.T  # in the link's axes
    b.mass, b.com, b.inertia = mass, T[:3, 3], (I + I.T) / 2  # symmetric to the last digit
    return b


def _joint(el: _El, c: _Ctx) -> _Joint:
    name = c.name(el, "")
    what = f"joint {brief(name)}"
    kind = el.attrs.get("type")
    if kind not in JOINT_TYPES:
        raise c.error(
            el, f"{what}: type must be one of {', '.join(JOINT_TYPES)}; got {brief(kind)}"
        )
    ends = []
    for tag in ("parent", "child"):
        e = c.one(el, tag, what)
        if e is None or not e.attrs.get("link", "").strip():
            raise c.error(e or el, f"{what}: needs <{tag} link=...>")
        ends.append(e.attrs["link"])
    axis = np.array([1.0, 0.0, 0.0])
    a_el = c.one(el, "axis", what)
    if a_el is not None:
        axis = c.vector(a_el, "xyz", what + " axis", (1, 0, 0))
    if kind in MOVING:
        norm = float(np.linalg.norm(axis))
        if not norm > 1e-12:
            raise c.error(
                a_el or el, f"{what}: the axis must be a nonzero vector; got {axis.tolist()}"
            )
        axis = axis / norm
    return _Joint(name, el.line, kind, ends[0], ends[1], c.origin(el, what), axis, el)


def _link_fields(j: _Joint, c: _Ctx) -> dict[str, Any]:
    """qlim, qd_max, tau_max, viscous, coulomb and armature of a chain joint."""
    what = f"joint {brief(j.name)}"
    out: dict[str, Any] = {}
    lim = c.one(j.el, "limit", what)
    if lim is not None:
        if j.type != "continuous" and ("lower" in lim.attrs or "upper" in lim.attrs):
            lo = c.number(lim, "lower", what + " limit", 0.0)
            hi = c.number(lim, "upper", what + " limit", 0.0)
            if not lo < hi:
                raise c.error(lim, f"{what}: limit lower={lo} must be below upper={hi}")
            out["qlim"] = (lo, hi)
        for attr, f in (("velocity", "qd_max"), ("effort", "tau_max")):
            v = c.number(lim, attr, what + " limit", 0.0)
            if v < 0:
                raise c.error(lim, f"{what}: limit {attr}={v} must be >= 0 (0: not given)")
            if v > 0:
                out[f] = v
    dyn = c.one(j.el, "dynamics", what)
    if dyn is not None:
        for attr, f in (("damping", "viscous"), ("friction", "coulomb")):
            v = c.number(dyn, attr, what + " dynamics", 0.0)
            if v < 0:
                raise c.error(dyn, f"{what}: dynamics {attr}={v} must be >= 0")
            out[f] = v
    arm = c.one(j.el, "armkit:armature", what)
    if arm is not None:
        v = c.number(arm, "value", what + " armature")
        if v < 0:
            raise c.error(arm, f"{what}: armature={v} must be >= 0")
        out["armature"] = v
    return out


def _motion(j: _Joint, q: float) -> np.ndarray:
    """The joint's motion ``M(q)`` in its own frame, ``(4, 4)``."""
    M = np.eye(4)
    if j.type == "prismatic":
        M[:3, 3] = j.axis * q
    elif j.type in ("revolute", "continuous") and q != 0.0:
        k = j.axis
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        M[:3, :3] = np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * (K @ K)
    return M


def _lock_value(j: _Joint, c: _Ctx, chain_joints: set[str]) -> float:
    """Where an off-chain joint is locked: 0, or a mimic joint's offset."""
    m = c.one(j.el, "mimic", f"joint {brief(j.name)}")
    if m is None or j.type not in MOVING:
        return 0.0
    master = m.attrs.get("joint", "")
    if master in chain_joints:
        raise c.error(
            m,
            f"joint {brief(j.name)} (off the chain) mimics {brief(master)}, a joint of the chain: "
            "armkit cannot couple two joints; choose a tip beyond it or remove the mimic",
        )
    return c.number(m, "offset", f"joint {brief(j.name)} mimic", 0.0)


# ---------------------------------------------------------------------------------- read
def read_urdf(
    data: bytes | str,
    source: str = "<string>",
    *,
    tip: str | None = None,
    base: str | None = None,
    strict: bool = False,
    visuals: bool = False,
) -> UrdfChain:
    """The chain of a URDF document (its text or bytes) and how it was read.

    Args:
        data: the URDF text (``str``) or the file's bytes (their XML declaration gives the
            encoding; UTF-8 by default).
        source: names the document in messages.
        tip: the link the chain ends at (default: the only leaf below the base).
        base: the link the chain starts from, fixed in the world (default: the root).
        strict: refuse an inertia no real body has (principal moments that break the
            triangle inequality) instead of warning about it
            (:class:`~armkit.PhysicallyImplausibleWarning`).
        visuals: also read the links' ``<visual>`` elements (:attr:`UrdfChain.visuals`);
            a malformed one is then an error like any other.

    Raises:
        FileFormatError: the document cannot be read or is not a robot armkit can model
            (the message names the line).
        ChainError: ``tip`` or ``base`` is not a link of it, ``tip`` is not below
            ``base``, or ``tip`` is not given and there are several leaves.
    """
    if not isinstance(data, (str, bytes, bytearray)):
        raise InputError(f"read_urdf: data must be the text (str) or bytes of a URDF file; got "
                         f"{type(data).__name__}")  # fmt: skip
    for what, v in (("tip", tip), ("base", base)):
        if v is not None and not isinstance(v, str):
            raise InputError(f"{what} must be a link name (a string) or None; got {brief(v)}")
    flag(strict, "strict")
    flag(visuals, "visuals")
    source = source if isinstance(source, str) else brief(source)
    if len(source) > 200:  # every message starts with it
        source = source[:97] + "..." + source[-100:]
    if len(data) > MAX_BYTES:
        raise FileFormatError(
            f"{source}: {len(data) / 2**20:.1f} MiB; URDF files over {MAX_BYTES // 2**20} MiB "
            "are not read"
        )
    with implausible_inertia("error" if strict else "warn"):
        return _read(data, source, tip, base, bool(visuals))


def _read(
    data: bytes | str, source: str, tip: str | None, base: str | None, visuals: bool = False
) -> UrdfChain:
    """The chain from ``base`` to ``tip`` of the URDF document ``data``."""
    c = _Ctx(source)
    root = _parse_xml(data, source, _KEEP_VISUALS if visuals else _KEEP)
    if root.tag != "robot":
        raise c.error(root, f"the root element is <{root.tag}>; a URDF file's is <robot>")
    name = root.attrs.get("name", "").strip() or (
        Path(source).stem if source != "<string>" else "robot"
    )
    bodies = _links(root, c)
    joints, parent_of, children = _joints(root, c, bodies)
    if not bodies:
        raise c.error(root, "the file has no <link>")
    top = _tree_root(c, bodies, joints, parent_of, children)
    base_name = top if base is None else base
    tip_given = tip
    if base_name not in bodies:
        raise ChainError(
            f"{source}: base {brief(base_name)} is not a link of this file; its links: "
            + ", ".join(bodies)
        )
    below = _below(base_name, children)  # document order
    leaves = tuple(n for n in bodies if n in below and not children[n])
    if tip is None:
        if len(leaves) != 1:
            raise ChainError(
                f"{source}: the tree below {brief(base_name)} has {len(leaves)} leaves "
                f"({', '.join(leaves)}); choose the end of the chain with tip= "
                "(armkit: --tip LINK)"
            )
        tip = leaves[0]
    if tip not in bodies:
        raise ChainError(
            f"{source}: tip {brief(tip)} is not a link of this file; its links: "
            + ", ".join(bodies)
        )
    if tip not in below:
        raise ChainError(f"{source}: tip {brief(tip)} is not below base {brief(base_name)}")
    path, chain = _path(c, parent_of, base_name, tip)
    if not chain:
        error = FileFormatError if tip_given is None and base is None else ChainError
        raise error(
            f"{source}: no moving joint between {brief(base_name)} and {brief(tip)}; nothing to "
            "model"
        )
    return _assemble(c, name, root, bodies, children, base_name, tip, path, chain, leaves, visuals)


def _links(root: _El, c: _Ctx) -> dict[str, _Body]:
    """The file's links by name (a name given twice refused)."""
    bodies: dict[str, _Body] = {}
    for el in root.all("link"):
        b = _body(el, c)
        if b.name in bodies:
            raise c.error(
                el,
                f"a second link named {brief(b.name)} (the first is on line {bodies[b.name].line})",
            )
        bodies[b.name] = b
    return bodies


def _joints(
    root: _El, c: _Ctx, bodies: dict[str, _Body]
) -> tuple[dict[str, _Joint], dict[str, _Joint], dict[str, list[_Joint]]]:
    """The file's joints by name, the joint of each child link, and the joints below each
    link; a joint given twice, naming a link the file lacks, or giving a link a second
    parent is refused."""
    joints: dict[str, _Joint] = {}
    parent_of: dict[str, _Joint] = {}  # child link -> its joint
    children: dict[str, list[_Joint]] = {n: [] for n in bodies}
    for el in root.all("joint"):
        j = _joint(el, c)
        if j.name in joints:
            raise c.error(
                el,
                f"a second joint named {brief(j.name)} (the first is on line "
                f"{joints[j.name].line})",
            )
        for end, link in (("parent", j.parent), ("child", j.child)):
            if link not in bodies:
                raise c.error(
                    el,
                    f"joint {brief(j.name)}: its {end} link {brief(link)} is not a link of this "
                    "file",
                )
        if j.child in parent_of:
            raise c.error(
                el,
                f"joint {brief(j.name)}: link {brief(j.child)} is already the child of "
                f"joint {brief(parent_of[j.child].name)} (line "
                f"{parent_of[j.child].line}); a link has one parent",
            )
        joints[j.name] = j
        parent_of[j.child] = j
        children[j.parent].append(j)
    return joints, parent_of, children


def _tree_root(
    c: _Ctx,
    bodies: dict[str, _Body],
    joints: dict[str, _Joint],
    parent_of: dict[str, _Joint],
    children: dict[str, list[_Joint]],
) -> str:
    """The root link of the tree; more than one root, or a cycle, refused."""
    roots = [n for n in bodies if n not in parent_of]
    if len(roots) > 1:
        where = ", ".join(f"{brief(r)} (line {bodies[r].line})" for r in roots)
        raise c.error(
            bodies[roots[1]].line,
            f"{len(roots)} root links, {where}: a URDF robot is one tree with one root",
        )
    if not roots:
        j = next(iter(joints.values()))
        raise c.error(j.line, "every link is the child of a joint: the joints form a cycle")
    reach = _below(roots[0], children)
    if len(reach) < len(bodies):
        lost = [n for n in bodies if n not in reach]
        j = parent_of[lost[0]]
        raise c.error(
            j.line,
            f"the joints form a cycle: links {', '.join(lost)} are not "
            f"below the root {brief(roots[0])} (joint {brief(j.name)})",
        )
    return roots[0]


def _path(
    c: _Ctx, parent_of: dict[str, _Joint], base_name: str, tip: str
) -> tuple[list[_Joint], list[_Joint]]:
    """The joints from ``base_name`` to ``tip``, and the moving ones among them; a floating,
    planar or mimic joint on the chain, or more than MAX_JOINTS, refused."""
    path: list[_Joint] = []
    link = tip
    while link != base_name:
        path.append(parent_of[link])
        link = path[-1].parent
    path.reverse()
    chain = [j for j in path if j.type in MOVING]
    for j in path:
        if j.type in ("floating", "planar"):
            raise c.error(
                j.line,
                f"joint {brief(j.name)} on the chain is {j.type}: armkit models "
                "revolute and prismatic joints",
            )
        if j.type in MOVING and c.one(j.el, "mimic", f"joint {brief(j.name)}") is not None:
            raise c.error(
                j.line,
                f"joint {brief(j.name)} on the chain from {brief(base_name)} to {brief(tip)} is a "
                "mimic joint: armkit models independent joints only",
            )
    if len(chain) > MAX_JOINTS:
        raise c.error(
            chain[MAX_JOINTS].line,
            f"the chain from {brief(base_name)} to {brief(tip)} has "
            f"{len(chain)} moving joints; armkit reads at most {MAX_JOINTS:,}",
        )
    return path, chain


def _below(top: str, children: dict[str, list[_Joint]]) -> set[str]:
    seen = {top}
    todo = [top]
    while todo:
        for j in children[todo.pop()]:
            if j.child not in seen:
                seen.add(j.child)
                todo.append(j.child)
    return seen


def _assemble(
    c: _Ctx,
    name: str,
    root: _El,
    bodies: dict[str, _Body],
    children: dict[str, list[_Joint]],
    base_name: str,
    tip: str,
    path: list[_Joint],
    chain: list[_Joint],
    leaves: tuple[str, ...],
    visuals: bool = False,
) -> UrdfChain:
    """The robot of the chain, with what was lumped into its links and left outside."""
    n = len(chain)
    where, placements, order = _place(c, children, base_name, chain)
    # Frame {0} is the first moving joint's parent link; the base link's frame is the world.
    first_parent = chain[0].parent
    T_world_0 = where[first_parent][1]
    placements[0] = chain[0].origin
    frames = {base_name, first_parent} | {j.child for j in chain}
    lumped = [Lumped(lk, where[lk][0], where[lk][2]) for lk in order if lk not in frames]
    link_rows = _link_rows(c, bodies, where, chain)
    gravity, description, sources = _armkit_extras(root, c)
    if description is None:
        description = " ".join(
            line.strip() for line in _explain_text(c.source, base_name, tip, chain, lumped, n)
        )
    if sources is None:
        sources = [f"URDF file {c.source}"] if c.source != "<string>" else []
    with implausible_inertia("ignore"):  # each body's inertia was checked as it was read
        try:
            robot = Robot.from_placements(
                placements,
                [j.axis for j in chain],
                ["P" if j.type == "prismatic" else "R" for j in chain],
                links=link_rows,
                name=name,
                base=T_world_0,
                tool=where[tip][1],
                gravity=gravity,
                description=description,
                sources=sources,
            )
        except ModelError as e:  # say which line: check the links one by one
            _link_error(c, bodies, chain, link_rows)
            raise FileFormatError(f"{c.source}: {e}") from None
    outside = tuple(b for b in bodies if b not in where)
    return UrdfChain(
        robot=robot,
        source=c.source,
        base=base_name,
        tip=tip,
        joints=tuple(j.name for j in chain),
        leaves=leaves,
        lumped=tuple(lumped),
        outside=outside,
        visuals=_visuals(c, root, where, T_world_0) if visuals else (),
    )


def _place(
    c: _Ctx, children: dict[str, list[_Joint]], base_name: str, chain: list[_Joint]
) -> tuple[dict[str, tuple[int, np.ndarray, tuple[str, ...]]], list[np.ndarray], list[str]]:
    """Walk the tree below the base: every link's place (the chain link k it is part of,
    ``T_k_link``, the joints locked on the way), the chain's joint placements, and the
    links in the order reached."""
    number = {j.name: i for i, j in enumerate(chain, start=1)}
    names = set(number)
    where: dict[str, tuple[int, np.ndarray, tuple[str, ...]]] = {base_name: (0, np.eye(4), ())}
    placements: list[np.ndarray] = [np.eye(4)] * len(chain)
    todo = [base_name]
    order = [base_name]
    while todo:
        link = todo.pop()
        k, T_k_link, locked = where[link]
        for j in children[link]:
            if j.name in number:
                m = number[j.name]
                placements[m - 1] = T_k_link @ j.origin
                where[j.child] = (m, np.eye(4), ())
            else:
                q = _lock_value(j, c, names)
                lock = (*locked, j.name) if j.type != "fixed" else locked
                where[j.child] = (k, T_k_link @ j.origin @ _motion(j, q), lock)
            todo.append(j.child)
            order.append(j.child)
    return where, placements, order


def _link_rows(
    c: _Ctx,
    bodies: dict[str, _Body],
    where: dict[str, tuple[int, np.ndarray, tuple[str, ...]]],
    chain: list[_Joint],
) -> list[dict[str, Any]]:
    """The fields of each chain link: its joint's, and the inertia of the bodies lumped
    into it (when any body has one)."""
    link_rows = []
    with np.errstate(all="ignore"):
        masses = _lump(bodies, where, len(chain))
    any_inertial = any(m is not None for m, _, _ in masses[1:])
    for i, j in enumerate(chain, start=1):
        row: dict[str, Any] = {"name": j.child}
        row.update(_link_fields(j, c))
        m, com, I = masses[i]
        if any_inertial:
            row.update(mass=m or 0.0, com=com, inertia=I)
        if j.type == "continuous":
            row.pop("qlim", None)
        link_rows.append(row)
    return link_rows


def _link_error(
    c: _Ctx, bodies: dict[str, _Body], chain: list[_Joint], link_rows: list[dict[str, Any]]
) -> None:
    """Check the links one by one: a FileFormatError naming the line of the first that is
    wrong (returns when each is right alone)."""
    for i, (j, row) in enumerate(zip(chain, link_rows, strict=True), start=1):
        kind = "prismatic" if j.type == "prismatic" else "revolute"
        try:
            validate_link(
                Link(joint=kind, **row),
                f"{c.source}, line "
                f"{bodies[j.child].line}: link {i} ({brief(j.child)}, the child "
                f"of joint {brief(j.name)})",
            )
        except ModelError as e2:
            raise FileFormatError(str(e2)) from None


def _visuals(
    c: _Ctx, root: _El, where: dict[str, tuple[int, np.ndarray, tuple[str, ...]]], T_world_0: Any
) -> tuple[Visual, ...]:
    """The visuals of the links in ``where`` (link -> its frame k and ``T_k_link``; for
    k = 0 the placement is in the base link's frame, the world, and is moved into {0})."""
    named = {}
    for m in root.all("material"):
        rgba = _rgba(c, m)
        if rgba is not None:
            named[m.attrs.get("name", "")] = rgba
    T_0_world = np.linalg.inv(T_world_0)
    out = []
    for el in root.all("link"):
        link = el.attrs.get("name", "")
        if link not in where:
            continue
        k, T_k_link, _ = where[link]
        if k == 0:
            T_k_link = T_0_world @ T_k_link
        for v in el.all("visual"):
            what = f"link {brief(link)}: visual"
            g = c.one(v, "geometry", what)
            shapes = [] if g is None else g.children
            if len(shapes) != 1:
                raise c.error(
                    g or v, f"{what}: <geometry> needs one of <mesh>, <box>, <cylinder>, <sphere>"
                )
            shape = shapes[0]
            filename = None
            if shape.tag == "box":
                size = tuple(c.vector(shape, "size", what + " box", (0, 0, 0)).tolist())
            elif shape.tag == "cylinder":
                size = (c.number(shape, "radius", what), c.number(shape, "length", what))
            elif shape.tag == "sphere":
                size = (c.number(shape, "radius", what),)
            else:
                filename = shape.attrs.get("filename", "").strip()
                if not filename:
                    raise c.error(shape, f"{what}: <mesh> needs a filename")
                size = tuple(c.vector(shape, "scale", what + " mesh", (1, 1, 1)).tolist())
            if not all(x >= 0 for x in size):
                raise c.error(shape, f"{what}: the {shape.tag}'s sizes must be >= 0; got {size}")
            m = c.one(v, "material", what)
            rgba = None if m is None else _rgba(c, m)
            if m is not None and rgba is None:
                rgba = named.get(m.attrs.get("name", ""))
            out.append(Visual(link, k, T_k_link @ c.origin(v, what), shape.tag, size, filename,
                              rgba, v.line))  # fmt: skip
    return tuple(out)


def _rgba(c: _Ctx, material: _El) -> tuple[float, float, float, float] | None:
    """A material's ``<color rgba="r g b a">`` (each in [0, 1]), or None without one."""
    color = c.one(material, "color", "material")
    if color is None or "rgba" not in color.attrs:
        return None
    parts = color.attrs["rgba"].split()
    values = [c._number(color, p, "rgba", "material color") for p in parts[:5]]
    if len(values) != 4 or not all(0 <= x <= 1 for x in values):
        raise c.error(color, f"material color: rgba must be 4 numbers in [0, 1]; got "
                             f"{brief(color.attrs['rgba'][:60])}")  # fmt: skip
    return (values[0], values[1], values[2], values[3])


def _explain_text(
    source: str, base: str, tip: str, chain: list[_Joint], lumped: list[Lumped], n: int
) -> list[str]:
    lines = [f"Read from URDF {source}: the chain from {base} to {tip}."]
    for k in range(1, n + 1):
        into = [lp.link for lp in lumped if lp.into == k]
        if into:
            lines.append(f"Lumped into link {k} ({chain[k - 1].child}): {', '.join(into)}.")
    return lines


def _lump(
    bodies: dict[str, _Body], where: dict[str, tuple[int, np.ndarray, tuple[str, ...]]], n: int
) -> list[tuple[float | None, np.ndarray, np.ndarray]]:
    """Per chain link 0..n: total mass (None: no link of it has an <inertial>), centre of
    mass in its frame and inertia about that centre in its axes."""
    parts: list[list[tuple[float, np.ndarray, np.ndarray]]] = [[] for _ in range(n + 1)]
    has = [False] * (n + 1)
    for name, (k, T, _) in where.items():
        b = bodies[name]
        if b.mass is None:
            continue
        has[k] = True
        R = T[:3, :3]
        I = R @ b.inertia @ R.T
        parts[k].append((b.mass, R @ b.com + T[:3, 3], (I + I.T) / 2))
    out: list[tuple[float | None, np.ndarray, np.ndarray]] = []
    for k in range(n + 1):
        if not has[k]:
            out.append((None, np.zeros(3), np.zeros((3, 3))))
            continue
        m = sum(p[0] for p in parts[k])
        if len(parts[k]) == 1:
            out.append(parts[k][0])
            continue
        com = sum(p[0] * p[1] for p in parts[k]) / m if m > 0 else np.zeros(3)
        I = np.zeros((3, 3))
        for mi, ci, Ii in parts[k]:
            r = ci - com  # parallel axes: I about com = I_i + m_i (|r|^2 E - r r^T)
            I += Ii + mi * (float(r @ r) * np.eye(3) - np.outer(r, r))
        out.append((m, com, (I + I.T) / 2))
    return out


def _armkit_extras(root: _El, c: _Ctx) -> tuple[Any, str | None, list[str] | None]:
    g_el = c.one(root, "armkit:gravity", "robot")
    gravity = None if g_el is None else c.vector(g_el, "xyz", "gravity", (0, 0, 0))
    d_el = c.one(root, "armkit:description", "robot")
    if d_el is None:  # not written by armkit: say where the robot comes from
        return gravity, None, None
    sources = ["".join(s.text) for s in root.all("armkit:source")]
    return gravity, "".join(d_el.text), sources


def loads_urdf(
    data: bytes | str,
    source: str = "<string>",
    *,
    tip: str | None = None,
    base: str | None = None,
    strict: bool = False,
) -> Robot:
    """A robot from the text (or bytes) of a URDF file; see :func:`read_urdf`."""
    return read_urdf(data, source, tip=tip, base=base, strict=strict).robot


def _read_bytes(path: str | os.PathLike[str]) -> tuple[bytes, str]:
    p = Path(path)
    source = str(p)
    try:
        size = p.stat().st_size
        if size > MAX_BYTES:
            raise FileFormatError(
                f"{source}: {size / 2**20:.1f} MiB; URDF files over {MAX_BYTES // 2**20} MiB "
                "are not read"
            )
        with p.open("rb") as f:
            data = f.read(MAX_BYTES + 1)  # the file may have grown since stat
    except OSError as e:
        raise FileFormatError(
            f"{brief(source, 200)}: cannot read the file: {e.strerror or type(e).__name__}"
        ) from None
    return data, source


def load_urdf(
    path: str | os.PathLike[str],
    *,
    tip: str | None = None,
    base: str | None = None,
    strict: bool = False,
) -> Robot:
    """A robot from a URDF file; see :func:`read_urdf`."""
    data, source = _read_bytes(path)
    return read_urdf(data, source, tip=tip, base=base, strict=strict).robot


def read_urdf_file(
    path: str | os.PathLike[str],
    *,
    tip: str | None = None,
    base: str | None = None,
    strict: bool = False,
    visuals: bool = False,
) -> UrdfChain:
    """:func:`read_urdf` of a file."""
    data, source = _read_bytes(path)
    return read_urdf(data, source, tip=tip, base=base, strict=strict, visuals=visuals)


def is_urdf(path: str | os.PathLike[str]) -> bool:
    """True for a ``.urdf`` file name, or an existing file that starts like XML."""
    try:
        p = Path(path)
    except TypeError:
        return False
    if p.suffix.lower() == ".urdf":
        return True
    try:
        if p.suffix.lower() in (".yaml", ".yml") or not p.is_file():
            return False
        with p.open("rb") as f:
            head = f.read(256).lstrip(b"\xef\xbb\xbf \t\r\n")
    except OSError:
        return False
    return head.startswith(b"<")


# --------------------------------------------------------------------------------- write
def escape(text: str) -> str:
    """Text for XML character data."""
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def quoteattr(text: str) -> str:
    """A double-quoted XML attribute value (tabs and newlines kept as references)."""
    text = escape(text).replace('"', "&quot;")
    return '"' + text.replace("\n", "&#10;").replace("\r", "&#13;").replace("\t", "&#9;") + '"'


def _f(x: float) -> str:
    return repr(float(x) + 0.0)  # shortest exact text; + 0.0: no "-0.0"


def _v(v: Any) -> str:
    return " ".join(_f(x) for x in np.ravel(v))


def _origin(T: np.ndarray, pad: str) -> str:
    if np.array_equal(T, np.eye(4)):
        return ""
    return f'{pad}<origin xyz="{_v(T[:3, 3])}" rpy="{_v(rpy_from_matrix(T[:3, :3]))}"/>\n'


def _unique(want: str, taken: set[str]) -> str:
    name = want
    while name in taken:
        name += "_"
    taken.add(name)
    return name


def dumps_urdf(robot: Robot) -> str:
    """The text of a URDF file for ``robot``; reading it back gives a general chain with the
    same kinematics, dynamics, limits and friction (floats written exactly; rotations as
    roll-pitch-yaw, so placements to rounding)."""
    if not isinstance(robot, Robot):
        raise ModelError(f"dumps_urdf needs a Robot; got {type(robot).__name__}")
    general = robot.convention == "general"
    pre, post = robot.joint_placements
    taken = set(robot.link_names)
    has_base = not np.array_equal(robot.base, np.eye(4))
    world = _unique("world", taken) if has_base else ""
    frame0 = _unique("base_link", taken)
    out = [
        '<?xml version="1.0"?>\n',
        "<!-- written by armkit"
        f"{'' if general else f' from a {robot.convention}-DH robot, as its general chain'}"
        " -->\n",
        f"<robot name={quoteattr(robot.name)} xmlns:armkit={quoteattr(NAMESPACE)}>\n",
        f'  <armkit:gravity xyz="{_v(robot.gravity)}"/>\n',
    ]
    out.append(f"  <armkit:description>{escape(robot.description)}</armkit:description>\n")
    for s in robot.sources:
        out.append(f"  <armkit:source>{escape(s)}</armkit:source>\n")
    if has_base:
        out.append(f"  <link name={quoteattr(world)}/>\n")
        out.append(_fixed(f"{frame0}_fixed", world, frame0, robot.base))
    out.append(f"  <link name={quoteattr(frame0)}/>\n")
    prev = frame0
    post_prev = np.eye(4)
    for i, lk in enumerate(robot.links):
        if general:
            origin, axis, T_link = lk.placement, lk.axis, np.eye(4)
        else:  # URDF link i = joint frame {i-1} @ pre_i @ M(q); frame {i} = it @ post_i
            origin, axis, T_link = post_prev @ pre[i], np.array([0.0, 0.0, 1.0]), post[i]
            post_prev = post[i]
        kind = lk.joint if lk.joint == "prismatic" or lk.qlim else "continuous"
        out.append(f"  <link name={quoteattr(lk.name)}>\n")
        if lk.mass is not None:
            R = T_link[:3, :3]
            com = R @ lk.com + T_link[:3, 3]
            I = R @ lk.inertia @ R.T
            out.append(
                "    <inertial>\n"
                f'      <origin xyz="{_v(com)}" rpy="0 0 0"/>\n'
                f'      <mass value="{_f(lk.mass)}"/>\n'
                f'      <inertia ixx="{_f(I[0, 0])}" ixy="{_f(I[0, 1])}" ixz="{_f(I[0, 2])}" '
                f'iyy="{_f(I[1, 1])}" iyz="{_f(I[1, 2])}" izz="{_f(I[2, 2])}"/>\n'
                "    </inertial>\n"
            )
        out.append("  </link>\n")
        jn = quoteattr(f"{lk.name}_joint")
        out.append(f'  <joint name={jn} type="{kind}">\n')
        out.append(_origin(origin, "    "))
        out.append(
            f"    <parent link={quoteattr(prev)}/>\n    <child link={quoteattr(lk.name)}/>\n"
        )
        out.append(f'    <axis xyz="{_v(axis)}"/>\n')
        lim = "" if lk.qlim is None else f'lower="{_f(lk.qlim[0])}" upper="{_f(lk.qlim[1])}" '
        out.append(
            f'    <limit {lim}effort="{_f(lk.tau_max or 0)}" velocity="{_f(lk.qd_max or 0)}"/>\n'
        )
        if lk.viscous or lk.coulomb:
            out.append(f'    <dynamics damping="{_f(lk.viscous)}" friction="{_f(lk.coulomb)}"/>\n')
        if lk.armature:
            out.append(f'    <armkit:armature value="{_f(lk.armature)}"/>\n')
        out.append("  </joint>\n")
        prev = lk.name
    tool = robot.tool if general else post_prev @ robot.tool
    if not np.array_equal(tool, np.eye(4)):
        ee = _unique("ee", taken)
        out.append(f"  <link name={quoteattr(ee)}/>\n")
        out.append(_fixed(f"{ee}_fixed", prev, ee, tool))
    out.append("</robot>\n")
    return "".join(out)


def _fixed(name: str, parent: str, child: str, T: np.ndarray) -> str:
    return (
        f'  <joint name={quoteattr(name)} type="fixed">\n{_origin(T, "    ")}'
        f"    <parent link={quoteattr(parent)}/>\n    <child link={quoteattr(child)}/>\n"
        "  </joint>\n"
    )


def save_urdf(robot: Robot, path: str | os.PathLike[str]) -> Path:
    """Write ``robot`` as a URDF file (see :func:`dumps_urdf`)."""
    p = Path(path)
    p.write_text(dumps_urdf(robot), encoding="utf-8")
    return p
