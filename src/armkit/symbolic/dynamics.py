"""The Euler-Lagrange dynamics of a robot as formulas (notes §5).

With the link Jacobians of §3 at each centre of mass,

    D(q) = sum_i [m_i J_vci^T J_vci + J_wi^T R_i I_i R_i^T J_wi]  (+ armature on the diagonal)
    K = 1/2 qd^T D(q) qd,    P = -sum_i m_i g^T c_i,    L = K - P

and the Euler-Lagrange equations ``d/dt dL/dqd_k - dL/dq_k = tau_k`` become

    sum_j d_kj qdd_j + sum_ij c_ijk qd_i qd_j + g_k = tau_k,
    c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k),   g_k = dP/dq_k,

``C_kj = sum_i c_ijk qd_i``: the same quantities, indices and signs as
:func:`armkit.mass_matrix`, :func:`armkit.christoffel`, :func:`armkit.coriolis_matrix`,
:func:`armkit.gravity_torques`. The derivatives are taken line by line on the tape the
chain is written on (see :mod:`armkit.symbolic._tape`), so a 7-joint arm's D, C and g take
seconds; simplification then gives small arms their textbook forms.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from .._inputs import flag
from ..errors import ModelError, ModelWarning
from ..model import Robot, caller_level
from ._tape import Tape
from .eom import EquationsOfMotion
from .kinematics import Chain, chain, finish, jacobian_columns
from .model import SymbolicRobot, symbolic_robot

__all__ = [
    "christoffel",
    "coriolis_matrix",
    "equations_of_motion",
    "gravity_torques",
    "kinetic_energy",
    "lagrangian",
    "mass_matrix",
    "potential_energy",
]


@dataclass
class _Dynamics:
    """D, P and what is derived from them, on the chain's tape (built once per robot)."""

    chain: Chain
    D: list[list[sp.Expr]]  # rigid links, no armature
    P: sp.Expr
    c: list | None = None  # c[i][j][k]
    g: list | None = None
    _C: dict = field(default_factory=dict)

    @property
    def tape(self) -> Tape:
        return self.chain.tape

    def christoffel(self) -> list:
        if self.c is None:
            n = len(self.D)
            q = self.chain.robot.q
            upper = [(a, b) for a in range(n) for b in range(a, n)]
            dD = self.tape.derivatives([self.D[a][b] for a, b in upper], q)
            d = {}
            for (a, b), row in zip(upper, dD, strict=True):
                d[(a, b)] = d[(b, a)] = row
            t = self.tape
            self.c = [
                [
                    [t.let((d[(k, j)][i] + d[(k, i)][j] - d[(i, j)][k]) / 2) for k in range(n)]
                    for j in range(n)
                ]
                for i in range(n)
            ]
        return self.c

    def gravity(self) -> list:
        if self.g is None:
            self.g = self.tape.derivatives([self.P], self.chain.robot.q)[0]
        return self.g

    def coriolis(self) -> list:
        c = self.christoffel()
        n = len(self.D)
        qd = self.chain.robot.qd
        t = self.tape
        return [
            [t.let(sum((c[i][j][k] * qd[i] for i in range(n)), sp.S.Zero)) for j in range(n)]
            for k in range(n)
        ]


def _require_inertia(robot: SymbolicRobot, what: str) -> None:
    missing = [f"{i} ({lk.name!r})" for i, lk in enumerate(robot.links, 1) if lk.mass is None]
    if missing:
        many = len(missing) > 1
        raise ModelError(
            f"{what} needs the inertial parameters of every link; robot {robot.name!r} has "
            f"none for link{'s' if many else ''} {', '.join(missing)}: give each row a mass, "
            "com and inertia (robot_from_dh([dict(a='l1', mass='m1', com=['lc1 - l1', 0, 0], "
            "inertia=[0, 0, 'I1']), ...]), or an armkit.Robot's links), mass=0 for a "
            "massless link"
        )


