"""Numbers and user input for :mod:`armkit.symbolic`.

- :func:`exact`: a robot's float as a sympy number, exact where it is a simple one
  (``pi/2``, ``0.5``, ``1/12``, ``17/48``, ``sqrt(2)/2``) and a ``Float`` otherwise.
- :func:`to_expr`: a user's entry (number, sympy expression, or formula as text) as a real
  sympy expression, or an :class:`armkit.InputError` that names where it was and what was
  expected. Text is read by a restricted parser (numbers, names, ``+ - * / **``, a few
  functions); nothing is passed to ``eval``.
"""

from __future__ import annotations

import ast
import math
import re
import warnings
from collections.abc import Iterable
from fractions import Fraction
from typing import Any

import numpy as np
import sympy as sp

from ..errors import InputError

__all__ = ["exact", "exact_matrix", "joint_name_clash", "parse", "to_expr", "to_symbols"]

_EPS = 2.0**-52
_SQRT2, _SQRT3 = math.sqrt(2.0), math.sqrt(3.0)
# (float value, sympy value, largest denominator, largest |numerator|)
_IRRATIONALS = (
    (math.pi, sp.pi, 360, 4 * 360),  # angles: any whole or half degree, up to +-4 pi
    (_SQRT2, sp.sqrt(2), 12, 24),  # entries of rotations by multiples of 45 degrees
    (_SQRT3, sp.sqrt(3), 12, 24),  # ... and of 30 degrees
)


def _smooth(q: int) -> bool:
    """True when q has no prime factors but 2 and 3 (the denominators of 1/2, 1/12, 17/48)."""
    for p in (2, 3):
        while q % p == 0:
            q //= p
    return q == 1


def exact(x: float, ulps: float = 0.0) -> sp.Expr:
    """The sympy number for ``x``: exact where ``x`` is a simple number, else a ``Float``.

    Simple means: an integer; ``p/q`` with ``q <= 1000`` made of 2s and 3s (``0.5``,
    ``1/12``, ``17/48``: what arithmetic like ``4.25/12`` in a robot file gives); a multiple
    ``p/q pi`` with ``q <= 360`` (angles, also when converted from degrees); ``p/q sqrt(2)``
    or ``p/q sqrt(3)`` with ``q <= 12`` (entries of rotations by multiples of 30 and 45
    degrees). Rationals must match ``x`` to the last bit unless ``ulps`` allows that many
    units in the last place (for the entries of transforms, which carry rounding); the
    irrational forms are allowed 2 units (``radians(170)`` is not bit-for-bit
    ``17 pi / 18``). Other numbers (``0.4318``, ``9.81``) stay floats, as written.
    """
    x = float(x)
    if not math.isfinite(x):
        raise InputError(f"expected a finite number; got {x}")
    if x == 0.0 or abs(x) <= ulps * _EPS:
        return sp.S.Zero
    tol = ulps * math.ulp(x)
    r = round(x)
    if abs(x - r) <= tol and abs(r) < 2**53:
        return sp.Integer(int(r))
    f = Fraction(x).limit_denominator(1000)
    if _smooth(f.denominator) and abs(f.numerator / f.denominator - x) <= tol:
        return sp.Rational(f.numerator, f.denominator)
    for value, symbol, den, num in _IRRATIONALS:
        f = Fraction(x / value).limit_denominator(den)
        if f and abs(f.numerator) <= num:
            if abs(f.numerator * value / f.denominator - x) <= max(tol, 2 * math.ulp(x)):
                return sp.Rational(f.numerator, f.denominator) * symbol
    return sp.Float(x)


def exact_matrix(M: Any, ulps: float = 0.0) -> sp.ImmutableMatrix:
    """A float matrix (a transform, an inertia tensor) with each entry through :func:`exact`."""
    A = np.asarray(M, dtype=float)
    rows = A.reshape(A.shape[0], -1) if A.ndim == 2 else A.reshape(-1, 1)
    return sp.ImmutableMatrix([[exact(v, ulps) for v in row] for row in rows])


# ----------------------------------------------------------------------- user input
_FUNCTIONS = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "sqrt": sp.sqrt,
    "exp": sp.exp,
    "log": sp.log,
    "asin": sp.asin,
    "acos": sp.acos,
    "atan": sp.atan,
    "atan2": sp.atan2,
    "abs": sp.Abs,
}
_CONSTANTS = {"pi": sp.pi}
_BINARY = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}


