"""The result of a derivation of the equations of motion (notes §5).

``D(q) qdd + C(q, qd) qd + g(q) = tau``: :class:`EquationsOfMotion` holds ``D``, ``C``,
``g``, the left sides ``tau`` and the symbols, and shows the notes' steps
(:meth:`EquationsOfMotion.explain`) and LaTeX (:meth:`EquationsOfMotion.latex`).
"""

from __future__ import annotations

from typing import Any

import sympy as sp

from ._tape import cse, operation_count
from .printing import latex as _latex

__all__ = ["EquationsOfMotion"]

_SHOW = 600  # characters: longer expressions are summarised in explain()


def _short(e: Any) -> str:
    ops = operation_count([e])  # before printing: a 7-joint arm's entries are huge trees
    s = str(e) if ops <= _SHOW else ""
    if s and len(s) <= _SHOW:
        return s
    return f"<{ops:,} operations written out; see .D, .C, .g, .tau or .cse()>"


class EquationsOfMotion:
    """``D(q) qdd + C(q, qd) qd + g(q) = tau``, derived by the Euler-Lagrange equations.

    Attributes:
        D: the mass matrix (n x n), symmetric.
        C: the Coriolis/centrifugal matrix (n x n), ``C_kj = sum_i c_ijk qd_i``.
        g: the gravity vector (n x 1), ``g_k = dP/dq_k``.
        tau: the left sides (n x 1): ``tau[k]`` is what joint k must supply; for a robot
            ``D qdd + C qd + g``, for :func:`euler_lagrange` the Euler-Lagrange expression
            ``d/dt dL/dqd_k - dL/dq_k`` itself.
        q, qd, qdd: the symbols (tuples).
        K, P: kinetic and potential energy.
        positive_definite: whether D is positive definite (True / False; None when it
            was not decided).
        notes: what was found along the way (for instance an invalid kinetic energy).
        robot: the :class:`SymbolicRobot` it came from, or None (from energies).

    For a robot, D, C, g, tau, K and P are written out from the derivation's tape the first
    time they are read (a 7-joint arm's take a few seconds);
    :func:`armkit.symbolic.lambdify` compiles the tape itself.
    """

    _LAZY = ("D", "C", "g", "tau", "K", "P")

    def __init__(
        self,
        *,
        D: Any,
        C: Any,
        g: Any,
        tau: Any,
        q: tuple[sp.Symbol, ...],
        qd: tuple[sp.Symbol, ...],
        qdd: tuple[sp.Symbol, ...],
        K: Any,
        P: Any,
        positive_definite: bool | None = None,
        notes: tuple[str, ...] = (),
        robot: Any = None,
        steps: Any = None,
        christoffel_of: Any = None,
        armature: bool = True,
        tape_outputs: Any = None,
    ) -> None:
        self._values = {"D": D, "C": C, "g": g, "tau": tau, "K": K, "P": P}
        self.q, self.qd, self.qdd = tuple(q), tuple(qd), tuple(qdd)
        self.positive_definite = positive_definite
        self.notes = tuple(notes)
        self.robot = robot
        self.steps = steps
        self.christoffel_of = christoffel_of
        self.armature = armature
        self.tape_outputs = tape_outputs  # (tape, [D, C, g entries]) when derived on one

    def _get(self, name: str) -> Any:
        v = self._values[name]
        if callable(v) and not isinstance(v, sp.Basic):
            v = self._values[name] = v()
        return v

    D = property(lambda self: self._get("D"), doc="the mass matrix D(q), n x n")
    C = property(lambda self: self._get("C"), doc="the Coriolis matrix C(q, qd), n x n")
    g = property(lambda self: self._get("g"), doc="the gravity vector g(q), n x 1")
    tau = property(lambda self: self._get("tau"), doc="the left sides, n x 1")
    K = property(lambda self: self._get("K"), doc="the kinetic energy")
    P = property(lambda self: self._get("P"), doc="the potential energy")

    @property
    def n(self) -> int:
        return len(self.q)

    @property
    def L(self) -> sp.Expr:
        """The Lagrangian ``K - P``."""
        return self.K - self.P

    def equations(self) -> list[sp.Eq]:
        """The n equations ``tau[k] = tau_k`` (``tau_k`` a symbol ``tau1``, ...)."""
        return [
            sp.Eq(self.tau[k], sp.Symbol(f"tau{k + 1}", real=True), evaluate=False)
            for k in range(self.n)
        ]

    def christoffel(self) -> sp.ImmutableDenseNDimArray:
        """``c[i, j, k] = c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k)`` from D."""
        if self.christoffel_of is not None:
            return self.christoffel_of()
        q, n = self.q, self.n
        dD = [[[sp.diff(self.D[a, b], q[c]) for c in range(n)] for b in range(n)] for a in range(n)]
        return sp.ImmutableDenseNDimArray(
            [
                [
                    [(dD[k][j][i] + dD[k][i][j] - dD[i][j][k]) / 2 for k in range(n)]
                    for j in range(n)
                ]
                for i in range(n)
            ]
        )

    def subs(self, values: Any) -> EquationsOfMotion:
        """The equations with some symbols replaced (e.g. ``parameter_values(robot)``),
        matched by name: ``{"lc1": 0.5}`` or a plain ``sympy.Symbol("lc1")`` is the
        equations' ``lc1``. A name they do not use is an InputError."""
        from ._tape import free_symbols
        from .check import names_to_symbols

        rep = names_to_symbols(values, free_symbols(self.D, self.g, self.P), "subs")
        f = lambda M: M.xreplace(rep) if hasattr(M, "xreplace") else M  # noqa: E731
        return EquationsOfMotion(
            D=f(self.D),
            C=f(self.C),
            g=f(self.g),
            tau=f(self.tau),
            q=self.q,
            qd=self.qd,
            qdd=self.qdd,
            K=f(self.K),
            P=f(self.P),
            positive_definite=self.positive_definite,
            notes=self.notes,
            robot=self.robot,
            armature=self.armature,
        )

    def cse(self) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]]:
        """Common subexpressions shared: ``(replacements, [D, C, g])`` in the form of
        ``sympy.cse``: every subexpression that occurs more than once becomes a symbol
        ``x0, x1, ...`` (found in one walk over the expressions' graph)."""
        repl, out = cse([self.D, self.C, self.g])
        return repl, out

    # ---------------------------------------------------------------- text
    def _steps(self) -> tuple[tuple[sp.Expr, sp.Expr, sp.Expr], ...]:
        """Per k: ``(dL/dqd_k, d/dt dL/dqd_k, dL/dq_k)``."""
        if self.steps is not None:
            return self.steps
        from .trig import simplify

        L = self.K - self.P
        q, qd, qdd = self.q, self.qd, self.qdd
        collect = self.robot.masses if self.robot is not None else ()
        out = []
        for k in range(self.n):
            p = sp.diff(L, qd[k])
            dt = sum(
                (sp.diff(p, q[j]) * qd[j] + sp.diff(p, qd[j]) * qdd[j] for j in range(self.n)),
                sp.S.Zero,
            )
            out.append(tuple(simplify([p, dt, sp.diff(L, q[k])], collect=collect)))
        self.steps = tuple(out)
        return self.steps

    def explain(self) -> str:
        """The notes' steps: ``L = K - P``, then for each k ``dL/dqd_k``,
        ``d/dt dL/dqd_k``, ``dL/dq_k`` and the k-th equation."""
        who = f"robot {self.robot.name!r} ({self.robot.structure})" if self.robot else "K and P"
        lines = [
            f"Euler-Lagrange equations (notes §5) of {who}:",
            "  d/dt dL/dqd_k - dL/dq_k = tau_k,  L = K - P",
        ]
        if self.robot is not None:
            lines += [
                "  K = 1/2 qd^T D(q) qd,  D = sum_i [m_i J_vci^T J_vci + J_wi^T R_i I_i R_i^T J_wi]"
                + (" + armature" if any(lk.armature != 0 for lk in self.robot.links) else ""),
                "  P = -sum_i m_i g^T c_i  (c_i the centre of mass of link i, world frame)",
                "  so  sum_j d_kj qdd_j + sum_ij c_ijk qd_i qd_j + g_k = tau_k,"
                "  c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k),  g_k = dP/dq_k",
            ]
        lines.append(f"  K = {_short(self.K)}")
        lines.append(f"  P = {_short(self.P)}")
        big = operation_count(list(self.D)) > 4 * _SHOW
        steps = None if big else self._steps()
        for k in range(self.n):
            lines.append(f"k = {k + 1}:")
            if steps is not None:
                p, dt, r = steps[k]
                lines.append(f"  dL/d{self.qd[k]} = {_short(p)}")
                lines.append(f"  d/dt dL/d{self.qd[k]} = {_short(dt)}")
                lines.append(f"  dL/d{self.q[k]} = {_short(r)}")
            lines.append(f"  {_short(self.tau[k])} = tau{k + 1}")
        if self.positive_definite is False:
            lines.append("D is NOT positive definite: K is not a valid kinetic energy.")
        lines += [f"note: {x}" for x in self.notes]
        return "\n".join(lines)

    def latex(self) -> str:
        """LaTeX: the n equations, then D, C and g."""
        rows = [rf"{_latex(self.tau[k])} &= \tau_{{{k + 1}}}" for k in range(self.n)]
        rows.append(rf"D(q) &= {_latex(self.D)}")
        rows.append(rf"C(q, \dot{{q}}) &= {_latex(self.C)}")
        rows.append(rf"g(q) &= {_latex(self.g)}")
        return "\\begin{aligned}\n" + " \\\\\n".join(rows) + "\n\\end{aligned}"

    def _repr_latex_(self) -> str:
        return "$$" + self.latex() + "$$"

    def __repr__(self) -> str:
        who = f"robot {self.robot.name!r}" if self.robot else "K and P"
        return (
            f"EquationsOfMotion({who}, n={self.n}: D(q) qdd + C(q, qd) qd + g(q) = tau; "
            f"see .D, .C, .g, .tau, .explain(), .latex())"
        )