def dynamics(robot: SymbolicRobot, what: str) -> _Dynamics:
    """D (rigid links) and P of the robot, on its chain's tape (cached on the robot)."""
    _require_inertia(robot, what)
    got = robot._cache.get("dynamics")
    if got is not None:
        return got
    ch = chain(robot)
    t = ch.tape
    n = robot.n
    terms: list[list[list[sp.Expr]]] = [[[] for _ in range(n)] for _ in range(n)]
    potential = []
    g = list(robot.gravity)
    for i, lk in enumerate(robot.links):
        T = ch.T[i + 1]
        com = list(lk.com)
        c = [
            t.let(T[r][3] + sum((T[r][k] * com[k] for k in range(3)), sp.S.Zero)) for r in range(3)
        ]
        J = jacobian_columns(ch, i + 1, c)  # 6 x n at the centre of mass of link i
        # angular velocity columns in the link's own axes, where its inertia tensor is given
        W = [
            [t.let(sum((T[k][a] * J[3 + k][j] for k in range(3)), sp.S.Zero)) for j in range(n)]
            for a in range(3)
        ]
        I = lk.inertia
        IW = [
            [t.let(sum((I[a, b] * W[b][j] for b in range(3)), sp.S.Zero)) for j in range(n)]
            for a in range(3)
        ]
        m = lk.mass
        for j in range(i + 1):
            for k in range(j, i + 1):
                lin = sum((J[a][j] * J[a][k] for a in range(3)), sp.S.Zero)
                rot = sum((W[a][j] * IW[a][k] for a in range(3)), sp.S.Zero)
                terms[j][k].append(m * lin + rot)
        potential.append(m * sum((g[k] * c[k] for k in range(3)), sp.S.Zero))
    D = [[sp.S.Zero] * n for _ in range(n)]
    for j in range(n):
        for k in range(j, n):
            D[j][k] = D[k][j] = t.let(sp.Add(*terms[j][k]))
    P = t.let(-sp.Add(*potential))
    got = _Dynamics(ch, D, P)
    robot._cache["dynamics"] = got
    return got


def _with_armature(robot: SymbolicRobot, D: list, armature: bool) -> list:
    if not flag(armature, "armature"):
        return D
    t = robot._cache["chain"].tape
    out = [list(row) for row in D]
    for i, lk in enumerate(robot.links):
        if lk.armature != 0:
            out[i][i] = t.let(D[i][i] + lk.armature)
    return out


#: The quantities gravity enters: a robot whose gravity does no work warns with them.
_GRAVITY_DEPENDENT = ("gravity_torques", "potential_energy", "lagrangian", "equations_of_motion")


def _setup(robot: Any, parameters: str | None, what: str) -> tuple[SymbolicRobot, _Dynamics]:
    srobot = symbolic_robot(robot, parameters)
    dyn = dynamics(srobot, what)
    if what in _GRAVITY_DEPENDENT and idle_gravity(srobot):
        if not srobot._cache.get("gravity said"):
            srobot._cache["gravity said"] = True
            g = "[" + ", ".join(sp.sstr(x, full_prec=False) for x in srobot.gravity) + "]"
            warnings.warn(
                f"robot {srobot.name!r}: its gravity is the default {g}, which lies along every "
                f"joint axis, so it does no work on any joint and g(q) = 0 in {what}. For an "
                "arm in a vertical plane give its gravity: robot_from_dh(..., gravity=[0, -g, "
                "0]), or for an armkit.Robot robot.replace(gravity=[0, -9.81, 0]); for a "
                "horizontal arm pass the gravity to say so",
                ModelWarning,
                stacklevel=caller_level(),
            )
    return srobot, dyn