def parse(text: str, where: str) -> sp.Expr:
    """A formula written as text, ``"l1 + 0.5*cos(theta)"``, as a sympy expression.

    Allowed: numbers, names (real symbols; ``pi``), ``+ - * / **``, parentheses and the
    functions sin, cos, tan, sqrt, exp, log, asin, acos, atan, atan2, abs. Anything else is
    an InputError naming ``where``.
    """
    if len(text) > 2000:
        raise InputError(f"{where}: formula too long ({len(text)} characters)")
    try:
        with warnings.catch_warnings():  # "invalid decimal literal" and the like: ours to say
            warnings.simplefilter("ignore", SyntaxWarning)
            tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise InputError(f"{where}: not a formula: {text!r}") from None

    def bad(node: ast.AST) -> InputError:
        what = ast.unparse(node) if hasattr(ast, "unparse") else type(node).__name__
        return InputError(
            f"{where}: cannot read {what!r} in {text!r} (allowed: numbers, names, "
            "+ - * / **, parentheses and sin, cos, tan, sqrt, exp, log, asin, acos, atan, "
            "atan2, abs)"
        )

    def ev(node: ast.AST) -> sp.Expr:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and type(node.value) in (int, float):
            v = node.value
            return sp.Integer(v) if isinstance(v, int) else exact(v)
        if isinstance(node, ast.Name):
            if node.id in _CONSTANTS:
                return _CONSTANTS[node.id]
            if node.id in _FUNCTIONS:
                raise bad(node)
            return sp.Symbol(node.id, real=True)
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            left, right = ev(node.left), ev(node.right)
            if isinstance(node.op, ast.Pow) and right.is_Number and abs(right) > 64:
                raise InputError(f"{where}: exponent too large in {text!r}")
            if isinstance(node.op, ast.Div) and right == 0:
                raise InputError(f"{where}: division by zero in {text!r}")
            return _BINARY[type(node.op)](left, right)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = ev(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in _FUNCTIONS
            and not node.keywords
        ):
            return _FUNCTIONS[node.func.id](*[ev(a) for a in node.args])
        raise bad(node)

    try:
        return ev(tree)
    except (TypeError, ValueError) as e:  # e.g. a function given the wrong number of args
        if isinstance(e, InputError):
            raise
        raise InputError(f"{where}: cannot read {text!r}: {e}") from None
    except RecursionError:
        raise InputError(f"{where}: formula nested too deeply") from None


def to_expr(x: Any, where: str) -> sp.Expr:
    """A real scalar sympy expression from a number, a sympy expression or text.

    Raises InputError naming ``where`` for anything else (a list, a matrix, a relation, a
    boolean, a complex or infinite value, an object sympy cannot read).
    """
    if isinstance(x, (bool, np.bool_)):
        raise InputError(f"{where}: expected a number or an expression; got {x!r}")
    if isinstance(x, (int, np.integer)):
        return sp.Integer(int(x))
    if isinstance(x, Fraction):
        return sp.Rational(x.numerator, x.denominator)
    if isinstance(x, (float, np.floating)):
        if not math.isfinite(float(x)):
            raise InputError(f"{where}: expected a finite number; got {float(x)}")
        return exact(float(x))
    if isinstance(x, str):
        e = parse(x, where)
    elif isinstance(x, sp.Basic):
        e = x
    elif callable(getattr(type(x), "_sympy_", None)):  # an object that stands for one
        e = x._sympy_()
    else:
        raise InputError(
            f"{where}: expected a number, a sympy expression or a formula as text; got "
            f"{type(x).__name__} {_short(x)}"
        )
    if not isinstance(e, sp.Expr) or isinstance(e, sp.MatrixBase) or e.is_Matrix:
        raise InputError(
            f"{where}: expected a scalar expression; got {type(e).__name__} {_short(e)}"
        )
    atoms = _atoms(e)
    if atoms & {sp.nan, sp.zoo, sp.oo, -sp.oo}:
        raise InputError(f"{where}: expected a finite expression; got {_short(e)}")
    if sp.I in atoms:
        raise InputError(f"{where}: expected a real expression; got {_short(e)}")
    return e


def _atoms(e: sp.Basic) -> set:
    """The atoms of an expression, in one walk over its graph (``has`` walks every path
    of a graph of shared parts)."""
    out: set = set()
    seen: set = set()
    stack = [e]
    while stack:
        node = stack.pop()
        if node.is_Atom:
            out.add(node)
        elif node not in seen:
            seen.add(node)
            stack.extend(node.args)
    return out


def to_symbols(xs: Any, where: str) -> tuple[sp.Symbol, ...]:
    """A sequence of distinct sympy Symbols (text names become real symbols)."""
    if isinstance(xs, (sp.Symbol, str)):
        xs = [xs]
    if isinstance(xs, sp.MatrixBase):
        xs = list(xs)
    if not isinstance(xs, Iterable):
        raise InputError(f"{where}: expected a list of sympy symbols; got {_short(xs)}")
    out = []
    for i, s in enumerate(xs):
        if isinstance(s, str):
            if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", s):
                raise InputError(f"{where}[{i}]: {s!r} is not a symbol name")
            s = sp.Symbol(s, real=True)
        if not isinstance(s, sp.Symbol):
            raise InputError(
                f"{where}[{i}]: expected a sympy Symbol; got {type(s).__name__} {_short(s)}"
            )
        out.append(s)
    if not out:
        raise InputError(f"{where}: expected at least one symbol; got none")
    dup = sorted({s.name for s in out if out.count(s) > 1})
    if dup:
        raise InputError(f"{where}: each symbol may appear once; repeated: {dup}")
    return tuple(out)


_JOINT_NAME = re.compile(r"(q|qd|qdd)[1-9][0-9]*")


def joint_name_clash(e: sp.Basic) -> list[str]:
    """Names of the free symbols of ``e`` that look like armkit's joint symbols."""
    return sorted({s.name for s in e.free_symbols if _JOINT_NAME.fullmatch(s.name)})


def _short(x: Any) -> str:
    s = repr(x)
    return s if len(s) <= 60 else s[:57] + "..."
