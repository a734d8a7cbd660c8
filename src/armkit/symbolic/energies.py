"""The Euler-Lagrange equations from any kinetic and potential energy (notes §5).

:func:`euler_lagrange` takes the K and P a user writes, in their own symbols, and follows
the notes' box ``d/dt dL/dqd_k - dL/dq_k = tau_k`` with ``L = K - P``; ``d/dt`` is the chain
rule ``sum_j (d/dq_j) qd_j + (d/dqd_j) qdd_j``. It checks that K is a kinetic energy: a
quadratic form ``1/2 qd^T D(q) qd`` in the velocities (else an InputError) with D positive
definite (else a :class:`KineticEnergyWarning`, and the equations anyway).
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import sympy as sp

from .._inputs import flag
from ..errors import InputError
from ._numbers import to_expr, to_symbols
from .eom import EquationsOfMotion
from .trig import simplify as _simplify

__all__ = ["KineticEnergyWarning", "euler_lagrange"]


class KineticEnergyWarning(UserWarning):
    """The K given is not a valid kinetic energy (its D is not positive definite)."""


def _acceleration_symbols(q: tuple[sp.Symbol, ...], used: set) -> tuple[sp.Symbol, ...]:
    out = []
    for s in q:
        m = re.fullmatch(r"q([1-9][0-9]*)", s.name)
        name = f"qdd{m.group(1)}" if m else f"{s.name}_ddot"
        out.append(sp.Symbol(name, real=True))
    clash = sorted(s.name for s in out if s.name in {u.name for u in used})
    if clash:
        raise InputError(
            f"euler_lagrange: the acceleration symbols {clash} are already used in K or P; "
            "name your own with qdd=[...]"
        )
    return tuple(out)


def euler_lagrange(
    K: Any,
    P: Any,
    q: Any,
    qd: Any,
    *,
    qdd: Any = None,
    simplify: bool = True,
) -> EquationsOfMotion:
    """The equations of motion of the energies K and P.

    Args:
        K: the kinetic energy, a sympy expression (or text) in ``q`` and ``qd``.
        P: the potential energy, in ``q`` only.
        q, qd: the joint variables and their velocities: lists of distinct sympy symbols
            (or names). Symbols in K and P with the same names are the same variables.
        qdd: the acceleration symbols (default ``qdd1..`` for ``q1..``, else
            ``<name>_ddot``).
        simplify: simplify each result (default True).

    Returns:
        An :class:`EquationsOfMotion`: ``.tau[k]`` the left side of the k-th equation,
        ``d/dt dL/dqd_k - dL/dq_k``, in q, qd and ``.qdd``; ``.D`` (the Hessian of K in qd),
        ``.C`` (from D's Christoffel symbols), ``.g = dP/dq``; ``.explain()`` the steps.

    Raises:
        InputError: K or P is not an expression; q, qd overlap or repeat; P depends on qd;
            K is not quadratic in qd (a term of degree 0, 1 or 3 or more, or not a
            polynomial in qd).

    Warns:
        KineticEnergyWarning: D is not positive definite (K is not a valid kinetic energy);
            ``.positive_definite`` is then False.
    """
    qs, qds, qdds, Ke, Pe = _variables(K, P, q, qd, qdd)
    D = _quadratic_form(Ke, qds)
    n = len(qs)
    simp = (lambda e: _simplify(e)) if flag(simplify, "simplify") else (lambda e: e)
    L = Ke - Pe
    steps, tau = [], []
    for k in range(n):
        p = sp.expand(sp.diff(L, qds[k]))
        dt = sum(
            (sp.diff(p, qs[j]) * qds[j] + sp.diff(p, qds[j]) * qdds[j] for j in range(n)), sp.S.Zero
        )
        r = sp.diff(L, qs[k])
        steps.append((simp(p), simp(dt), simp(r)))
        tau.append(simp(dt - r))
    g = [simp(sp.diff(Pe, qs[k])) for k in range(n)]
    C = _coriolis(D, qs, qds, simp)
    Dm = sp.ImmutableMatrix(n, n, [simp(x) for x in D])
    pd, note = _positive_definite(Dm, qs)
    notes = ()
    if pd is False:
        message = (
            f"euler_lagrange: K = {Ke} is not a valid kinetic energy: D = {Dm.tolist()} is not "
            f"positive definite ({note}); the equations follow from it all the same"
        )
        warnings.warn(message, KineticEnergyWarning, stacklevel=2)
        notes = (f"K is not a valid kinetic energy: D is not positive definite ({note})",)
    elif pd is None:
        notes = (f"whether D is positive definite was not decided ({note})",)
    return EquationsOfMotion(
        D=Dm,
        C=sp.ImmutableMatrix(C),
        g=sp.ImmutableMatrix(g),
        tau=sp.ImmutableMatrix(tau),
        q=qs,
        qd=qds,
        qdd=qdds,
        K=Ke,
        P=Pe,
        positive_definite=pd,
        notes=notes,
        steps=tuple(steps),
    )


def _variables(K: Any, P: Any, q: Any, qd: Any, qdd: Any) -> tuple[Any, Any, Any, Any, Any]:
    """The joint variables, velocities and accelerations as symbols, and K and P as
    expressions in them, checked: ``(q, qd, qdd, K, P)``."""
    qs = to_symbols(q, "euler_lagrange: q")
    qds = to_symbols(qd, "euler_lagrange: qd")
    if len(qs) != len(qds):
        raise InputError(f"euler_lagrange: {len(qs)} joint variables but {len(qds)} velocities")
    both = sorted({s.name for s in qs} & {s.name for s in qds})
    if both:
        raise InputError(f"euler_lagrange: {both} appear both in q and in qd; use distinct symbols")
    Ke = to_expr(K, "euler_lagrange: K")
    Pe = to_expr(P, "euler_lagrange: P")
    # the user's symbols of the same names are these variables (whatever their assumptions)
    by_name = {s.name: s for s in (*qs, *qds)}
    Ke = Ke.xreplace({s: by_name[s.name] for s in Ke.free_symbols if s.name in by_name})
    Pe = Pe.xreplace({s: by_name[s.name] for s in Pe.free_symbols if s.name in by_name})
    used = Ke.free_symbols | Pe.free_symbols
    if qdd is None:
        qdds = _acceleration_symbols(qs, used)
    else:
        qdds = to_symbols(qdd, "euler_lagrange: qdd")
        if len(qdds) != len(qs):
            raise InputError(f"euler_lagrange: {len(qdds)} accelerations for {len(qs)} joints")
        clash = sorted({s.name for s in qdds} & ({s.name for s in used} | set(by_name)))
        if clash:
            raise InputError(f"euler_lagrange: the accelerations {clash} are already used")
    in_P = sorted(s.name for s in qds if Pe.has(s))
    if in_P:
        raise InputError(
            f"euler_lagrange: P must depend on the joint variables only; it depends on the "
            f"velocities {in_P} (P = {Pe})"
        )
    return qs, qds, qdds, Ke, Pe


def _coriolis(D: Any, qs: Any, qds: Any, simp: Callable[[Any], Any]) -> list[list[Any]]:
    """C of D's Christoffel symbols: ``C_kj = sum_i c_ijk qd_i``."""
    n = len(qs)
    dD = [[[sp.diff(D[a, b], qs[c]) for c in range(n)] for b in range(n)] for a in range(n)]
    return [
        [
            simp(
                sum(
                    ((dD[k][j][i] + dD[k][i][j] - dD[i][j][k]) / 2 * qds[i] for i in range(n)),
                    sp.S.Zero,
                )
            )
            for j in range(n)
        ]
        for k in range(n)
    ]


def _quadratic_form(K: sp.Expr, qd: tuple[sp.Symbol, ...]) -> sp.Matrix:
    """D with ``K = 1/2 qd^T D qd``; InputError unless K is exactly such a form."""
    try:
        poly = sp.Poly(sp.expand(K), *qd)
    except sp.PolynomialError:
        raise InputError(
            f"euler_lagrange: K must be quadratic in the velocities {[s.name for s in qd]} "
            f"(1/2 qd^T D(q) qd); K = {K} is not a polynomial in them"
        ) from None
    if poly.is_zero:
        raise InputError("euler_lagrange: K is zero; a kinetic energy is 1/2 qd^T D(q) qd")
    for monom, coeff in poly.terms():
        if sum(monom) != 2:
            term = coeff * sp.Mul(*[v**e for v, e in zip(qd, monom, strict=True)])
            raise InputError(
                f"euler_lagrange: K must be quadratic in the velocities "
                f"{[s.name for s in qd]} (1/2 qd^T D(q) qd); it has the term {term} of "
                f"degree {sum(monom)} in them"
            )
    n = len(qd)
    return sp.Matrix(n, n, lambda a, b: sp.diff(K, qd[a], qd[b]))


def _positive_definite(D: sp.MatrixBase, q: tuple[sp.Symbol, ...]) -> tuple[bool | None, str]:
    """Sylvester's criterion on the leading minors of D: True when sympy proves each one
    positive, False when one is not (or, for a minor of the joint variables only, is not
    at one of 64 random configurations), else None, with what was found."""
    n = D.rows
    undecided = []
    for k in range(1, n + 1):
        m = sp.factor(sp.expand(D[:k, :k].det(method="berkowitz")))
        if m.is_positive:
            continue
        if m.is_nonpositive or (m.is_number and not m > 0):
            return False, f"leading minor {k} = {m}"
        if m.free_symbols and m.free_symbols <= set(q):
            f = sp.lambdify(list(q), m, "math")
            rng = np.random.default_rng(7)
            for _ in range(64):
                x = rng.uniform(-np.pi, np.pi, len(q))
                v = float(f(*x))
                if not v > 0:
                    at = ", ".join(f"{s} = {a:.3g}" for s, a in zip(q, x, strict=True))
                    return False, f"leading minor {k} = {m} is {v:.3g} at {at}"
            undecided.append(
                f"leading minor {k} = {m} is positive at 64 random "
                "configurations, but that is not a proof"
            )
            continue
        undecided.append(f"leading minor {k} = {m}")
    if undecided:
        return None, "; ".join(undecided)
    return True, ""