def idle_gravity(robot: SymbolicRobot) -> bool:
    """The gravity was left to its default and does no work on any joint: every revolute
    axis along it and every prismatic one across it at q = 0 (so at every q; see
    :attr:`armkit.Robot.idle_gravity`). False when an axis or the gravity has symbols."""
    if robot.gravity_given:
        return False
    got = robot._cache.get("idle gravity")
    if got is None:
        ch = chain(robot)
        zero = {q: 0 for q in robot.q}
        g = sp.Matrix(robot.gravity)
        got = bool(g.free_symbols == set() and g.norm() != 0)
        for j, lk in enumerate(robot.links):
            if not got:
                break
            z = sp.Matrix([ch.tape.full(x).xreplace(zero) for x in ch.z[j]])
            if z.free_symbols:
                got = False
                break
            cos = abs(float(z.dot(g) / (z.norm() * g.norm())))
            got = cos > 1 - 1e-9 if lk.is_revolute else cos < 1e-9
        robot._cache["idle gravity"] = got
    return bool(got)


def mass_matrix(
    robot: Robot | SymbolicRobot,
    *,
    parameters: str | None = None,
    simplify: Any = "auto",
    armature: bool = True,
) -> sp.ImmutableMatrix:
    """``D(q)`` (n x n): ``sum_i [m_i J_vci^T J_vci + J_wi^T R_i I_i R_i^T J_wi]`` plus the
    armature on the diagonal (``armature=False`` leaves it out), as :func:`armkit.mass_matrix`.

    ``parameters``: ``"numeric"`` or ``"symbolic"`` for an :class:`armkit.Robot`;
    ``simplify``: ``"auto"``, True or False (see :func:`armkit.symbolic.fk`)."""
    srobot, dyn = _setup(robot, parameters, "mass_matrix")
    D = _with_armature(srobot, dyn.D, armature)
    return finish(dyn.tape, D, srobot, simplify, "mass_matrix", True)


def christoffel(
    robot: Robot | SymbolicRobot, *, parameters: str | None = None, simplify: Any = "auto"
) -> sp.ImmutableDenseNDimArray:
    """The Christoffel symbols ``c[i, j, k] = c_ijk`` (an n x n x n sympy Array, indices
    from 0 as :func:`armkit.christoffel`): ``c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j -
    dd_ij/dq_k)``, symmetric in i and j."""
    srobot, dyn = _setup(robot, parameters, "christoffel")
    n = srobot.n
    c = dyn.christoffel()
    flat = [[c[i][j][k] for k in range(n)] for i in range(n) for j in range(n)]
    M = finish(dyn.tape, flat, srobot, simplify, "christoffel", True)
    return sp.ImmutableDenseNDimArray(list(M), (n, n, n))


def coriolis_matrix(
    robot: Robot | SymbolicRobot, *, parameters: str | None = None, simplify: Any = "auto"
) -> sp.ImmutableMatrix:
    """``C(q, qd)`` (n x n), ``C_kj = sum_i c_ijk qd_i``, so that ``dD/dt - 2C`` is
    skew-symmetric, as :func:`armkit.coriolis_matrix`."""
    srobot, dyn = _setup(robot, parameters, "coriolis_matrix")
    return finish(dyn.tape, dyn.coriolis(), srobot, simplify, "coriolis_matrix", True)


def gravity_torques(
    robot: Robot | SymbolicRobot, *, parameters: str | None = None, simplify: Any = "auto"
) -> sp.ImmutableMatrix:
    """``g(q) = dP/dq`` (n x 1): the torques that hold the arm against its own weight, as
    :func:`armkit.gravity_torques`."""
    srobot, dyn = _setup(robot, parameters, "gravity_torques")
    return finish(dyn.tape, [[x] for x in dyn.gravity()], srobot, simplify, "gravity_torques", True)


def _energy(srobot: SymbolicRobot, dyn: _Dynamics, which: str, armature: bool) -> sp.Expr:
    t = dyn.tape
    if which == "P":
        return dyn.P
    D = _with_armature(srobot, dyn.D, armature)
    qd = srobot.qd
    n = srobot.n
    K = t.let(
        sp.Add(
            *[D[j][k] * qd[j] * qd[k] * (1 if j == k else 2) for j in range(n) for k in range(j, n)]
        )
        / 2
    )
    return K if which == "K" else t.let(K - dyn.P)


