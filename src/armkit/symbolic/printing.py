"""LaTeX in the notes' notation: ``q_{1}``, ``\\dot{q}_{1}``, ``\\ddot{q}_{1}``,
``\\alpha_{1}``, ``I_{1,xx}``, ``c_{1,x}``, ``m_{1}``."""

from __future__ import annotations

import re
from typing import Any

import sympy as sp

__all__ = ["latex", "latex_name"]

_NAMES = [
    (re.compile(r"qdd(\d+)"), r"\ddot{{q}}_{{{0}}}"),
    (re.compile(r"qd(\d+)"), r"\dot{{q}}_{{{0}}}"),
    (re.compile(r"q(\d+)"), r"q_{{{0}}}"),
    (re.compile(r"tau(\d+)"), r"\tau_{{{0}}}"),
    (re.compile(r"I(\d+)(xx|yy|zz|xy|xz|yz)"), r"I_{{{0},{1}}}"),
    (re.compile(r"Ia(\d+)"), r"I_{{a,{0}}}"),
    (re.compile(r"c(\d+)([xyz])"), r"c_{{{0},{1}}}"),
    (re.compile(r"lc(\d+)"), r"\ell_{{c{0}}}"),
    (re.compile(r"g([xyz])"), r"g_{{{0}}}"),
]


def latex_name(name: str) -> str | None:
    """The LaTeX of one of armkit's symbol names, or None for other names (sympy's own
    rules then apply: ``alpha1`` -> ``\\alpha_{1}``)."""
    for pat, fmt in _NAMES:
        m = pat.fullmatch(name)
        if m:
            return fmt.format(*m.groups())
    if name.endswith("_ddot"):
        return rf"\ddot{{{sp.latex(sp.Symbol(name[:-5]))}}}"
    if name.endswith("_dot"):
        return rf"\dot{{{sp.latex(sp.Symbol(name[:-4]))}}}"
    return None


def _symbol_names(e: Any) -> dict:
    out = {}
    syms = e.free_symbols if isinstance(e, sp.Basic) else set()
    for s in syms:
        got = latex_name(s.name)
        if got is not None:
            out[s] = got
    return out


def latex(expr: Any, **options: Any) -> str:
    """LaTeX of an expression, a matrix (``bmatrix``), or an object with a ``latex()``
    method (equations of motion, a comparison), with armkit's symbol names typeset as the
    notes write them. Other keyword arguments go to ``sympy.latex``."""
    if hasattr(expr, "latex") and callable(expr.latex) and not isinstance(expr, sp.Basic):
        return expr.latex()
    if isinstance(expr, (list, tuple)):
        expr = sp.ImmutableMatrix(expr)
    if isinstance(expr, sp.MatrixBase):
        expr = sp.ImmutableMatrix(expr)
    if not isinstance(expr, sp.Basic):
        from ._numbers import to_expr

        expr = to_expr(expr, "latex")
    names = _symbol_names(expr)
    names.update(options.pop("symbol_names", {}))
    options.setdefault("mat_str", "bmatrix")
    options.setdefault("mat_delim", "")
    return sp.latex(expr, symbol_names=names, **options)
