"""The symbolic model: a robot whose numbers are sympy expressions.

A :class:`SymbolicRobot` holds the same description as :class:`armkit.Robot` (the DH rows
in the robot's convention, or a general chain's placements and axes; inertial parameters;
base, tool, gravity), each entry a sympy expression:

- :func:`symbolic_robot` ``(robot, parameters="numeric")``: a Robot's numbers, exact where
  they are simple (:func:`armkit.symbolic.exact`); ``parameters="symbolic"``: every nonzero
  DH entry, inertial parameter and the gravity become named symbols (the names below), and
  :func:`parameter_values` gives their numbers.
- :func:`robot_from_dh`: a table whose entries are sympy expressions (or numbers, or text).

Parameter names (``parameters="symbolic"``), link i counting from 1:

==========================  =========================================================
``a{i}, alpha{i}, d{i},``   standard DH row i (``theta{i}`` and ``d{i}`` of the joint
``theta{i}``                variable are its offset, as in the table)
``a{i-1}, alpha{i-1}``      modified DH (Craig's row i holds ``a_{i-1}, alpha_{i-1}``)
``m{i}``                    mass of link i (positive)
``lc{i}``                   the textbook's distance from joint i to the centre of mass,
                            when it lies on the link's x axis: the centre of mass is
                            ``[lc{i} - a{i}, 0, 0]`` in frame {i} (standard DH, frame {i}
                            at the link's far end), ``[lc{i}, 0, 0]`` (modified DH)
``c{i}x, c{i}y, c{i}z``     centre of mass in frame {i}, otherwise
``I{i}``                    the textbook's moment of inertia about the joint axis direction
                            (``I{i}zz``) of a planar arm's link (every ``alpha`` 0) whose
                            tensor is diagonal
``I{i}xx ... I{i}yz``       inertia tensor about the centre of mass, frame {i} axes
``Ia{i}``                   armature (motor inertia reflected to joint i)
``g`` or ``gx, gy, gz``     gravity: ``g`` (positive) when it lies along one axis
==========================  =========================================================

Zero entries stay 0; base, tool and a general chain's placements stay numbers (exact
where simple). Joint symbols are ``q1..qn``, ``qd1..qdn``, ``qdd1..qddn`` (real).

Symbols are matched by name wherever armkit takes values for them
(:meth:`SymbolicRobot.to_robot`, :func:`armkit.symbolic.subs`,
:meth:`EquationsOfMotion.subs`, ``lambdify(values=)``, ``compare``): a plain
``sympy.Symbol("lc1")`` is armkit's ``lc1`` (which carries assumptions: real, positive).
:meth:`SymbolicRobot.to_robot` turns a symbolic robot back into an :class:`armkit.Robot`
with numbers for its symbols, to simulate or draw; :meth:`armkit.Robot.to_symbolic` is
the other way.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import sympy as sp

from ..errors import InputError, ModelError, brief
from ..model import JointChain, Robot
from ._numbers import exact, exact_matrix, joint_name_clash, to_expr

__all__ = [
    "JointSymbols",
    "SymbolicLink",
    "SymbolicRobot",
    "joint_symbols",
    "parameter_values",
    "robot_from_dh",
    "symbolic_robot",
]

Matrix = sp.ImmutableMatrix


class JointSymbols(NamedTuple):
    """The joint symbols of an n-joint arm: ``q = (q1, ..., qn)``, ``qd``, ``qdd``."""

    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    qdd: tuple[sp.Symbol, ...]


def _joint_symbols(n: int) -> JointSymbols:
    def make(prefix: str) -> tuple[sp.Symbol, ...]:
        return tuple(sp.Symbol(f"{prefix}{i}", real=True) for i in range(1, n + 1))

    return JointSymbols(make("q"), make("qd"), make("qdd"))


@dataclass(frozen=True, eq=False)
class SymbolicLink:
    """Link i and joint i, entries sympy expressions (see :class:`armkit.Link`)."""

    joint: str
    a: sp.Expr = sp.S.Zero
    alpha: sp.Expr = sp.S.Zero
    d: sp.Expr = sp.S.Zero
    theta: sp.Expr = sp.S.Zero
    name: str = ""
    mass: sp.Expr | None = None
    com: Matrix = field(default_factory=lambda: sp.ImmutableMatrix([0, 0, 0]))
    inertia: Matrix = field(default_factory=lambda: sp.ImmutableMatrix.zeros(3, 3))
    armature: sp.Expr = sp.S.Zero
    placement: Matrix | None = None
    axis: Matrix | None = None

    @property
    def is_revolute(self) -> bool:
        return self.joint == "revolute"


@dataclass(frozen=True, eq=False)
class SymbolicRobot(JointChain):
    """A serial chain with sympy entries; ``T_world_ee = base @ A_1(q1) ... A_n(qn) @ tool``
    in the robot's convention (``"standard"``, ``"modified"`` or ``"general"``), exactly as
    :class:`armkit.Robot`.

    Attributes:
        values: ``{symbol: number}`` for symbolic parameters that stand for a robot's
            numbers (``parameters="symbolic"``); empty otherwise.
        source: the :class:`armkit.Robot` it was made from, if any.
        gravity_given: False when the gravity is the default ``[0, 0, -9.81]`` nobody
            gave (then a gravity that does no work on any joint is warned of).
    """

    name: str
    convention: str
    links: tuple[SymbolicLink, ...]
    base: Matrix
    tool: Matrix
    gravity: Matrix
    values: Mapping[sp.Symbol, float] = field(default_factory=dict)
    source: Robot | None = None
    _cache: dict = field(default_factory=dict, repr=False)
    gravity_given: bool = True

    @property
    def symbols(self) -> JointSymbols:
        return _joint_symbols(self.n)

    @property
    def q(self) -> tuple[sp.Symbol, ...]:
        return self.symbols.q

    @property
    def qd(self) -> tuple[sp.Symbol, ...]:
        return self.symbols.qd

    @property
    def qdd(self) -> tuple[sp.Symbol, ...]:
        return self.symbols.qdd

    @property
    def has_inertia(self) -> bool:
        return all(lk.mass is not None for lk in self.links)

    @property
    def parameters(self) -> tuple[sp.Symbol, ...]:
        """The free symbols of the model (its parameters), sorted by name."""
        out: set = set(self.gravity.free_symbols) | self.base.free_symbols | self.tool.free_symbols
        for lk in self.links:
            for v in (lk.a, lk.alpha, lk.d, lk.theta, lk.armature, lk.mass):
                if v is not None:
                    out |= v.free_symbols
            out |= lk.com.free_symbols | lk.inertia.free_symbols
        return tuple(sorted(out, key=lambda s: s.name))

    @property
    def masses(self) -> tuple[sp.Symbol, ...]:
        """The symbols that stand for link masses (the simplifier collects on them)."""
        return tuple(lk.mass for lk in self.links if lk.mass is not None and lk.mass.is_Symbol)

    def to_robot(
        self, values: Mapping[Any, Any] | None = None, *, name: str | None = None
    ) -> Robot:
        """The numeric :class:`armkit.Robot` of this model, to simulate or draw: every
        symbol given a number.

        Args:
            values: ``{symbol or name: number}`` for the model's parameters, matched by
                name (a plain ``sympy.Symbol("lc1")`` or ``"lc1"`` is the model's
                ``lc1``); the model's own ``values`` (``parameters="symbolic"``) fill in
                the rest.
            name: the robot's name (default the model's).

        A model made from a Robot keeps that robot's joint limits, friction and torque
        and speed limits; a table's gets none. Raises InputError naming any parameter
        left without a number, and any name that is not one of the model's parameters.
        """
        given = _by_name(values or {}, self.parameters, f"{brief(self.name, 40)}.to_robot")
        numbers = {**self.values, **given}
        where = f"{brief(self.name, 40)}.to_robot"
        missing = sorted(s.name for s in self.parameters if s not in numbers)
        if missing:
            raise InputError(
                f"{where}: give a number for {', '.join(missing)} "
                "(values={name: number}); every parameter needs one"
            )
        subs = {s: sp.Float(v) for s, v in numbers.items()}

        def num(e: Any, what: str) -> Any:
            if isinstance(e, sp.MatrixBase):
                return np.array([[num(x, what) for x in r] for r in e.tolist()]).reshape(e.shape)
            x = sp.sympify(e).xreplace(subs)
            try:
                return float(x)
            except TypeError:
                raise InputError(f"{where}: {what} = {x} is not a number") from None

        src = self.source.links if self.source is not None else None
        rows = []
        for i, lk in enumerate(self.links):
            arm = num(lk.armature, f"link {i + 1} armature")
            row: dict[str, Any] = {"joint": lk.joint, "name": lk.name, "armature": arm}
            if self.convention == "general":
                row["placement"] = num(lk.placement, f"link {i + 1} placement")
                row["axis"] = num(lk.axis, f"link {i + 1} axis").ravel()
            else:
                for f in ("a", "alpha", "d", "theta"):
                    row[f] = num(getattr(lk, f), f"link {i + 1} {f}")
            if lk.mass is not None:
                row["mass"] = num(lk.mass, f"link {i + 1} mass")
                row["com"] = num(lk.com, f"link {i + 1} com").ravel()
                row["inertia"] = num(lk.inertia, f"link {i + 1} inertia")
            if src is not None and len(src) == self.n:
                for f in ("qlim", "viscous", "coulomb", "qd_max", "tau_max"):
                    row[f] = getattr(src[i], f)
            rows.append(row)
        return Robot.from_dh(
            rows,
            convention=self.convention,  # type: ignore[arg-type]
            name=self.name if name is None else name,
            base=num(self.base, "base"),
            tool=num(self.tool, "tool"),
            gravity=num(self.gravity, "gravity").ravel() if self.gravity_given else None,
            description=self.source.description if self.source is not None else "",
            sources=self.source.sources if self.source is not None else (),
        )

    def __repr__(self) -> str:
        conv = {
            "standard": "standard DH (Spong, the notes: joint i about z_{i-1})",
            "modified": "modified DH (Craig: joint i about z_i)",
            "general": "general chain (joint placements and axes)",
        }[self.convention]
        lines = [f"SymbolicRobot {self.name!r}: {self.n} joints ({self.structure}), {conv}"]
        for i, lk in enumerate(self.links, 1):
            var = f"q{i}"
            if self.convention == "general":
                geo = f"placement p = {list(lk.placement[:3, 3])}, axis {list(lk.axis)}"
            else:
                th = lk.theta + sp.Symbol(var) if lk.is_revolute else lk.theta
                d = lk.d + sp.Symbol(var) if not lk.is_revolute else lk.d
                head = (
                    ("a_{i-1}", "alpha_{i-1}") if self.convention == "modified" else ("a", "alpha")
                )
                geo = f"theta = {th}, d = {d}, {head[0]} = {lk.a}, {head[1]} = {lk.alpha}"
            inert = "" if lk.mass is None else f"; m = {lk.mass}, com = {list(lk.com)}"
            lines.append(f"  {i} {lk.name} ({lk.joint}): {geo}{inert}")
        lines.append(f"gravity: [{', '.join(sp.sstr(x, full_prec=False) for x in self.gravity)}]")
        if self.values:
            lines.append("parameters: " + ", ".join(f"{k} = {v:g}" for k, v in self.values.items()))
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        import html

        return "<pre>" + html.escape(repr(self)) + "</pre>"


def joint_symbols(robot: Robot | SymbolicRobot | int) -> JointSymbols:
    """``(q, qd, qdd)``: the real symbols ``q1..qn``, ``qd1..qdn``, ``qdd1..qddn`` of a robot
    (or of ``n`` joints)."""
    if isinstance(robot, (Robot, SymbolicRobot)):
        return _joint_symbols(robot.n)
    if isinstance(robot, (int, np.integer)) and not isinstance(robot, bool) and robot >= 1:
        return _joint_symbols(int(robot))
    raise InputError(f"joint_symbols needs a robot or a number of joints >= 1; got {brief(robot)}")


# -------------------------------------------------------------------------- from Robot
_PARAMETERS = ("numeric", "symbolic")


def symbolic_robot(robot: Robot | SymbolicRobot, parameters: str | None = None) -> SymbolicRobot:
    """The symbolic model of ``robot``.

    Args:
        robot: an :class:`armkit.Robot` (or a SymbolicRobot, returned as it is).
        parameters: ``"numeric"`` (default): the robot's numbers, exact where simple;
            ``"symbolic"``: named symbols for every nonzero DH entry and inertial parameter
            and the gravity (see the module docstring), their numbers in ``.values``.
    """
    if isinstance(robot, SymbolicRobot):
        if parameters not in (None, "numeric"):
            raise InputError(
                f"parameters={brief(parameters)} applies to an armkit.Robot; robot "
                f"{brief(robot.name, 40)} "
                "is already a SymbolicRobot (its entries are what they are)"
            )
        return robot
    if not isinstance(robot, Robot):
        raise InputError(
            f"expected an armkit.Robot or an armkit.symbolic.SymbolicRobot; got "
            f"{type(robot).__name__}"
        )
    parameters = "numeric" if parameters is None else parameters
    if parameters not in _PARAMETERS:
        raise InputError(f"parameters must be 'numeric' or 'symbolic'; got {brief(parameters)}")
    key = ("symbolic_robot", id(robot), parameters)
    cached = _CACHE.get(key)
    if cached is not None and cached.source is robot:
        return cached
    srobot = _from_robot(robot, parameters == "symbolic")
    if len(_CACHE) >= 16:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = srobot
    return srobot


_CACHE: dict[tuple, SymbolicRobot] = {}


def _from_robot(robot: Robot, symbolic: bool) -> SymbolicRobot:
    values: dict[sp.Symbol, float] = {}

    def param(x: float, name: str, positive: bool = False) -> sp.Expr:
        if not symbolic or x == 0.0:
            return exact(x)
        s = sp.Symbol(name, positive=True) if positive else sp.Symbol(name, real=True)
        values[s] = float(x)
        return s

    planar = robot.convention != "general" and all(lk.alpha == 0.0 for lk in robot.links)
    links = []
    for i, lk in enumerate(robot.links, 1):
        row: dict[str, Any] = {"joint": lk.joint, "name": lk.name}
        if robot.convention == "general":
            row["placement"] = exact_matrix(lk.placement, ulps=4)
            row["axis"] = exact_matrix(lk.axis, ulps=4)
        else:
            j = i - 1 if robot.convention == "modified" else i
            row["a"] = param(lk.a, f"a{j}")
            row["alpha"] = param(lk.alpha, f"alpha{j}")
            row["d"] = param(lk.d, f"d{i}")
            row["theta"] = param(lk.theta, f"theta{i}")
        if lk.mass is not None:
            row["mass"] = param(lk.mass, f"m{i}", positive=True)
            row["com"] = _com(lk, i, robot.convention, row, param, symbolic)
            I = lk.inertia
            names = [["xx", "xy", "xz"], ["xy", "yy", "yz"], ["xz", "yz", "zz"]]
            diagonal = not (I[0, 1] or I[0, 2] or I[1, 2])
            entries = {}
            for r in range(3):
                for c in range(r, 3):
                    textbook = planar and diagonal and r == c == 2  # the moment about z
                    name = f"I{i}" if textbook else f"I{i}{names[r][c]}"
                    entries[(r, c)] = param(I[r, c], name, positive=r == c)
            row["inertia"] = sp.ImmutableMatrix(
                [[entries[min(r, c), max(r, c)] for c in range(3)] for r in range(3)]
            )
        row["armature"] = param(lk.armature, f"Ia{i}", positive=True)
        links.append(SymbolicLink(**row))
    g = robot.gravity
    nonzero = [k for k in range(3) if g[k] != 0.0]
    if symbolic and len(nonzero) == 1:
        k = nonzero[0]
        gs = sp.Symbol("g", positive=True)
        values[gs] = abs(float(g[k]))
        grav = [sp.S.Zero] * 3
        grav[k] = gs if g[k] > 0 else -gs
        gravity = sp.ImmutableMatrix(grav)
    else:
        gravity = sp.ImmutableMatrix([param(g[k], f"g{'xyz'[k]}") for k in range(3)])
    return SymbolicRobot(
        name=robot.name,
        convention=robot.convention,
        links=tuple(links),
        base=exact_matrix(robot.base, ulps=4),
        tool=exact_matrix(robot.tool, ulps=4),
        gravity=gravity,
        values=values,
        source=robot,
        gravity_given=robot.gravity_given,
    )


def _com(lk: Any, i: int, convention: str, row: dict, param: Any, symbolic: bool) -> Matrix:
    """The centre of mass of link i: ``lc{i}`` (the textbook's distance from joint i) when
    it lies on the link's x axis of a DH link, else ``c{i}x, c{i}y, c{i}z``."""
    cx, cy, cz = (float(c) for c in lk.com)
    along = cy == 0.0 and cz == 0.0 and convention != "general"
    if convention == "standard":  # frame {i} sits at the far end: joint i is a_i behind
        along = along and lk.a != 0.0
        if symbolic and along and lk.a + cx != 0.0:
            return sp.ImmutableMatrix([param(lk.a + cx, f"lc{i}", True) - row["a"], 0, 0])
    elif symbolic and along and cx != 0.0:  # modified DH: frame {i} sits on joint i
        return sp.ImmutableMatrix([param(cx, f"lc{i}", True), 0, 0])
    return sp.ImmutableMatrix([param(c, f"c{i}{ax}") for c, ax in zip(lk.com, "xyz", strict=True)])


def _by_name(values: Mapping[Any, Any], symbols: Any, where: str) -> dict[sp.Symbol, float]:
    """``values`` keyed by symbols or names -> ``{symbol of symbols: float}``, matched by
    name; an InputError for a name that is none of them or a value that is not a number."""
    if not isinstance(values, Mapping):
        raise InputError(f"{where}: values must be a mapping {{name: number}}; got {brief(values)}")
    known = {s.name: s for s in symbols}
    out = {}
    for key, v in values.items():
        name = key.name if isinstance(key, sp.Symbol) else key
        if not isinstance(name, str) or name not in known:
            listed = ", ".join(sorted(known)) or "none"
            raise InputError(
                f"{where}: {brief(name)} is not a parameter of the model; they are: {listed}"
            )
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise InputError(
                f"{where}: the value of {name} must be a number; got {brief(v)}"
            ) from None
        if not np.isfinite(x):
            raise InputError(f"{where}: the value of {name} must be finite; got {brief(v)}")
        out[known[name]] = x
    return out


def parameter_values(robot: Robot | SymbolicRobot) -> dict[sp.Symbol, float]:
    """``{symbol: number}`` for the parameter symbols of ``parameters="symbolic"`` (the
    robot's own numbers), e.g. ``{a1: 1.0, m1: 1.0, g: 9.81, ...}``."""
    if isinstance(robot, SymbolicRobot):
        return dict(robot.values)
    return dict(symbolic_robot(robot, "symbolic").values)


# ----------------------------------------------------------------------- from a table
_ROW_FIELDS = ("joint", "a", "alpha", "d", "theta", "name", "mass", "com", "inertia", "armature")
_COLUMNS = {"standard": ("theta", "d", "a", "alpha"), "modified": ("a", "alpha", "d", "theta")}


def robot_from_dh(
    rows: Sequence[Mapping[str, Any] | Sequence[Any]],
    *,
    joints: str | Sequence[str] | None = None,
    convention: str = "standard",
    name: str = "robot",
    base: Any = None,
    tool: Any = None,
    gravity: Any = None,
) -> SymbolicRobot:
    """A symbolic robot from a DH table whose entries are sympy expressions.

    Args:
        rows: one per link, each a mapping of :class:`armkit.Link` fields (``a``,
            ``alpha``, ``d``, ``theta``, ``joint``, ``name``, ``mass``, ``com``, ``inertia``,
            ``armature``) or a 4-tuple in the table's column order: ``(theta, d, a, alpha)``
            for standard DH (Spong), ``(a_{i-1}, alpha_{i-1}, d, theta)`` for modified.
            Entries are numbers, sympy expressions or formulas as text (``"l1"``,
            ``"pi/2"``). The joint variable's entry is an offset, as in
            :class:`armkit.Robot`: write 0 (or the offset), not ``q_i``.
            ``inertia``: 3 principal moments, 6 entries ``(xx, yy, zz, xy, xz, yz)`` or a
            symmetric 3x3 matrix, about the centre of mass in frame {i} axes; ``com``: 3
            entries in frame {i}.
        joints: ``"RPR"`` or a list of ``"revolute"``/``"prismatic"`` (default: each row's
            ``joint``, else revolute).
        convention: ``"standard"`` (default) or ``"modified"``.
        base, tool: 4x4 transforms (default identity); gravity: 3 entries (default
            ``[0, 0, -9.81]``).

    Raises:
        InputError: an entry is not an expression, uses a joint symbol's name
            (``q1``, ``qd2``...), or a row has the wrong length or unknown fields.
    """
    if convention not in _COLUMNS:
        raise InputError(
            f"robot_from_dh: convention must be 'standard' or 'modified'; got {brief(convention)}"
        )
    rows = list(rows)
    if not rows:
        raise InputError("robot_from_dh: a robot needs at least one row")
    n = len(rows)
    kinds: list[str | None] = [None] * n
    if joints is not None:
        letters = {
            "R": "revolute",
            "P": "prismatic",
            "revolute": "revolute",
            "prismatic": "prismatic",
        }
        seq = list(joints)
        if len(seq) != n:
            raise InputError(f"robot_from_dh: {len(seq)} joint types for {n} rows")
        for i, j in enumerate(seq):
            if j not in letters:
                raise InputError(
                    f"robot_from_dh: joint {i + 1} must be 'R', 'P', 'revolute' or "
                    f"'prismatic'; got {brief(j)}"
                )
            kinds[i] = letters[j]
    links = []
    for i, row in enumerate(rows, 1):
        where = f"robot {brief(name)}, row {i}"
        if isinstance(row, Mapping):
            unknown = sorted(set(row) - set(_ROW_FIELDS))
            if unknown:
                raise InputError(
                    f"{where}: unknown field(s) {unknown}; expected some of {list(_ROW_FIELDS)}"
                )
            fields = dict(row)
        elif isinstance(row, Sequence) and not isinstance(row, str):
            if len(row) != 4:
                cols = ", ".join(_COLUMNS[convention])
                raise InputError(
                    f"{where}: a row as a tuple has 4 entries ({cols}); got {len(row)}"
                )
            fields = dict(zip(_COLUMNS[convention], row, strict=True))
        else:
            raise InputError(
                f"{where}: expected a mapping of fields or a 4-tuple; got {brief(row)}"
            )
        joint = fields.pop("joint", None)
        if kinds[i - 1] is not None:
            if joint is not None and joint != kinds[i - 1]:
                raise InputError(f"{where}: joint {brief(joint)} disagrees with joints[{i - 1}]")
            joint = kinds[i - 1]
        joint = joint or "revolute"
        if joint not in ("revolute", "prismatic"):
            raise InputError(
                f"{where}: joint must be 'revolute' or 'prismatic'; got {brief(joint)}"
            )
        links.append(_symbolic_link(fields, joint, i, where))
    srobot = SymbolicRobot(
        name=name,
        convention=convention,
        links=tuple(links),
        base=_transform(base, f"robot {brief(name)}: base"),
        tool=_transform(tool, f"robot {brief(name)}: tool"),
        gravity=_vector(
            [0, 0, -9.81] if gravity is None else gravity, 3, f"robot {brief(name)}: gravity"
        ),
        gravity_given=gravity is not None,
    )
    return srobot


def _checked(x: Any, where: str) -> sp.Expr:
    e = to_expr(x, where)
    clash = joint_name_clash(e)
    if clash:
        raise InputError(
            f"{where}: {', '.join(clash)} is the name of an armkit joint symbol (q_i, qd_i, "
            "qdd_i); the joint variable is added by armkit (theta_i = q_i + theta, d_i = q_i + "
            "d), so write its offset (usually 0) and name other quantities differently"
        )
    return e


def _vector(x: Any, size: int, where: str) -> Matrix:
    if isinstance(x, (str, sp.Basic)) and not isinstance(x, sp.MatrixBase):
        raise InputError(f"{where}: expected {size} entries; got {brief(x)}")
    try:
        items = list(np.asarray(x, dtype=object).reshape(-1))
    except (TypeError, ValueError):
        raise InputError(f"{where}: expected {size} entries; got {brief(x)}") from None
    if len(items) != size:
        raise InputError(f"{where}: expected {size} entries; got {len(items)}")
    return sp.ImmutableMatrix([_checked(v, f"{where}[{k}]") for k, v in enumerate(items)])


def _transform(x: Any, where: str) -> Matrix:
    if x is None:
        return sp.ImmutableMatrix.eye(4)
    if isinstance(x, sp.MatrixBase):
        rows = x.tolist()
    else:
        try:
            arr = np.asarray(x, dtype=object)
        except (TypeError, ValueError):
            raise InputError(f"{where}: expected a 4x4 transform") from None
        if arr.shape != (4, 4):
            raise InputError(f"{where}: expected a 4x4 transform; got shape {arr.shape}")
        rows = arr.tolist()
    if len(rows) != 4 or any(len(r) != 4 for r in rows):
        raise InputError(f"{where}: expected a 4x4 transform")
    M = sp.ImmutableMatrix(
        [
            [_checked(v, f"{where}[{r}, {c}]") for c, v in enumerate(row)]
            for r, row in enumerate(rows)
        ]
    )
    if list(M[3, :]) != [0, 0, 0, 1]:
        raise InputError(f"{where}: the last row must be [0, 0, 0, 1]; got {list(M[3, :])}")
    return M


def _symbolic_link(fields: dict, joint: str, i: int, where: str) -> SymbolicLink:
    row: dict[str, Any] = {"joint": joint, "name": str(fields.pop("name", f"link{i}"))}
    for f in ("a", "alpha", "d", "theta"):
        row[f] = _checked(fields.pop(f, 0), f"{where}, {f}")
    mass = fields.pop("mass", None)
    com = fields.pop("com", None)
    inertia = fields.pop("inertia", None)
    armature = fields.pop("armature", 0)
    row["armature"] = _checked(armature, f"{where}, armature")
    if mass is None:
        if com is not None or inertia is not None:
            raise ModelError(f"{where}: com or inertia given without a mass")
    else:
        m = _checked(mass, f"{where}, mass")
        if m.is_number and not (m >= 0):
            raise ModelError(f"{where}: mass must be >= 0; got {m}")
        if m.is_negative:
            raise ModelError(f"{where}: mass must be >= 0; got {m} (a negative expression)")
        row["mass"] = m
        row["com"] = _vector([0, 0, 0] if com is None else com, 3, f"{where}, com")
        row["inertia"] = _inertia([0, 0, 0] if inertia is None else inertia, f"{where}, inertia")
    for f in ("armature",):
        v = row[f]
        if v.is_number and not (v >= 0):
            raise ModelError(f"{where}: {f} must be >= 0; got {v}")
    return SymbolicLink(**row)


def _inertia(x: Any, where: str) -> Matrix:
    if isinstance(x, sp.MatrixBase):
        x = x.tolist()
    try:
        arr = np.asarray(x, dtype=object)
    except (TypeError, ValueError):
        raise InputError(f"{where}: expected 3, 6 or 3x3 entries") from None
    if arr.shape == (3,):
        vals = [_checked(v, f"{where}[{k}]") for k, v in enumerate(arr)]
        return sp.ImmutableMatrix.diag(*vals)
    if arr.shape == (6,):
        xx, yy, zz, xy, xz, yz = [_checked(v, f"{where}[{k}]") for k, v in enumerate(arr)]
        return sp.ImmutableMatrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    if arr.shape == (3, 3):
        M = sp.ImmutableMatrix(
            [[_checked(arr[r, c], f"{where}[{r}, {c}]") for c in range(3)] for r in range(3)]
        )
        for r in range(3):
            for c in range(r + 1, 3):
                if sp.expand(M[r, c] - M[c, r]) != 0:
                    raise ModelError(
                        f"{where}: the inertia tensor must be symmetric; [{r}, {c}] = {M[r, c]} "
                        f"but [{c}, {r}] = {M[c, r]}"
                    )
        return M
    raise InputError(
        f"{where}: expected 3 principal moments, 6 entries (xx, yy, zz, xy, xz, yz) or a "
        f"3x3 matrix; got shape {arr.shape}"
    )


def link_number(robot: SymbolicRobot, link: Any) -> int:
    """A link given by number (0..n, 0 the base frame) or name -> its number."""
    if isinstance(link, str):
        if link in robot.link_names:
            return robot.link_names.index(link) + 1
        raise InputError(
            f"robot {brief(robot.name, 40)} has no link named {brief(link)}; links: "
            f"{brief(list(robot.link_names), 200)}"
        )
    if isinstance(link, (bool, np.bool_)) or not isinstance(link, (int, np.integer)):
        raise InputError(f"link must be a link number 1..{robot.n} or a name; got {brief(link)}")
    if not 0 <= int(link) <= robot.n:
        raise InputError(
            f"link must be between 1 and {robot.n} for robot {brief(robot.name, 40)} "
            "(0 is the base); "
            f"got {link}"
        )
    return int(link)