def kinetic_energy(
    robot: Robot | SymbolicRobot,
    *,
    parameters: str | None = None,
    simplify: Any = "auto",
    armature: bool = True,
) -> sp.Expr:
    """``K = 1/2 qd^T D(q) qd``, as :func:`armkit.kinetic_energy`."""
    srobot, dyn = _setup(robot, parameters, "kinetic_energy")
    K = _energy(srobot, dyn, "K", armature)
    return finish(dyn.tape, [[K]], srobot, simplify, "kinetic_energy", True)[0]


def potential_energy(
    robot: Robot | SymbolicRobot, *, parameters: str | None = None, simplify: Any = "auto"
) -> sp.Expr:
    """``P = -sum_i m_i g^T c_i``, as :func:`armkit.potential_energy`."""
    srobot, dyn = _setup(robot, parameters, "potential_energy")
    return finish(dyn.tape, [[dyn.P]], srobot, simplify, "potential_energy", True)[0]


def lagrangian(
    robot: Robot | SymbolicRobot,
    *,
    parameters: str | None = None,
    simplify: Any = "auto",
    armature: bool = True,
) -> sp.Expr:
    """``L = K - P``."""
    srobot, dyn = _setup(robot, parameters, "lagrangian")
    L = _energy(srobot, dyn, "L", armature)
    return finish(dyn.tape, [[L]], srobot, simplify, "lagrangian", True)[0]


def equations_of_motion(
    robot: Robot | SymbolicRobot,
    *,
    parameters: str | None = None,
    simplify: Any = "auto",
    armature: bool = True,
) -> EquationsOfMotion:
    """``D(q) qdd + C(q, qd) qd + g(q) = tau`` of a robot: an :class:`EquationsOfMotion`
    with ``.D``, ``.C``, ``.g``, ``.tau``, ``.q``, ``.qd``, ``.qdd``, ``.K``, ``.P``,
    ``.latex()`` and ``.explain()``.

    ``simplify``: ``"auto"`` (default) simplifies each entry small enough (a planar arm's
    come out in textbook form); a 6- or 7-joint arm's stay as derived, their repeated parts
    shared (``.cse()`` names them); True tries every entry, False none."""
    srobot, dyn = _setup(robot, parameters, "equations_of_motion")
    n = srobot.n
    t = dyn.tape
    D_t = _with_armature(srobot, dyn.D, armature)
    C_t = dyn.coriolis()
    g_t = dyn.gravity()
    q, qd, qdd = srobot.q, srobot.qd, srobot.qdd
    tau_t = [
        [t.let(sum((D_t[k][j] * qdd[j] + C_t[k][j] * qd[j] for j in range(n)), sp.S.Zero) + g_t[k])]
        for k in range(n)
    ]
    K_t = _energy(srobot, dyn, "K", armature)

    def later(rows: list, what: str, scalar: bool = False) -> Any:
        def make() -> Any:
            M = finish(t, rows, srobot, simplify, what, True)
            return M[0] if scalar else M

        return make

    def christoffel_of() -> sp.ImmutableDenseNDimArray:
        return christoffel(srobot, simplify=simplify)

    return EquationsOfMotion(
        D=later(D_t, "D"),
        C=later(C_t, "C"),
        g=later([[x] for x in g_t], "g"),
        tau=later(tau_t, "tau"),
        K=later([[K_t]], "K", True),
        P=later([[dyn.P]], "P", True),
        q=q,
        qd=qd,
        qdd=qdd,
        robot=srobot,
        christoffel_of=christoffel_of,
        armature=armature,
        tape_outputs=(t, [x for row in D_t for x in row] + [x for row in C_t for x in row] + g_t),
    )
