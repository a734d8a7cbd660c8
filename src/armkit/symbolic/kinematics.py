"""Forward kinematics and Jacobians as formulas (notes §1-§3).

- :func:`fk`, :func:`fk_all`: ``T_world_ee = base A_1(q1) ... A_n(qn) tool`` and the frames.
- :func:`jacobian`: the geometric Jacobian built column by column as in §3: for a revolute
  joint i, ``[z_{i-1} x (p - o_{i-1}); z_{i-1}]``, for a prismatic one ``[z_{i-1}; 0]``
  (``z``, ``o`` of the joint's own frame in modified DH and general chains).
- :func:`jacobian_of`: §1's simple case, ``df/dq`` by differentiation.
- :func:`jacobian_det` and :func:`where_zero`: "where is det J = 0".

Every function takes an :class:`armkit.Robot` (with ``parameters="numeric"`` or
``"symbolic"``) or a :class:`SymbolicRobot` and returns sympy matrices in the joint symbols
``q1..qn``, simplified as :func:`armkit.symbolic.simplify` does when ``simplify`` says so.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from ..errors import InputError, brief
from ..model import Robot
from ._numbers import to_expr, to_symbols
from ._tape import Tape
from .model import SymbolicRobot, link_number, symbolic_robot
from .trig import simplify_matrix

__all__ = [
    "Determinant",
    "Zeros",
    "fk",
    "fk_all",
    "jacobian",
    "jacobian_det",
    "jacobian_of",
    "where_zero",
]

Frame = str
_ROWS = ("x", "y", "z", "wx", "wy", "wz")


@dataclass
class Chain:
    """The kinematic chain written on a tape: world frames, joint axes and origins.

    ``T[i]`` is ``T_world_i`` (4x4 lists of tape expressions, ``T[0] = base``); ``z[j]``,
    ``o[j]`` are the axis and a point of joint j+1 in world coordinates (for standard DH,
    frame {j}'s z and origin, as in the notes)."""

    robot: SymbolicRobot
    tape: Tape
    T: list[list[list[sp.Expr]]]
    z: list[list[sp.Expr]]
    o: list[list[sp.Expr]]


def _matmul(tape: Tape, A: list, B: list) -> list:
    """``A @ B`` for 4x4 transforms (last rows ``[0, 0, 0, 1]``), each entry one line."""
    out = [[sp.S.Zero] * 4 for _ in range(3)]
    for r in range(3):
        for c in range(4):
            acc = sum((A[r][k] * B[k][c] for k in range(3)), sp.S.Zero)
            if c == 3:
                acc += A[r][3]
            out[r][c] = tape.let(acc)
    return [*out, [sp.S.Zero, sp.S.Zero, sp.S.Zero, sp.S.One]]


def _rows(M: sp.MatrixBase) -> list[list[sp.Expr]]:
    return [list(M.row(r)) for r in range(M.rows)]


def _rot_z(tape: Tape, angle: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    return tape.let(sp.cos(angle)), tape.let(sp.sin(angle))


def chain(robot: SymbolicRobot) -> Chain:
    """The robot's chain on a tape (built once per symbolic robot)."""
    got = robot._cache.get("chain")
    if got is not None:
        return got
    tape = Tape()
    q = robot.q
    T = _rows(robot.base)
    frames, zs, os = [T], [], []
    for i, lk in enumerate(robot.links):
        if robot.convention == "general":
            F = _matmul(tape, T, _rows(lk.placement))
            ax = list(lk.axis)
            z = [tape.let(sum((F[r][k] * ax[k] for k in range(3)), sp.S.Zero)) for r in range(3)]
            o = [F[r][3] for r in range(3)]
            M = _axis_motion(tape, lk, ax, q[i])
            T = _matmul(tape, F, M)
        else:
            theta = lk.theta + q[i] if lk.is_revolute else lk.theta
            d = lk.d + q[i] if not lk.is_revolute else lk.d
            ct, st = _rot_z(tape, theta)
            ca, sa = sp.cos(lk.alpha), sp.sin(lk.alpha)
            a = lk.a
            zero, one = sp.S.Zero, sp.S.One
            if robot.convention == "standard":
                # A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha); joint i about z_{i-1}
                z = [T[r][2] for r in range(3)]
                o = [T[r][3] for r in range(3)]
                A = [
                    [ct, -st * ca, st * sa, a * ct],
                    [st, ct * ca, -ct * sa, a * st],
                    [zero, sa, ca, d],
                    [zero, zero, zero, one],
                ]
                T = _matmul(tape, T, A)
            else:
                # A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta) Tz(d); joint i about z_i
                F = _matmul(
                    tape,
                    T,
                    [
                        [one, zero, zero, a],
                        [zero, ca, -sa, zero],
                        [zero, sa, ca, zero],
                        [zero, zero, zero, one],
                    ],
                )
                z = [F[r][2] for r in range(3)]
                o = [F[r][3] for r in range(3)]
                T = _matmul(
                    tape,
                    F,
                    [
                        [ct, -st, zero, zero],
                        [st, ct, zero, zero],
                        [zero, zero, one, d],
                        [zero, zero, zero, one],
                    ],
                )
        frames.append(T)
        zs.append(z)
        os.append(o)
    result = Chain(robot, tape, frames, zs, os)
    robot._cache["chain"] = result
    return result


def _axis_motion(tape: Tape, lk: Any, ax: list, qi: sp.Symbol) -> list:
    """A general joint's motion: ``Rot(axis, q)`` (Rodrigues) or ``Trans(axis q)``."""
    zero, one = sp.S.Zero, sp.S.One
    if not lk.is_revolute:
        return [
            [one, zero, zero, ax[0] * qi],
            [zero, one, zero, ax[1] * qi],
            [zero, zero, one, ax[2] * qi],
            [zero, zero, zero, one],
        ]
    c, s = _rot_z(tape, qi)
    K = sp.Matrix([[0, -ax[2], ax[1]], [ax[2], 0, -ax[0]], [-ax[1], ax[0], 0]])
    K2 = K * K
    R = [
        [tape.let(sp.KroneckerDelta(r, k) + s * K[r, k] + (1 - c) * K2[r, k]) for k in range(3)]
        for r in range(3)
    ]
    return [[*R[0], zero], [*R[1], zero], [*R[2], zero], [zero, zero, zero, one]]


# ------------------------------------------------------------------------------ API
def _robot(robot: Any, parameters: str | None) -> SymbolicRobot:
    return symbolic_robot(robot, parameters)


# "auto" simplifies kinematics up to 6 joints (a 7-joint arm's entries are long in any
# form), dynamics up to 3 (a general 4-joint arm's Christoffel symbols and C take tens of
# seconds, a 6-joint arm's more)
AUTO_KINEMATICS_JOINTS = 6
AUTO_DYNAMICS_JOINTS = 3


def finish(
    tape: Tape,
    M: list[list[sp.Expr]],
    robot: SymbolicRobot,
    simplify: Any,
    what: str,
    dynamics: bool = False,
) -> sp.ImmutableMatrix:
    """Tape expressions -> a matrix in the joint symbols, simplified as asked."""
    full = sp.ImmutableMatrix([[tape.full(e) for e in row] for row in M])
    most = AUTO_DYNAMICS_JOINTS if dynamics else AUTO_KINEMATICS_JOINTS
    if simplify == "auto" and robot.n > most:
        simplify = False
    if simplify is False:
        return full
    return simplify_matrix(
        full, simplify, collect=robot.masses, what=what, groups=angle_groups(robot)
    )


def angle_groups(robot: SymbolicRobot) -> list[tuple[sp.Symbol, ...]]:
    """The revolute joints whose axes stay parallel (consecutive, with only prismatic
    joints between): their angles add, as ``q2 + q3`` of the PUMA or all of a planar arm's.
    Found at ``q = 0`` (a revolute joint does not turn its own axis, so parallel there means
    parallel everywhere)."""
    got = robot._cache.get("angle_groups")
    if got is not None:
        return got
    ch = chain(robot)
    zero = {q: 0 for q in robot.q}
    groups: list[list[sp.Symbol]] = []
    last = None
    for j, lk in enumerate(robot.links):
        if not lk.is_revolute:
            continue
        z = [ch.tape.full(x).xreplace(zero) for x in ch.z[j]]
        if last is not None and _parallel(last, z):
            groups[-1].append(robot.q[j])
        else:
            groups.append([robot.q[j]])
        last = z
    out = [tuple(g) for g in groups if len(g) > 1]
    robot._cache["angle_groups"] = out
    return out


def _parallel(a: list[sp.Expr], b: list[sp.Expr]) -> bool:
    cross = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    for c in cross:
        c = sp.expand(c)
        if c == 0:
            continue
        if c.free_symbols:
            return False
        if abs(float(c)) > 1e-12:
            return False
    return True


def fk(
    robot: Robot | SymbolicRobot, *, parameters: str | None = None, simplify: Any = "auto"
) -> sp.ImmutableMatrix:
    """``T_world_ee = base A_1(q1) ... A_n(qn) tool`` (4x4), in the joint symbols.

    ``simplify``: ``"auto"`` (default: each entry that is small enough, see
    :func:`armkit.symbolic.simplify`), ``True`` (every entry, within the time budget) or
    ``False`` (as derived, repeated parts shared)."""
    srobot = _robot(robot, parameters)
    ch = chain(srobot)
    T = _matmul(ch.tape, ch.T[-1], _rows(srobot.tool))
    return finish(ch.tape, T, srobot, simplify, "fk")


def fk_all(
    robot: Robot | SymbolicRobot, *, parameters: str | None = None, simplify: Any = "auto"
) -> list[sp.ImmutableMatrix]:
    """``[T_world_0, ..., T_world_n]``: the world poses of frames {0} ... {n} (no tool)."""
    srobot = _robot(robot, parameters)
    ch = chain(srobot)
    return [finish(ch.tape, T, srobot, simplify, "fk_all") for T in ch.T]


def _cross(tape: Tape, a: list, b: list) -> list:
    return [
        tape.let(a[1] * b[2] - a[2] * b[1]),
        tape.let(a[2] * b[0] - a[0] * b[2]),
        tape.let(a[0] * b[1] - a[1] * b[0]),
    ]


def jacobian_columns(ch: Chain, k: int, p: list) -> list[list[sp.Expr]]:
    """The 6 x n geometric Jacobian (tape expressions) of the world point ``p`` fixed to
    link k: column j the velocity when joint j alone moves at unit speed (§3)."""
    robot = ch.robot
    zero = sp.S.Zero
    cols = []
    for j in range(robot.n):
        if j >= k:
            cols.append([zero] * 6)
        elif robot.links[j].is_revolute:
            z, o = ch.z[j], ch.o[j]
            r = [ch.tape.let(p[a] - o[a]) for a in range(3)]
            cols.append([*_cross(ch.tape, z, r), *z])
        else:
            cols.append([*ch.z[j], zero, zero, zero])
    return [[cols[j][r] for j in range(robot.n)] for r in range(6)]


def _point(robot: SymbolicRobot, point: Any) -> list[sp.Expr]:
    if point is None:
        return [sp.S.Zero] * 3
    if isinstance(point, (str, sp.Basic)) and not isinstance(point, sp.MatrixBase):
        raise InputError(f"point must have 3 entries; got {brief(point)}")
    items = list(point)
    if len(items) != 3:
        raise InputError(f"point must have 3 entries; got {len(items)}")
    return [to_expr(v, f"point[{a}]") for a, v in enumerate(items)]


def jacobian(
    robot: Robot | SymbolicRobot,
    link: int | str | None = None,
    point: Any = None,
    frame: Frame = "world",
    *,
    parameters: str | None = None,
    simplify: Any = "auto",
) -> sp.ImmutableMatrix:
    """The geometric Jacobian ``[J_v; J_omega]`` (6 x n), built column by column (§3).

    Args:
        link, point: as :func:`armkit.jacobian`: the end effector (``link=None``, ``point``
            in the end-effector frame) or a point of link k (``point`` in frame {k}); the
            point's entries may be expressions.
        frame: ``"world"``, ``"ee"`` or ``"local"`` (the axes of the link the point is on).
        parameters, simplify: as :func:`fk`.
    """
    srobot = _robot(robot, parameters)
    if frame not in ("world", "ee", "local"):
        raise InputError(
            f"frame must be one of ['ee', 'local', 'world'] (the axes J is expressed in); "
            f"got {brief(frame)}"
        )
    ch = chain(srobot)
    tape = ch.tape
    p_local = _point(srobot, point)
    if link is None:
        k = srobot.n
        X = _matmul(tape, ch.T[-1], _rows(srobot.tool))
    else:
        k = link_number(srobot, link)
        X = ch.T[k]
    p = [
        tape.let(X[r][3] + sum((X[r][c] * p_local[c] for c in range(3)), sp.S.Zero))
        for r in range(3)
    ]
    J = jacobian_columns(ch, k, p)
    if frame != "world":
        R = X if (frame == "local" or link is None) else _matmul(tape, ch.T[-1], _rows(srobot.tool))
        J = [
            [
                tape.let(sum((R[c][r] * J[blk + c][j] for c in range(3)), sp.S.Zero))
                for j in range(srobot.n)
            ]
            for blk in (0, 3)
            for r in range(3)
        ]
    return finish(tape, J, srobot, simplify, "jacobian")


def jacobian_of(f: Any, q: Any) -> sp.ImmutableMatrix:
    """``df/dq`` (m x n) for expressions ``f`` (§1, "the simple case"): entry ``[j, i]`` is
    ``df_j/dq_i``, so column i is the task velocity when ``q_i`` alone moves at unit speed.

    ``f``: an expression, a list of them or a matrix (text is read by the restricted
    parser); ``q``: the symbols (a list, or text names)."""
    qs = to_symbols(q, "jacobian_of: vars")
    if isinstance(f, sp.MatrixBase):
        items = list(f)
    elif isinstance(f, (list, tuple)):
        items = list(f)
    else:
        items = [f]
    if not items:
        raise InputError("jacobian_of: f has no entries")
    exprs = [to_expr(v, f"jacobian_of: f[{j}]") for j, v in enumerate(items)]
    names = {s.name: s for s in qs}
    # the user's symbols, matched by name (a plain Symbol('x') and a real one are the same x)
    exprs = [
        e.xreplace({s: names[s.name] for s in e.free_symbols if s.name in names}) for e in exprs
    ]
    return sp.ImmutableMatrix([[e.diff(v) for v in qs] for e in exprs])


def _row_indices(rows: Any, where: str) -> list[int]:
    if isinstance(rows, str):
        rows = [r.strip() for r in rows.split(",") if r.strip()]
    elif not isinstance(rows, (list, tuple)):
        raise InputError(f"{where}: rows are names among {', '.join(_ROWS)}; got {brief(rows)}")
    out = []
    for r in rows:
        if r not in _ROWS:
            raise InputError(f"{where}: rows are named {', '.join(_ROWS)}; got {brief(r)}")
        out.append(_ROWS.index(r))
    if len(set(out)) != len(out):
        raise InputError(f"{where}: each row may be named once; got {brief(rows)}")
    return out


#: The usual names of blocks of ``J = [J_v; J_w]``.
_BLOCKS = {(0, 1, 2): "J_v", (3, 4, 5): "J_w", (0, 1, 2, 3, 4, 5): "J"}


def _names(items: Any) -> str:
    items = [str(x) for x in items]
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


@dataclass(frozen=True, eq=False)
class Determinant:
    """``det`` of a square block of the Jacobian, and which block it is.

    It stands for its value wherever sympy takes an expression (``sp.expand(det - x)``,
    ``det.subs(q3, 0)``, ``det == 0``, :func:`where_zero`, :func:`armkit.symbolic.latex`);
    ``str(det)`` names the rows (``det J_v = ...``), :meth:`explain` says why a determinant
    is 0 for every q.

    Attributes:
        value: the determinant, simplified and factored.
        rows: the rows of ``J = [J_v; J_w]`` it is taken on, by name (``x y z wx wy wz``).
        block: ``"J_v"``, ``"J_w"``, ``"J"`` or ``"J[x, y, wz]"``.
        chosen: True when armkit chose the rows (``rows=None``; see
            :func:`jacobian_det`), False when they were given.
        zero_rows: rows of the block that are 0 at every q (the arm never moves along
            them).
        zero_columns: joints (1..n) that move none of the block's rows.
        nonzero_rows: the rows of the whole J that are not 0 at every q.
    """

    value: sp.Expr
    rows: tuple[str, ...]
    block: str
    chosen: bool
    zero_rows: tuple[str, ...]
    zero_columns: tuple[int, ...]
    nonzero_rows: tuple[str, ...]

    @property
    def identically_zero(self) -> bool:
        """0 for every q: the block is singular at every configuration."""
        return self.value == 0

    def why_zero(self) -> str:
        """Why it is 0 for every q ("" when it is not)."""
        if not self.identically_zero:
            return ""
        if self.zero_rows:
            many = len(self.zero_rows) > 1
            return (
                f"row{'s' if many else ''} {_names(self.zero_rows)} of J "
                f"{'are' if many else 'is'} 0 at every q (the arm never moves along "
                f"{_names(self.zero_rows)})"
            )
        if self.zero_columns:
            many = len(self.zero_columns) > 1
            return (
                f"joint{'s' if many else ''} {_names(self.zero_columns)} "
                f"move{'' if many else 's'} none of these rows"
            )
        return "these rows of J are dependent at every q"

    def explain(self) -> str:
        """The determinant, the rows it is taken on, and why it is 0 when it is."""
        head = f"det {self.block}"
        if self.block != f"J[{', '.join(self.rows)}]":
            head += f" (rows {', '.join(self.rows)})"
        if not self.identically_zero:
            text = f"{head} = {self.value}"
        else:
            text = f"{head} = 0 for every q: {self.why_zero()}, so it is singular everywhere"
            if self.zero_rows and len(self.nonzero_rows) == len(self.rows):
                rows = ",".join(self.nonzero_rows)
                text += (
                    f"; the rows of J that are not 0 are {', '.join(self.nonzero_rows)}: "
                    f'jacobian_det(robot, rows="{rows}") is their determinant'
                )
        if self.chosen:
            text += "; rows chosen by armkit (jacobian_det(robot, rows=...) takes others)"
        return text

    def _sympy_(self) -> sp.Expr:
        return self.value

    def __eq__(self, other: object) -> bool:
        return bool(self.value == (other.value if isinstance(other, Determinant) else other))

    def __hash__(self) -> int:
        return hash(self.value)

    def __getattr__(self, name: str) -> Any:  # subs, free_symbols, atoms, ...: the value's
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.value, name)

    def __neg__(self) -> sp.Expr:
        return -self.value

    def __add__(self, other: Any) -> sp.Expr:
        return self.value + sp.sympify(other)

    __radd__ = __add__

    def __sub__(self, other: Any) -> sp.Expr:
        return self.value - sp.sympify(other)

    def __rsub__(self, other: Any) -> sp.Expr:
        return sp.sympify(other) - self.value

    def __mul__(self, other: Any) -> sp.Expr:
        return self.value * sp.sympify(other)

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> sp.Expr:
        return self.value / sp.sympify(other)

    def __pow__(self, other: Any) -> sp.Expr:
        return self.value ** sp.sympify(other)

    def __float__(self) -> float:
        return float(self.value)

    def __str__(self) -> str:
        if self.identically_zero:
            return f"det {self.block} = 0 for every q ({self.why_zero()})"
        return f"det {self.block} = {self.value}"

    def __repr__(self) -> str:
        return f"Determinant({self})"

    def _repr_latex_(self) -> str:
        return f"$\\det {self.block} = {sp.latex(self.value)}$"


def _block_name(idx: list[int]) -> str:
    return _BLOCKS.get(tuple(idx)) or f"J[{', '.join(_ROWS[r] for r in idx)}]"


def jacobian_det(
    robot: Robot | SymbolicRobot,
    rows: Any = None,
    *,
    parameters: str | None = None,
    simplify: Any = True,
) -> Determinant:
    """``det`` of a square block of the Jacobian ``J = [J_v; J_w]``, simplified and
    factored: "where is det J = 0". :func:`where_zero` answers it.

    Args:
        rows: the rows to take, names among ``x, y, z, wx, wy, wz`` (text ``"x,y,wz"`` or a
            list), as many as the robot has joints. By default: all six for 6 joints;
            ``J_v`` (x, y, z) for 3 joints, zero rows and all (the notes' ``det J_v``);
            otherwise the rows of ``J_v`` that are not 0 at every q when there are n of
            them (x, y of a planar arm), else the nonzero rows of J when there are n
            (x, y, z, wz of a SCARA); else an InputError asks for ``rows``.

    Returns:
        A :class:`Determinant`: the expression, the rows it was taken on (``.rows``,
        ``.block``), and, when it is 0 at every q, why (a row of the block is 0 at every q:
        the arm never moves along it; or a joint moves none of these rows).
    """
    srobot = _robot(robot, parameters)
    J = jacobian(srobot, simplify=simplify)
    n = srobot.n
    nonzero = [r for r in range(6) if any(J[r, c] != 0 for c in range(n))]
    if rows is None:
        linear = [r for r in nonzero if r < 3]
        if n == 6:
            idx = list(range(6))
        elif n == 3:
            idx = [0, 1, 2]
        elif len(linear) == n:  # J_v of a planar arm (x, y)
            idx = linear
        elif len(nonzero) == n:  # x, y, z, wz of a SCARA
            idx = nonzero
        else:
            shown = ", ".join(_ROWS[r] for r in nonzero)
            raise InputError(
                f"jacobian_det: J of robot {brief(srobot.name, 40)} is 6 x {n}, its rows "
                f"{shown} not 0; "
                f"say which {n} of them make the square block: jacobian_det(robot, "
                f'rows="...") with names among x, y, z, wx, wy, wz'
            )
    else:
        idx = _row_indices(rows, "jacobian_det")
        if len(idx) != n:
            raise InputError(
                f"jacobian_det: {len(idx)} rows for {n} joints; the determinant needs a square "
                f"block ({n} rows); to judge a non-square one use armkit.singularity(robot, q, "
                "rows=...) (its rank at q)"
            )
    sub = J.extract(idx, list(range(n)))
    zero_rows = tuple(_ROWS[r] for r in idx if r not in nonzero)
    zero_cols = tuple(c + 1 for c in range(n) if all(sub[r, c] == 0 for r in range(len(idx))))
    if zero_rows or zero_cols:
        det: sp.Expr = sp.S.Zero
    else:
        det = sub.det(method="berkowitz")
        det = simplify_matrix(
            sp.ImmutableMatrix([det]), simplify, collect=srobot.masses, what="det"
        )[0]
    return Determinant(det, tuple(_ROWS[r] for r in idx), _block_name(idx), rows is None,
                       zero_rows, zero_cols, tuple(_ROWS[r] for r in nonzero))  # fmt: skip


class Zeros(list):
    """What :func:`where_zero` returns: a list of ``(factor, solutions)``, and in words
    (``str``, :meth:`explain`): "0 for every q", "never 0", or each factor with where it
    vanishes."""

    def __init__(self, items: Any, expr: sp.Expr) -> None:
        super().__init__(items)
        self.expr = expr

    @property
    def everywhere(self) -> bool:
        """The expression is 0 for every q."""
        return self.expr == 0

    def explain(self) -> str:
        if self.everywhere:
            return "0 for every q"
        if not self:
            return "never 0 (no factor depends on a symbol)"
        lines = []
        for f, sol in self:
            if sol is None:
                syms = ", ".join(sorted(map(str, f.free_symbols)))
                lines.append(f"{f} = 0 (a condition on {syms})")
            elif sol == sp.S.EmptySet:
                lines.append(f"{f} = 0: never (no real solution)")
            else:
                lines.append(f"{f} = 0: {next(iter(f.free_symbols))} in {sol}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.explain()


def where_zero(expr: Any) -> Zeros:
    """Where ``expr`` (a :class:`Determinant` or any expression) vanishes: its factors
    that depend on symbols, each with where it vanishes: ``[(factor, solutions)]``,
    ``solutions`` a sympy set over ``(-pi, pi]`` for a factor of one joint angle
    (``EmptySet`` when it never vanishes), else ``None`` (the factor = 0 is the condition).
    An expression that is 0 for every q gives ``[(0, UniversalSet)]``; ``str()`` of the
    result says it in words ("0 for every q", "never 0", ...)."""
    e = expr.value if isinstance(expr, Determinant) else to_expr(expr, "where_zero")
    if e == 0:
        return Zeros([(sp.S.Zero, sp.S.UniversalSet)], e)
    floats = {x: sp.Dummy() for x in e.atoms(sp.Float)}  # kept as they are (see trig._factor)
    back = {d: x for x, d in floats.items()}
    _, factors = sp.factor_list(sp.factor(e.xreplace(floats)))
    out = []
    for f, _mult in factors:
        f = f.xreplace(back)
        syms = f.free_symbols
        if not syms:
            continue
        sol = None
        if len(syms) == 1:
            (s,) = syms
            dom = sp.Interval.Lopen(-sp.pi, sp.pi) if f.has(sp.sin, sp.cos, sp.tan) else sp.S.Reals
            try:
                sol = sp.solveset(f, s, domain=dom)
            except (NotImplementedError, ValueError):
                sol = None
            if sol is not None and isinstance(sol, sp.ConditionSet):
                sol = None
        out.append((f, sol))
    return Zeros(out, e)
