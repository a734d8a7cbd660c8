""" "Check my answer": :func:`compare` a hand-derived formula with a reference.

Entry by entry, symbolically first: the difference is reduced to the normal form of
:mod:`armkit.symbolic.trig` (canonical for polynomials in sines, cosines and symbols with
exact coefficients), which decides equal or not equal. When it cannot (floats, square
roots, a form too large), the two are evaluated at random points; a point where they differ
is reported as a counter-example, and agreement at every point is reported as numeric,
not proved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from ..errors import InputError
from ._numbers import to_expr
from ._tape import array_items, free_symbols, operation_count
from .trig import TooBig, TrigPolynomial

__all__ = ["Comparison", "Difference", "compare", "names_to_symbols", "subs"]


def names_to_symbols(values: Any, symbols: Any, where: str) -> dict[sp.Symbol, sp.Expr]:
    """``values`` (``{symbol or name: number or expression}``) as ``{symbol: value}`` for
    the ``symbols`` of the same names: a user's plain ``sympy.Symbol("lc1")`` is armkit's
    ``lc1`` (which is real and positive). Names that none of them has are left out (as
    ``parameter_values`` gives more than an entry uses), but when no name at all matches
    (nothing would change: sympy's ``.subs`` then says nothing) it is an InputError."""
    if not hasattr(values, "items"):
        raise InputError(f"{where}: values must be a mapping {{symbol or name: value}}; got "
                         f"{type(values).__name__}")  # fmt: skip
    by_name = {s.name: s for s in symbols}
    out, unknown = {}, []
    for key, v in values.items():
        name = key.name if isinstance(key, sp.Symbol) else key
        if not isinstance(name, str) or name not in by_name:
            unknown.append(name if isinstance(name, str) else repr(key))
            continue
        out[by_name[name]] = to_expr(v, f"{where}: the value of {name}")
    if unknown and not out:
        listed = ", ".join(sorted(by_name)) or "none"
        raise InputError(
            f"{where}: {', '.join(map(repr, unknown[:8]))} "
            f"{'is not a symbol' if len(unknown) == 1 else 'are not symbols'} of the "
            f"expression, so nothing would change; its symbols are {listed}"
        )
    return out


def subs(expr: Any, values: Any) -> Any:
    """``expr`` (an expression, a matrix, an array, a list of them, a determinant) with
    symbols replaced, matched by name: ``subs(eom.D, {"lc1": 0.5, sympy.Symbol("m1"):
    1})``. A name that ``expr`` does not use is an InputError (sympy's own ``.subs``
    silently leaves a symbol of the same name but other assumptions in place)."""
    if isinstance(expr, (list, tuple)):
        syms = free_symbols(*[sp.sympify(e) for e in expr])
        rep = names_to_symbols(values, syms, "subs")
        return type(expr)(sp.sympify(e).xreplace(rep) for e in expr)
    if hasattr(expr, "_sympy_") and not isinstance(expr, sp.Basic):
        expr = expr._sympy_()
    if not isinstance(expr, (sp.Basic, sp.MatrixBase, sp.NDimArray)):
        expr = to_expr(expr, "subs")
    rep = names_to_symbols(values, free_symbols(expr), "subs")
    return expr.xreplace(rep) if not isinstance(expr, sp.NDimArray) else expr.subs(rep)


@dataclass(frozen=True)
class Difference:
    """One entry that differs.

    Attributes:
        index: the entry's index (from 0), ``()`` for a scalar.
        yours, expected: the two expressions.
        point: a counter-example, ``{symbol: value}`` where they differ (None if none was
            found: then they differ symbolically but agreed at every point tried).
        your_value, expected_value: their values there.
    """

    index: tuple[int, ...]
    yours: sp.Expr
    expected: sp.Expr
    point: dict[sp.Symbol, float] | None
    your_value: float | None
    expected_value: float | None

    @property
    def where(self) -> str:
        if not self.index:
            return "the expression"
        i = list(self.index)
        if len(i) == 2:
            return f"entry {i} (row {i[0] + 1}, column {i[1] + 1})"
        return f"entry {i}"

    def __str__(self) -> str:
        text = f"{self.where}: yours {_brief(self.yours)}, expected {_brief(self.expected)}"
        if self.point is not None:
            at = ", ".join(f"{s} = {v:.4g}" for s, v in self.point.items()) or "any point"
            text += f"; at {at}: yours {self.your_value:.6g}, expected {self.expected_value:.6g}"
        return text


def _brief(e: sp.Expr) -> str:
    ops = operation_count([e])
    return str(e) if ops <= 400 else f"<{ops:,} operations>"


@dataclass(frozen=True)
class Comparison:
    """The result of :func:`compare`.

    Attributes:
        equal: True when every entry agrees (``bool(comparison)`` too).
        differences: the entries that differ (:class:`Difference`).
        shape: the reference's shape.
        method: ``"symbolic"`` (every entry decided exactly), ``"numeric"`` (some only at
            random points) or ``"shape"`` (the shapes differ).
        notes: what else was found (symbols only one side uses, entries decided
            numerically).
    """

    equal: bool
    differences: tuple[Difference, ...]
    shape: tuple[int, ...]
    method: str
    notes: tuple[str, ...] = ()

    def __bool__(self) -> bool:
        return self.equal

    def explain(self) -> str:
        if self.method == "shape":
            return "Not the same: " + "; ".join(self.notes)
        count = math.prod(self.shape) if self.shape else 1
        if self.equal:
            how = (
                "exactly"
                if self.method == "symbolic"
                else "(some entries only numerically, at random points: not a proof)"
            )
            lines = [f"Your answer matches the reference: all {count} entries agree {how}."]
        else:
            lines = [f"{len(self.differences)} of {count} entries differ:"]
            lines += [f"  {d}" for d in self.differences]
        lines += [f"note: {x}" for x in self.notes]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (
            f"Comparison(equal={self.equal}, {len(self.differences)} differences, "
            f"method={self.method!r})"
        )

    def _repr_html_(self) -> str:
        import html

        return "<pre>" + html.escape(self.explain()) + "</pre>"

    def latex(self) -> str:
        from .printing import latex

        if self.equal:
            return r"\text{equal}"
        return r" \\ ".join(
            rf"\text{{{d.where}}}: {latex(d.yours)} \neq {latex(d.expected)}"
            for d in self.differences
        )


def _entries(x: Any, what: str) -> tuple[tuple[int, ...], list[sp.Expr]]:
    if isinstance(x, sp.MatrixBase):
        return tuple(x.shape), [to_expr(v, f"{what}{list(i)}") for i, v in _indexed(x)]
    if isinstance(x, sp.NDimArray):
        items = array_items(x)
        return tuple(x.shape), [to_expr(v, f"{what}[{k}]") for k, v in enumerate(items)]
    if isinstance(x, np.ndarray):
        x = x.tolist()
    if isinstance(x, (list, tuple)):
        if x and all(isinstance(r, (list, tuple)) for r in x):
            cols = {len(r) for r in x}
            if len(cols) != 1:
                raise InputError(f"compare: {what} has rows of different lengths {sorted(cols)}")
            shape = (len(x), cols.pop())
            return shape, [
                to_expr(v, f"{what}[{i}, {j}]") for i, r in enumerate(x) for j, v in enumerate(r)
            ]
        return (len(x),), [to_expr(v, f"{what}[{k}]") for k, v in enumerate(x)]
    return (), [to_expr(x, what)]


def _indexed(M: sp.MatrixBase) -> list[tuple[tuple[int, int], sp.Expr]]:
    return [((i, j), M[i, j]) for i in range(M.rows) for j in range(M.cols)]


def _index(shape: tuple[int, ...], k: int) -> tuple[int, ...]:
    return tuple(int(i) for i in np.unravel_index(k, shape)) if shape else ()


def _sample(symbols: list[sp.Symbol], rng: np.random.Generator) -> dict[sp.Symbol, float]:
    point = {}
    for s in symbols:
        if s.is_positive:
            point[s] = float(rng.uniform(0.5, 2.0))
        elif s.is_nonnegative:
            point[s] = float(rng.uniform(0.0, 2.0))
        else:
            point[s] = float(rng.uniform(-math.pi, math.pi))
    return point


def _evaluate(f: Any, point: dict) -> float | None:
    try:
        v = complex(f(*point.values()))
    except (ValueError, ZeroDivisionError, OverflowError, TypeError):
        return None
    if abs(v.imag) > 1e-12 * max(1.0, abs(v.real)) or not math.isfinite(v.real):
        return None
    return v.real


def _numeric(
    u: sp.Expr, r: sp.Expr, samples: int, tol: float, rng: np.random.Generator
) -> tuple[bool, dict | None, float | None, float | None]:
    """(agree, counter-example point, your value, expected value)."""
    symbols = sorted(free_symbols(u, r), key=lambda s: s.name)
    fu = sp.lambdify(symbols, u, modules=["mpmath", "math"])
    fr = sp.lambdify(symbols, r, modules=["mpmath", "math"])
    tried = 0
    for _ in range(samples * 4):
        point = _sample(symbols, rng)
        a, b = _evaluate(fu, point), _evaluate(fr, point)
        if a is None or b is None:
            continue
        tried += 1
        if abs(a - b) > tol * max(1.0, abs(a), abs(b)):
            return False, point, a, b
        if tried >= samples:
            break
    return True, None, None, None


def compare(
    user: Any,
    reference: Any,
    *,
    samples: int = 16,
    tol: float = 1e-9,
    seed: int = 0,
) -> Comparison:
    """Compare an answer with a reference, entry by entry ("check my answer").

    Args:
        user: your answer: a sympy expression, matrix or array, a list (of lists) of
            expressions, or formulas as text (read by a restricted parser).
        reference: the right answer, in the same shape (e.g. ``S.jacobian(robot)``).
            Symbols of the same name are the same symbol on both sides.
        samples: random points for the entries sympy cannot decide (or to find a
            counter-example).
        tol: relative tolerance of the numeric comparison.
        seed: of the random points.

    Returns:
        A :class:`Comparison`: ``.equal``, ``.differences`` (which entries, yours and the
        expected expression, a counter-example), ``.explain()``.
    """
    if samples < 1:
        raise InputError(f"compare: samples must be at least 1; got {samples}")
    if not tol > 0:
        raise InputError(f"compare: tol must be positive; got {tol}")
    ushape, uvals = _entries(user, "your answer")
    rshape, rvals = _entries(reference, "the reference")
    if ushape != rshape:
        return Comparison(
            False, (), rshape, "shape", (f"your answer has shape {ushape}, the reference {rshape}",)
        )
    ref_syms = free_symbols(*rvals)
    by_name = {s.name: s for s in ref_syms}
    user_syms = free_symbols(*uvals)
    ren = {s: by_name[s.name] for s in user_syms if s.name in by_name and by_name[s.name] != s}
    if ren:
        uvals = [u.xreplace(ren) for u in uvals]
    notes = []
    only_user = sorted({s.name for s in user_syms} - set(by_name))
    only_ref = sorted(set(by_name) - {s.name for s in user_syms})
    if only_user:
        notes.append(f"your answer uses {', '.join(only_user)}, which the reference does not")
    if only_ref:
        notes.append(f"the reference uses {', '.join(only_ref)}, which your answer does not")
    rng = np.random.default_rng(seed)
    differences = []
    numeric = []
    for k, (u, r) in enumerate(zip(uvals, rvals, strict=True)):
        verdict = _decide(u, r)
        if verdict is True:
            continue
        agree, point, a, b = _numeric(u, r, samples, tol, rng)
        if verdict is None and agree:
            numeric.append(_index(rshape, k))
            continue
        if verdict is False and agree:
            # different exactly, yet no random point told them apart (a tiny difference)
            point = a = b = None
        differences.append(Difference(_index(rshape, k), u, r, point, a, b))
    if numeric:
        shown = ", ".join(str(list(i)) for i in numeric[:6]) + (" ..." if len(numeric) > 6 else "")
        notes.append(
            f"entries {shown} agree at {samples} random points; sympy could not prove them equal"
        )
    method = "numeric" if numeric else "symbolic"
    return Comparison(not differences, tuple(differences), rshape, method, tuple(notes))


def _decide(u: sp.Expr, r: sp.Expr) -> bool | None:
    """True / False when the normal form of ``u - r`` decides it, else None."""
    d = u - r
    if d == 0:
        return True
    try:
        tp = TrigPolynomial(d, max_terms=20000)
    except TooBig:
        return None
    if tp.opaque:
        d2 = sp.simplify(d) if sp.count_ops(d) < 200 else d
        return True if d2 == 0 else None
    return tp.is_zero()
