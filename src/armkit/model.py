"""The manipulator model: an immutable serial chain of revolute and prismatic joints.

A :class:`Robot` is built from a DH table, standard (the notes, Spong) or modified (Craig),
or from the placements and axes of its joints (``convention="general"``, any serial chain:
:meth:`Robot.from_placements`, URDF), and always says which. Internally every joint is the
same general step, so that each description is only another constructor::

    T_{i-1,i} = pre_i @ M_i(q_i) @ post_i

``pre_i`` places joint i's frame in frame {i-1}; ``M_i`` is a rotation about (revolute) or
a translation along (prismatic) that frame's local z; ``post_i`` carries the moved joint
frame to frame {i}, the frame fixed to link i. Standard DH has ``pre_i = I`` and
``post_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)`` (so joint i acts about ``z_{i-1}``, as in the
notes); modified DH has ``pre_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta) Tz(d)`` and
``post_i = I`` (joint i acts about ``z_i``). The table's own entry for the joint variable is
an offset: ``theta_i = q_i + theta`` (revolute), ``d_i = q_i + d`` (prismatic).

A general chain gives, per joint, its ``placement`` (the joint frame in frame {i-1} at
``q = 0``, a 4x4 rigid transform) and its ``axis`` (a unit vector in that joint frame); link
i's frame {i} is the joint frame moved by the joint: ``T_{i-1,i} = placement_i @
Rot(axis_i, q_i)`` (revolute) or ``placement_i @ Trans(axis_i q_i)`` (prismatic), as in URDF.
Internally ``pre_i = placement_i @ R_i`` and ``post_i = R_i^T`` with ``R_i`` the rotation that
takes z onto the axis.

Per link, optionally: mass ``m_i``, centre of mass ``com`` in frame {i}, inertia tensor about
the centre of mass in the axes of frame {i}; and for dynamics beyond rigid links, motor
inertia (``armature``), ``viscous`` and ``coulomb`` friction, and the limits ``qlim``,
``qd_max`` and ``tau_max``.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import html
import math
import numbers
import warnings
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._packed import pack
from .errors import InputError, ModelError, PhysicallyImplausibleWarning, brief

__all__ = ["Convention", "JointType", "Link", "Robot"]

JointType = Literal["revolute", "prismatic"]
Convention = Literal["standard", "modified", "general"]
JOINT_TYPES = ("revolute", "prismatic")
CONVENTIONS = ("standard", "modified", "general")
DH_FIELDS = ("a", "alpha", "d", "theta")
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)


def _real(x: Any, what: str, finite: bool = True) -> float:
    """A real number (not a boolean, a string or a complex number) as a float; finite
    unless ``finite=False`` (joint limits: +-inf is no limit; NaN never)."""
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Real):
        if not (isinstance(x, np.ndarray) and x.shape == () and x.dtype.kind in "fiu"):
            raise ModelError(f"{what} must be a number; got {brief(x)}")
    try:
        v = float(x)
    except (OverflowError, ValueError, TypeError):
        raise ModelError(
            f"{what} must be a number within float64's range; got {brief(x)}"
        ) from None
    if math.isnan(v) or (finite and not math.isfinite(v)):
        raise ModelError(f"{what} must be a finite number; got {v}")
    return v


def _readonly(a: ArrayLike, shape: tuple[int, ...], what: str = "value") -> NDArray[np.float64]:
    """``a`` as a read-only float array of ``shape``; a ModelError naming ``what`` if it is
    not numbers of that shape."""
    if isinstance(a, (str, bytes, Mapping)):
        raise ModelError(f"{what} must be numbers of shape {shape}; got {brief(a)}")
    try:
        raw = np.asarray(a)
        if raw.dtype.kind not in "fiu" and raw.dtype != object:
            raise TypeError
        with np.errstate(over="ignore"):  # a longdouble beyond float64: inf, refused below
            arr = np.array([_real(v, what) for v in raw.ravel()] if raw.dtype == object else raw,
                           dtype=float)  # fmt: skip
    except (TypeError, ValueError, OverflowError):
        raise ModelError(f"{what} must be numbers of shape {shape}; got {brief(a)}") from None
    if not np.all(np.isfinite(arr)):
        want = {(3,): "3 finite numbers", (3, 3): "a finite 3x3 matrix",
                (4, 4): "a finite 4x4 matrix"}.get(shape, "finite numbers")  # fmt: skip
        raise ModelError(f"{what} must be {want}; got {brief(arr.tolist())}")
    if arr.shape != shape:
        if arr.size != math.prod(shape):
            raise ModelError(f"{what} must have shape {shape}; got shape {arr.shape}: {brief(a)}")
        arr = arr.reshape(shape)
    arr = arr.copy()
    arr.setflags(write=False)
    return arr


#: Names of an inertia tensor's entries in a mapping (robot files, Link): ``xx`` or
#: ``ixx`` (as URDF writes them), any case; entries not given are 0.
INERTIA_NAMES = {
    "xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2),
}  # fmt: skip


def inertia_matrix(value: Any, what: str = "inertia") -> NDArray[np.float64]:
    """An inertia tensor ``(3, 3)`` from a 3x3 matrix, three moments ``[Ixx, Iyy, Izz]``
    (a diagonal tensor) or a mapping of named entries (``{zz: 0.35}``, ``{ixx: .., iyz:
    ..}``; the products of inertia are mirrored, entries not given are 0)."""
    if isinstance(value, Mapping):
        I = np.zeros((3, 3))
        for key, v in value.items():
            k = str(key).lower()
            k = k[1:] if len(k) == 3 and k[0] == "i" else k
            if k not in INERTIA_NAMES:
                raise ModelError(
                    f"{what}: unknown entry {brief(key, 30)}; entries are xx, yy, zz, xy, xz, "
                    "yz (or ixx, ...)"
                )
            r, c = INERTIA_NAMES[k]
            I[r, c] = I[c, r] = _real(v, f"{what} {k}")
        return _readonly(I, (3, 3), what)
    try:
        size = np.size(value) if not isinstance(value, (str, bytes)) else -1
    except Exception:
        size = -1
    if size == 3 and np.ndim(value) == 1:
        return _readonly(np.diag(_readonly(value, (3,), what)), (3, 3), what)
    if size != 9:
        raise ModelError(
            f"{what} must be a 3x3 matrix, three moments [Ixx, Iyy, Izz] or named entries "
            f"{{xx: .., zz: ..}}; got {brief(value)}"
        )
    return _readonly(value, (3, 3), what)


def _dh_matrix(kind: str, a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    """The fixed factor of one DH step: ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` (standard) or,
    called with ``a, alpha`` of the previous row, the pieces of the modified step."""
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    if kind == "standard":
        return np.array(
            [
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [0.0, sa, ca, d],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
    # modified: Rx(alpha) Tx(a) Rz(theta) Tz(d)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -d * sa],
            [st * sa, ct * sa, ca, d * ca],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _check_rigid(T: np.ndarray, what: str) -> None:
    if T.shape != (4, 4):
        raise ModelError(f"{what} must be a 4x4 homogeneous transform; got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ModelError(f"{what} contains NaN or infinite values")
    R = T[:3, :3]
    if not np.allclose(T[3], [0, 0, 0, 1], atol=1e-12):
        raise ModelError(f"{what}: the last row must be [0, 0, 0, 1]; got {brief(T[3].tolist())}")
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
        raise ModelError(f"{what}: the rotation part must be orthonormal with det +1")


@dataclass(frozen=True, eq=False)
class Link:
    """Link i of a serial chain and the joint i that moves it.

    DH fields are in the convention of the robot that holds the link. For a modified-DH
    robot, ``a`` and ``alpha`` of row i are Craig's ``a_{i-1}`` and ``alpha_{i-1}``.

    Attributes:
        joint: ``"revolute"`` or ``"prismatic"``.
        a, alpha, d, theta: the DH row (m, rad); the entry of the joint variable is an
            offset: ``theta_i = q_i + theta`` or ``d_i = q_i + d``.
        name: link name (defaults to ``"link<i>"``).
        qlim: ``(lower, upper)`` joint limits (rad or m) or ``None`` for none.
        mass: kg, or ``None`` when the link has no inertial parameters.
        com: centre of mass in frame {i}, shape ``(3,)`` (m).
        inertia: inertia tensor about the centre of mass in the axes of frame {i},
            shape ``(3, 3)`` (kg m^2).
        armature: motor (rotor) inertia reflected to the joint, kg m^2 or kg.
        viscous, coulomb: friction ``tau_f = viscous * qd + coulomb * sign(qd)``.
        qd_max, tau_max: velocity and effort limits (symmetric), or ``None``.
        placement: general chains only (``convention="general"``): joint i's frame in
            frame {i-1} at ``q = 0``, a ``(4, 4)`` rigid transform (default identity).
        axis: general chains only: the joint axis, a ``(3,)`` vector in the joint frame
            (default ``[0, 0, 1]``; normalised to unit length).

    A general chain's link has no DH row: its a, alpha, d, theta stay 0 (an offset goes
    into the placement). Its frame {i} is the joint frame moved by ``q_i``.
    """

    joint: JointType = "revolute"
    a: float = 0.0
    alpha: float = 0.0
    d: float = 0.0
    theta: float = 0.0
    name: str = ""
    qlim: tuple[float, float] | None = None
    mass: float | None = None
    com: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    inertia: NDArray[np.float64] = field(default_factory=lambda: np.zeros((3, 3)))
    armature: float = 0.0
    viscous: float = 0.0
    coulomb: float = 0.0
    qd_max: float | None = None
    tau_max: float | None = None
    placement: NDArray[np.float64] | None = None
    axis: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        # Normalise types so that a Link is immutable and comparable (a ModelError names the
        # field that is not a number of the right shape); validation of values happens in
        # Robot, where the link's index is known for the message.
        set_ = object.__setattr__
        where = (
            f"Link {brief(self.name, 40)}" if isinstance(self.name, str) and self.name else "Link"
        )
        if not isinstance(self.name, str):
            raise ModelError(f"{where}: name must be a string; got {brief(self.name)}")
        if not isinstance(self.joint, str):
            raise ModelError(
                f"{where}: joint must be 'revolute' or 'prismatic'; got {brief(self.joint)}"
            )
        if self.placement is not None:
            set_(self, "placement", _readonly(self.placement, (4, 4), f"{where}: placement"))
        if self.axis is not None:
            set_(self, "axis", _readonly(self.axis, (3,), f"{where}: axis"))
        for f in ("a", "alpha", "d", "theta", "armature", "viscous", "coulomb"):
            set_(self, f, _real(getattr(self, f), f"{where}: {f}"))
        for f in ("mass", "qd_max", "tau_max"):
            v = getattr(self, f)
            set_(self, f, None if v is None else _real(v, f"{where}: {f}"))
        if self.qlim is not None:
            lim = self.qlim
            if isinstance(lim, (str, bytes, Mapping)) or np.size(lim) != 2:
                raise ModelError(f"{where}: qlim must be (lower, upper) or None; got {brief(lim)}")
            lo, hi = np.ravel(np.asarray(lim, dtype=object))
            set_(self, "qlim", (_real(lo, f"{where}: qlim", finite=False),
                                _real(hi, f"{where}: qlim", finite=False)))  # fmt: skip
        set_(self, "com", _readonly(self.com, (3,), f"{where}: com"))
        set_(self, "inertia", inertia_matrix(self.inertia, f"{where}: inertia"))

    @property
    def is_revolute(self) -> bool:
        return self.joint == "revolute"

    @property
    def has_inertia(self) -> bool:
        """True when the link carries inertial parameters (a mass, possibly zero)."""
        return self.mass is not None

    def _same(self, other: Link) -> bool:
        for f in dataclasses.fields(self):
            x, y = getattr(self, f.name), getattr(other, f.name)
            if isinstance(x, np.ndarray):
                if not np.array_equal(x, y):
                    return False
            elif x != y:
                return False
        return True

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Link) and self._same(other)

    __hash__ = None  # type: ignore[assignment]

    def replace(self, **changes: Any) -> Link:
        """A copy with some fields changed. ``mass=None`` (no inertial parameters) clears
        ``com`` and ``inertia`` too, unless they are given."""
        if "mass" in changes and changes["mass"] is None:
            changes.setdefault("com", np.zeros(3))
            changes.setdefault("inertia", np.zeros((3, 3)))
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise ModelError(
                f"Link.replace: unknown field(s) {brief(unknown)}; fields are "
                f"{', '.join(f.name for f in dataclasses.fields(self))}"
            )
        return dataclasses.replace(self, **changes)


class JointChain:
    """What a chain says of its joints, from its ``links`` (each with ``joint``, ``name``
    and ``is_revolute``): shared by :class:`Robot` and
    :class:`armkit.symbolic.SymbolicRobot`."""

    links: tuple[Any, ...]

    @property
    def n(self) -> int:
        """Number of joints (degrees of freedom)."""
        return len(self.links)

    @property
    def joint_types(self) -> tuple[str, ...]:
        return tuple(lk.joint for lk in self.links)

    @property
    def structure(self) -> str:
        """Joint types as letters, e.g. ``"RRPRRR"`` for the Stanford arm."""
        return "".join("R" if lk.is_revolute else "P" for lk in self.links)

    @property
    def link_names(self) -> tuple[str, ...]:
        return tuple(lk.name for lk in self.links)


@dataclass(frozen=True, eq=False)
class Robot(JointChain):
    """An immutable serial manipulator built from a DH table.

    Args:
        links: the rows of the DH table, link 1 first.
        convention: ``"standard"`` (the notes, Spong: joint i about ``z_{i-1}``,
            ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``), ``"modified"`` (Craig:
            row i holds ``a_{i-1}, alpha_{i-1}, d_i, theta_i``,
            ``A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``) or ``"general"``
            (each link's ``placement`` and ``axis``, see :meth:`from_placements`). Required.
        name: the robot's name.
        base: ``T_world_0``, shape ``(4, 4)`` (default identity: world is frame {0}).
        tool: ``T_n_ee``, shape ``(4, 4)`` (default identity: the end effector is frame {n}).
        gravity: world-frame gravitational acceleration, shape ``(3,)``
            (default, when None: ``[0, 0, -9.81]``).
        description: free text about the robot.
        sources: where the parameters come from (citations), one string each.

    ``T_world_ee = base @ A_1(q_1) @ ... @ A_n(q_n) @ tool``. ``packed`` is the robot as the
    compiled kernels read it, a read-only ``(n + 1, WIDTH)`` array (armkit._packed).

    A Robot does not change: ``robot.gravity = g`` is an error; ``robot.replace(gravity=g)``
    is the robot with another gravity. ``idle_gravity`` is True when the gravity was left
    to its default and does no work on any joint (every revolute axis along it, every
    prismatic one across it: a planar arm in the x-y plane); the functions that depend on
    gravity then warn once (:class:`armkit.ModelWarning`).
    """

    links: tuple[Link, ...]
    convention: Convention
    name: str = "robot"
    base: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    tool: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    gravity: NDArray[np.float64] | None = None
    description: str = ""
    sources: tuple[str, ...] = ()

    # ------------------------------------------------------------------ construction
    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.name, str):
            raise ModelError(f"a robot's name must be a string; got {brief(self.name)}")
        me = f"robot {brief(self.name, 40)}"
        if not isinstance(self.convention, str) or self.convention not in CONVENTIONS:
            raise ModelError(
                f"{me}: convention must be 'standard' (DH, the notes), "
                f"'modified' (DH, Craig) or 'general' (placements and axes); "
                f"got {brief(self.convention)}"
            )
        if isinstance(self.links, (Link, str, bytes, Mapping)) or not isinstance(
            self.links, Iterable
        ):
            raise ModelError(f"{me}: links must be a sequence of Link; got {brief(self.links)}")
        links = tuple(self.links)
        if not links:
            raise ModelError(f"{me}: a robot needs at least one link")
        named = []
        for i, link in enumerate(links, start=1):
            if not isinstance(link, Link):
                raise ModelError(f"{me}: link {i} must be a Link; got {brief(link)}")
            if not link.name:
                link = dataclasses.replace(link, name=f"link{i}")
            where = f"{me}, link {i} ({brief(link.name, 40)})"
            validate_link(link, where)
            link = _chain_fields(link, self.convention, where)
            named.append(link)
        counts = Counter(lk.name for lk in named)  # O(n): a file may hold many links
        dup = sorted(x for x, c in counts.items() if c > 1)
        if dup:
            raise ModelError(f"{me}: link names must be unique; repeated: {brief(dup)}")
        set_(self, "links", tuple(named))
        for what in ("base", "tool"):
            T = _readonly(getattr(self, what), (4, 4), f"{me}: {what}")
            _check_rigid(T, f"{me}: {what}")
            set_(self, what, T)
        given = self.gravity is not None
        try:
            g = _readonly(self.gravity if given else DEFAULT_GRAVITY, (3,), f"{me}: gravity")
        except ModelError:
            g = np.full(3, np.nan)
        if not np.all(np.isfinite(g)):
            raise ModelError(f"{me}: gravity must be 3 finite numbers; got {brief(self.gravity)}")
        set_(self, "gravity", g)
        set_(self, "gravity_given", given)
        if not isinstance(self.description, str):
            raise ModelError(f"{me}: description must be a string; got {brief(self.description)}")
        src = self.sources
        if isinstance(src, str):
            src = (src,)
        if not isinstance(src, Iterable) or not all(isinstance(x, str) for x in src):
            raise ModelError(f"{me}: sources must be strings; got {brief(self.sources)}")
        set_(self, "sources", tuple(src))
        self._pack()

    def _pack(self) -> None:
        """The joint factors ``(pre, post)`` and the one packed array the kernels read
        (``packed``, armkit._packed), both read-only, made once."""
        set_ = object.__setattr__
        factors = [joint_factors(self.convention, lk) for lk in self.links]
        pre = np.array([f[0] for f in factors])
        post = np.array([f[1] for f in factors])
        pre.setflags(write=False)
        post.setflags(write=False)
        set_(self, "_factors", (pre, post))
        packed = pack(self)
        packed.setflags(write=False)
        set_(self, "packed", packed)
        set_(self, "idle_gravity", not self.gravity_given and self._gravity_does_no_work())

    def _gravity_does_no_work(self) -> bool:
        """Every revolute axis along the gravity and every prismatic one across it, at
        q = 0; then at every q (a turn about an axis along g keeps the others' angles to g),
        so gravity does no work on any joint and g(q) = 0."""
        norm = float(np.linalg.norm(self.gravity))
        if norm == 0.0:
            return False
        u = self.gravity / norm
        pre, post = self._factors  # type: ignore[attr-defined]
        T = self.base
        for i, lk in enumerate(self.links):
            joint = T @ pre[i]  # joint i's frame at q = 0: it moves about or along its z
            along = abs(float(joint[:3, 2] @ u))
            if (along < 1 - 1e-9) if lk.is_revolute else (along > 1e-9):
                return False
            T = joint @ post[i]
        return True

    def with_massless_links(self) -> Robot:
        """This robot with mass 0 (no centre of mass or inertia) for every link that has no
        inertial parameters: the massless links of a textbook statics problem. The robot
        itself when every link has them. Made once."""
        if self.has_inertia:
            return self
        made = self.__dict__.get("_massless")
        if made is None:
            links = tuple(lk if lk.has_inertia else lk.replace(mass=0.0) for lk in self.links)
            made = self.replace(links=links)
            object.__setattr__(self, "_massless", made)
        return made  # type: ignore[no-any-return]

    @classmethod
    def from_dh(
        cls,
        rows: Iterable[Mapping[str, Any] | Link],
        *,
        convention: Convention,
        name: str = "robot",
        base: ArrayLike | None = None,
        tool: ArrayLike | None = None,
        gravity: ArrayLike | None = None,
        description: str = "",
        sources: Sequence[str] = (),
    ) -> Robot:
        """Build a robot from DH rows given as :class:`Link` objects or mappings of Link
        fields, e.g. ``{"joint": "revolute", "a": 1.0, "alpha": 0.0, "d": 0.0}``."""
        links = []
        me = f"robot {brief(name, 40)}"
        if isinstance(rows, (str, bytes, Mapping)) or not isinstance(rows, Iterable):
            raise ModelError(
                f"{me}: rows must be a sequence of Link or mappings; got {brief(rows)}"
            )
        for i, row in enumerate(rows, start=1):
            if isinstance(row, Link):
                links.append(row)
                continue
            if not isinstance(row, Mapping):
                raise ModelError(f"{me}, link {i}: expected a Link or a mapping; got {brief(row)}")
            known = {f.name for f in dataclasses.fields(Link)}
            unknown = sorted(str(k) for k in set(row) - known)
            if unknown:
                raise ModelError(
                    f"{me}, link {i}: unknown field(s) {brief(unknown)}; "
                    f"expected some of {sorted(known)}"
                )
            try:
                links.append(Link(**row))
            except ModelError as e:
                raise ModelError(f"{me}, link {i}: {e}") from None
        return cls(
            links=tuple(links),
            convention=convention,
            name=name,
            base=np.eye(4) if base is None else base,
            tool=np.eye(4) if tool is None else tool,
            gravity=gravity,
            description=description,
            sources=tuple(sources),
        )

    @classmethod
    def from_placements(
        cls,
        placements: Sequence[ArrayLike],
        axes: Sequence[ArrayLike] | None = None,
        joints: str | Sequence[str] | None = None,
        *,
        links: Sequence[Mapping[str, Any]] | None = None,
        name: str = "robot",
        base: ArrayLike | None = None,
        tool: ArrayLike | None = None,
        gravity: ArrayLike | None = None,
        description: str = "",
        sources: Sequence[str] = (),
    ) -> Robot:
        """Any serial chain, from the placement and axis of each joint (``convention =
        "general"``, as URDF describes a chain).

        Args:
            placements: per joint i, ``T_{i-1,J_i}``: joint i's frame in frame {i-1} (the
                frame of link i-1; frame {0} for the first joint) at ``q = 0``, ``(4, 4)``.
            axes: per joint, its axis in its own frame, ``(3,)`` (default z).
            joints: joint types, ``"RRP..."`` or a list of ``"revolute"``/``"prismatic"``
                (default all revolute).
            links: per link, other :class:`Link` fields (``name``, ``mass``, ``com``,
                ``inertia``, ``qlim``, ...): frame {i}, in which com and inertia are given,
                is joint i's frame moved by ``q_i``.
            name, base, tool, gravity, description, sources: as for :class:`Robot`.

        ``T_{i-1,i}(q_i) = placement_i @ Rot(axis_i, q_i)`` (revolute) or ``placement_i @
        Trans(q_i axis_i)`` (prismatic); ``T_world_ee = base @ T_{0,1} ... T_{n-1,n} @ tool``.
        """
        me = f"robot {brief(name, 40)}"
        seqs = {}
        for what, value in (("placements", placements), ("axes", axes), ("links", links)):
            if value is None and what != "placements":
                continue
            try:
                if isinstance(value, (str, bytes, Mapping)):
                    raise TypeError
                seqs[what] = list(value)
            except TypeError:
                raise ModelError(
                    f"{me}: {what} must be a sequence, one per joint; got {brief(value)}"
                ) from None
        placements = seqs["placements"]
        n = len(placements)
        if axes is not None:
            axes = seqs["axes"]
            if len(axes) != n:
                raise ModelError(f"{me}: {len(axes)} axes for {n} placements; give one per joint")
        if joints is None:
            kinds = ["revolute"] * n
        else:
            letters = {"R": "revolute", "P": "prismatic"}
            if not isinstance(joints, (str, Sequence)):
                raise ModelError(f"{me}: joints must be 'RRP...' or a list of joint types; "
                                 f"got {brief(joints)}")  # fmt: skip
            given = list(joints) if isinstance(joints, str) else joints
            kinds = [letters.get(j, j) if isinstance(j, str) else j for j in given]
            if len(kinds) != n:
                raise ModelError(
                    f"{me}: {len(kinds)} joint types for {n} placements; give one per joint"
                )
        extra = list(links) if links is not None else [{}] * n
        if not all(isinstance(x, Mapping) for x in extra):
            raise ModelError(f"{me}: links must be mappings of Link fields; got {brief(extra)}")
        if len(extra) != n:
            raise ModelError(
                f"{me}: {len(extra)} link descriptions for {n} placements; give one per joint"
            )
        rows = []
        for i in range(n):
            row = dict(extra[i])
            for f in ("joint", "placement", "axis", *DH_FIELDS):
                if f in row:
                    raise ModelError(
                        f"{me}, link {i + 1}: {f!r} is given by from_placements' "
                        "own arguments, not in links"
                    )
            row["joint"] = kinds[i]
            row["placement"] = placements[i]
            if axes is not None:
                row["axis"] = axes[i]
            rows.append(row)
        return cls.from_dh(
            rows, convention="general", name=name, base=base, tool=tool, gravity=gravity,
            description=description, sources=sources,
        )  # fmt: skip

    # ------------------------------------------------------------------ properties
    @property
    def qlim(self) -> NDArray[np.float64]:
        """Joint limits, shape ``(n, 2)``; ``-inf``/``inf`` where a joint has none."""
        out = np.array([lk.qlim if lk.qlim else (-np.inf, np.inf) for lk in self.links])
        out.setflags(write=False)
        return out

    @property
    def has_inertia(self) -> bool:
        """True when every link has inertial parameters (needed for dynamics)."""
        return all(lk.has_inertia for lk in self.links)

    @property
    def masses(self) -> NDArray[np.float64]:
        """Link masses, shape ``(n,)`` (0 for links without inertial parameters)."""
        return np.array([lk.mass or 0.0 for lk in self.links])

    @property
    def coms(self) -> NDArray[np.float64]:
        """Centres of mass in the link frames, shape ``(n, 3)``."""
        return np.array([lk.com for lk in self.links])

    @property
    def inertias(self) -> NDArray[np.float64]:
        """Inertia tensors about the centres of mass, link-frame axes, ``(n, 3, 3)``."""
        return np.array([lk.inertia for lk in self.links])

    @property
    def joint_placements(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The general-chain form: ``(pre, post)``, each ``(n, 4, 4)``, with
        ``T_{i-1,i} = pre_i @ M_i(q_i) @ post_i`` (``M_i`` about or along z)."""
        return self._factors  # type: ignore[attr-defined,no-any-return]

    def replace(self, **changes: Any) -> Robot:
        """A copy with some fields changed (validated again): ``robot.replace(gravity=[0,
        -9.81, 0])``, ``robot.replace(name="mine")``."""
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise ModelError(
                f"Robot.replace: unknown field(s) {brief(unknown)}; fields are "
                f"{', '.join(f.name for f in dataclasses.fields(self))}"
            )
        if not self.gravity_given:  # still the default unless changed
            changes.setdefault("gravity", None)
        return dataclasses.replace(self, **changes)

    def to_symbolic(self, parameters: str = "numeric") -> Any:
        """The :class:`armkit.symbolic.SymbolicRobot` of this robot (sympy): its numbers,
        exact where simple (``"numeric"``), or named (``"symbolic"``: ``a1``, ``m1``,
        ``lc1``, ``I1``, ``g``, ...); :meth:`SymbolicRobot.to_robot` is the way back."""
        from .symbolic import symbolic_robot

        return symbolic_robot(self, parameters)

    def to_dh(self) -> Robot:
        """An equivalent standard DH table (the notes' convention): the same joints, FK,
        Jacobians and dynamics, with base and tool taking up what the table's frames {0}
        and {n} leave out. See :func:`armkit.dh.dh_from_chain`.

        Raises:
            ModelError: no table reproduces the chain to 1e-9 (two joint axes nearly, but
                not exactly, parallel); the message says which.
        """
        from .dh import dh_from_chain

        return dh_from_chain(self)

    def random_q(self, size: int | tuple[int, ...] | None = None, seed: Any = None) -> np.ndarray:
        """Random configurations within the joint limits, shape ``(*size, n)``.

        Joints without limits draw from ``[-pi, pi]`` (revolute) or ``[-1, 1]`` m
        (prismatic).
        """

        def count(k: Any) -> int:
            if isinstance(k, (bool, np.bool_)) or not isinstance(k, (int, np.integer)) or k < 0:
                raise InputError(f"random_q: size must be an integer >= 0 or a tuple of them; "
                                 f"got {brief(size)}")  # fmt: skip
            return int(k)

        if size is None:
            shape: tuple[int, ...] = ()
        elif isinstance(size, (tuple, list)):
            shape = tuple(count(k) for k in size)
        else:
            shape = (count(size),)
        if math.prod(shape) * self.n > 2**31:
            raise InputError(
                f"random_q: {math.prod(shape):,} configurations of {self.n} joints are too many "
                "for one array (at most 2**31 numbers); draw them in parts"
            )
        try:
            rng = np.random.default_rng(seed)
        except (TypeError, ValueError):
            raise InputError(
                f"random_q: seed must be None, an integer >= 0 or a numpy Generator; got "
                f"{brief(seed)}"
            ) from None
        lim = self.qlim.copy()
        for i, lk in enumerate(self.links):
            if not np.all(np.isfinite(lim[i])):
                lim[i] = (-math.pi, math.pi) if lk.is_revolute else (-1.0, 1.0)
        return lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.random((*shape, self.n))

    # ------------------------------------------------------------------ comparison
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Robot):
            return NotImplemented
        return (
            self.name == other.name
            and self.convention == other.convention
            and self.description == other.description
            and self.sources == other.sources
            and len(self.links) == len(other.links)
            and all(a == b for a, b in zip(self.links, other.links, strict=False))
            and np.array_equal(self.base, other.base)
            and np.array_equal(self.tool, other.tool)
            and np.array_equal(self.gravity, other.gravity)
        )

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------ display
    def _table(self, degrees: bool = False) -> tuple[list[str], list[list[str]]]:
        if self.convention == "general":
            return self._placement_table(degrees)
        mod = self.convention == "modified"
        unit = " (deg)" if degrees else ""
        head = (
            ["i", "name", "joint", "a_{i-1}", f"alpha_{{i-1}}{unit}", "d_i", f"theta_i{unit}",
             "qlim"]
            if mod
            else ["i", "name", "joint", f"theta_i{unit}", "d_i", "a_i", f"alpha_i{unit}", "qlim"]
        )  # fmt: skip
        ang = math.degrees if degrees else float
        rows = []
        for i, lk in enumerate(self.links, start=1):
            th = _offset(f"q{i}", ang(lk.theta)) if lk.is_revolute else _num(ang(lk.theta))
            d = _offset(f"q{i}", lk.d) if not lk.is_revolute else _num(lk.d)
            geo = (
                [_num(lk.a), _num(ang(lk.alpha)), d, th]
                if mod
                else [th, d, _num(lk.a), _num(ang(lk.alpha))]
            )
            rows.append([str(i), _short(lk.name, 40), lk.joint, *geo,
                         _limits(lk, degrees)])  # fmt: skip
        return head, rows

    def _placement_table(self, degrees: bool = False) -> tuple[list[str], list[list[str]]]:
        from .transforms import rpy_from_matrix

        head = ["i", "name", "joint", "xyz", "rpy (deg)" if degrees else "rpy", "axis", "qlim"]
        rows = []
        for i, lk in enumerate(self.links, start=1):
            P = lk.placement
            rpy = rpy_from_matrix(P[:3, :3])
            rows.append([str(i), _short(lk.name, 40), lk.joint, _vec(P[:3, 3]),
                         _vec(np.degrees(rpy) if degrees else rpy), _vec(lk.axis),
                         _limits(lk, degrees)])  # fmt: skip
        return head, rows

    def _summary(self) -> str:
        conv = {
            "modified": "modified DH (Craig: joint i about z_i)",
            "standard": "standard DH (Spong, the notes: joint i about z_{i-1})",
            "general": "general chain (joint placements and axes)",
        }[self.convention]
        return f"Robot {brief(self.name, 60)}: {self.n} joints ({self.structure}), {conv}"

    def _footer(self) -> list[str]:
        lines = []
        for what in ("base", "tool"):
            T = getattr(self, what)
            if not np.array_equal(T, np.eye(4)):
                lines.append(f"{what}: p = {_vec(T[:3, 3])}, R = {_vec(T[:3, :3].ravel())}")
        lines.append(f"gravity: {_vec(self.gravity)} m/s^2")
        has = sum(lk.has_inertia for lk in self.links)
        lines.append(
            "inertial parameters: " + ("all links" if has == self.n else f"{has} of {self.n} links")
        )
        return lines

    def describe(self, degrees: bool = False) -> str:
        """The robot as text: its convention, its DH table (or joint placements and axes)
        with the limits, base, tool, gravity and how many links have inertial parameters.
        ``degrees=True`` writes the angles (alpha, theta, rpy, revolute limits) in degrees;
        ``repr(robot)`` is ``describe()``, in radians."""
        if not isinstance(degrees, (bool, np.bool_)):
            raise InputError(f"describe: degrees must be True or False; got {brief(degrees)}")
        head, rows = self._table(bool(degrees))
        widths = [max(len(r[j]) for r in [head, *rows]) for j in range(len(head))]
        fmt = "  ".join(f"{{:<{w}}}" for w in widths)
        lines = [self._summary(), "  " + fmt.format(*head)]
        lines += ["  " + fmt.format(*r) for r in rows]
        lines += self._footer()
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self.describe()

    __str__ = __repr__

    def _repr_html_(self) -> str:
        head, rows = self._table()
        e = html.escape
        th = "".join(f"<th>{e(h)}</th>" for h in head)
        body = "".join("<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>" for r in rows)
        foot = "<br>".join(e(x) for x in self._footer())
        return (
            f"<div><b>{e(self._summary())}</b><table><thead><tr>{th}</tr></thead>"
            f"<tbody>{body}</tbody></table><small>{foot}</small></div>"
        )


#: A table entry this close to 0 is shown as 0: the rounding of a conversion (a URDF's DH
#: table has offsets of 2e-13 rad), not a length or an angle anyone meant (1 nm, 6e-8 deg).
SHOWN_AS_ZERO = 1e-9


def _num(x: float) -> str:
    if abs(x) < SHOWN_AS_ZERO:
        return "0"
    return f"{x + 0.0:.6g}"  # + 0.0: no "-0"


def _vec(v: Sequence[float]) -> str:
    return "[" + ", ".join(_num(float(x)) for x in v) + "]"


def _offset(var: str, off: float) -> str:
    if abs(off) < SHOWN_AS_ZERO:
        return var
    return f"{var} {'+' if off > 0 else '-'} {_num(abs(off))}"


def _short(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _limits(lk: Link, degrees: bool) -> str:
    if lk.qlim is None:
        return "-"
    lo, hi = lk.qlim
    if degrees and lk.is_revolute:
        lo, hi = math.degrees(lo), math.degrees(hi)
    return f"[{_num(lo)}, {_num(hi)}]"


def validate_link(lk: Link, where: str) -> None:
    """Raise ModelError, its message starting with ``where``, unless the link is valid; warn
    (:class:`~armkit.PhysicallyImplausibleWarning`) about an inertia no real body has, as
    :func:`check_inertia` says."""
    if lk.joint not in JOINT_TYPES:
        raise ModelError(f"{where}: joint must be 'revolute' or 'prismatic'; got {brief(lk.joint)}")
    for f in ("a", "alpha", "d", "theta", "armature", "viscous", "coulomb"):
        if not math.isfinite(getattr(lk, f)):
            raise ModelError(f"{where}: {f} must be a finite number; got {getattr(lk, f)}")
    for f in ("armature", "viscous", "coulomb"):
        if getattr(lk, f) < 0:
            raise ModelError(f"{where}: {f} must be >= 0; got {getattr(lk, f)}")
    for f in ("qd_max", "tau_max"):
        v = getattr(lk, f)
        if v is not None and not (v > 0):
            raise ModelError(f"{where}: {f} must be a positive number; got {v}")
    if lk.qlim is not None:
        lo, hi = lk.qlim
        if math.isnan(lo) or math.isnan(hi) or not lo < hi:
            raise ModelError(
                f"{where}: qlim must be [lower, upper] with lower < upper; got {lk.qlim}"
            )
    if lk.mass is None:
        if np.any(lk.com) or np.any(lk.inertia):
            raise ModelError(f"{where}: com or inertia given without a mass")
        return
    if not math.isfinite(lk.mass) or lk.mass < 0:
        raise ModelError(f"{where}: mass must be a finite number >= 0; got {lk.mass}")
    if not np.all(np.isfinite(lk.com)):
        raise ModelError(f"{where}: com must be 3 finite numbers; got {brief(lk.com.tolist())}")
    check_inertia(lk.inertia, where)


#: What :func:`check_inertia` does with a tensor no real body has (the triangle
#: inequality broken): ``"warn"`` (PhysicallyImplausibleWarning), ``"error"`` (ModelError)
#: or ``"ignore"``; set for a block of code by :func:`implausible_inertia`.
_IMPLAUSIBLE: contextvars.ContextVar[str] = contextvars.ContextVar(
    "armkit_implausible_inertia", default="warn"
)


@contextlib.contextmanager
def implausible_inertia(action: str) -> Iterator[None]:
    """Within the block, an inertia tensor that breaks the triangle inequality is
    ``"warn"``-ed about (the default), an ``"error"`` (strict loading) or ``"ignore"``-d
    (a robot checked already). Per thread and task (a context variable)."""
    if action not in ("warn", "error", "ignore"):
        raise ValueError(f"action must be 'warn', 'error' or 'ignore'; got {action!r}")
    token = _IMPLAUSIBLE.set(action)
    try:
        yield
    finally:
        _IMPLAUSIBLE.reset(token)


def check_inertia(I: ArrayLike, where: str) -> None:
    """Raise ModelError unless ``I`` is an inertia tensor the dynamics can use: finite,
    symmetric and positive semi-definite (then ``D(q)`` is positive semi-definite and the
    equations of motion are defined). A tensor whose principal moments break the triangle
    inequality ``I1 + I2 >= I3`` is that of no real body, but textbooks give such tensors
    (only the moment about the joint axis, ``[0, 0, I]``) and so do published models (the
    PUMA 560's link 1, ``[0, 0.35, 0]``): it is accepted with a
    :class:`~armkit.PhysicallyImplausibleWarning`, or refused in strict mode
    (:func:`implausible_inertia`)."""
    I = np.asarray(I, dtype=float)
    if I.shape != (3, 3) or not np.all(np.isfinite(I)):
        raise ModelError(f"{where}: inertia must be a finite 3x3 matrix")
    scale = float(np.abs(I).max())
    if scale == 0.0:
        return
    tol = 1e-9 * scale
    if not np.allclose(I, I.T, rtol=0, atol=tol):
        raise ModelError(f"{where}: inertia must be symmetric; got {brief(I.tolist(), 160)}")
    moments = np.linalg.eigvalsh(I / scale) * scale  # scaled: no overflow near 1e308
    shown = ", ".join(f"{m + 0.0:.6g}" for m in moments)
    if moments[0] < -tol:
        raise ModelError(
            f"{where}: inertia must be positive semi-definite (no negative principal moment); "
            f"principal moments {shown}"
        )
    if moments[0] + moments[1] < moments[2] - tol:
        action = _IMPLAUSIBLE.get()
        if action == "ignore":
            return
        text = (
            f"{where}: inertia is not that of a real body: principal moments {shown} break "
            f"the triangle inequality I1 + I2 >= I3 ({moments[0] + moments[1] + 0.0:.6g} < "
            f"{moments[2] + 0.0:.6g})"
        )
        if action == "error":
            raise ModelError(text + " (strict mode refuses it)")
        warnings.warn(
            text + "; the dynamics use it as given. Textbook and some published models do "
            "this; silence with warnings.filterwarnings('ignore', "
            "category=armkit.PhysicallyImplausibleWarning), refuse with strict=True",
            PhysicallyImplausibleWarning,
            stacklevel=caller_level(),
        )


def _frozen(kind: str) -> Any:
    """``__setattr__`` of an immutable model: an error that says how to make the changed
    copy (``robot.replace(gravity=...)``)."""

    def refuse(self: Any, name: str, value: Any) -> None:
        names = [f.name for f in dataclasses.fields(self)]
        me = kind.lower()
        if name in names:
            raise dataclasses.FrozenInstanceError(
                f"a {kind} does not change: {me}.{name} cannot be assigned; make the changed "
                f"copy with {me} = {me}.replace({name}=...)"
                + (" (then its kernels, pictures and formulas use it)" if kind == "Robot" else "")
            )
        raise dataclasses.FrozenInstanceError(
            f"a {kind} has no field {name!r} and does not change; fields: {', '.join(names)}"
        )

    return refuse


Robot.__setattr__ = _frozen("Robot")  # type: ignore[method-assign]
Robot.__delattr__ = lambda self, name: _frozen("Robot")(self, name, None)  # type: ignore[method-assign]
Link.__setattr__ = _frozen("Link")  # type: ignore[method-assign]
Link.__delattr__ = lambda self, name: _frozen("Link")(self, name, None)  # type: ignore[method-assign]


def caller_level() -> int:
    """The ``stacklevel`` of the first frame outside armkit: a warning then names the line
    of the user's ``armkit.load(...)`` or ``Robot(...)``, not armkit's own."""
    import os
    import sys

    here = os.path.dirname(os.path.abspath(__file__)) + os.sep

    def inside(code: Any) -> bool:  # armkit's own, or the __init__ a dataclass generated
        name = code.co_filename
        return name.startswith(here) or (name == "<string>" and code.co_name == "__init__")

    frame, level = sys._getframe(1), 1
    while frame is not None and inside(frame.f_code):
        frame, level = frame.f_back, level + 1
    return level


def axis_rotation(axis: ArrayLike) -> np.ndarray:
    """The rotation ``R`` that takes z onto the unit vector ``axis`` by the smallest turn
    (about ``z x axis``), shape ``(3, 3)``: ``R @ [0, 0, 1] = axis``."""
    a = np.asarray(axis, dtype=float)
    c = a[2]  # cos of the angle between z and the axis
    k = np.array([-a[1], a[0], 0.0])  # z x axis, |k| = sin of the angle
    s = float(np.linalg.norm(k))
    if s < 1e-15:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])  # z or -z (turn about x)
    k /= s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def joint_factors(convention: str, link: Link) -> tuple[np.ndarray, np.ndarray]:
    """``(pre, post)``, each ``(4, 4)``: the joint step ``T_{i-1,i} = pre @ M(q) @ post``
    with ``M`` a turn about or a slide along z."""
    eye = np.eye(4)
    if convention == "general":
        R = np.eye(4)
        R[:3, :3] = axis_rotation(link.axis)
        return link.placement @ R, R.T
    fixed = _dh_matrix(convention, link.a, link.alpha, link.d, link.theta)
    return (eye, fixed) if convention == "standard" else (fixed, eye)


def _chain_fields(lk: Link, convention: str, where: str) -> Link:
    """Check the link's geometry fields against the robot's convention, and give a general
    chain's link its defaults (identity placement, z axis, the axis made unit)."""
    if convention != "general":
        for f in ("placement", "axis"):
            if getattr(lk, f) is not None:
                raise ModelError(
                    f"{where}: {f} belongs to general chains (convention 'general'); a "
                    f"{convention}-DH link is given by a, alpha, d, theta"
                )
        return lk
    for f in DH_FIELDS:
        if getattr(lk, f) != 0.0:
            raise ModelError(
                f"{where}: a general chain's link has no DH row ({f} = {getattr(lk, f)}); "
                "put the offset into its placement"
            )
    P = np.eye(4) if lk.placement is None else np.array(lk.placement)
    _check_rigid(P, f"{where}: placement")
    a = np.array([0.0, 0.0, 1.0]) if lk.axis is None else np.array(lk.axis)
    if not np.all(np.isfinite(a)) or not np.linalg.norm(a) > 1e-12:
        raise ModelError(
            f"{where}: axis must be a nonzero finite 3-vector; got {brief(a.tolist())}"
        )
    return lk.replace(placement=P, axis=a / np.linalg.norm(a))
