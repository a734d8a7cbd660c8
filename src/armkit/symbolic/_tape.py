"""A straight-line program of small sympy expressions (the common subexpressions, named).

Every derivation in :mod:`armkit.symbolic` is written onto a :class:`Tape`: each
intermediate quantity (a sine, an entry of a rotation, a Jacobian column, an entry of D)
becomes one line ``x_k = expr`` whose ``expr`` is small and refers to earlier lines, so
nothing grows: the Panda's D, C and g take about 2,000 lines. From the tape come

- the expressions in the joint symbols (:meth:`Tape.full`, lines substituted back, shared
  as one sympy graph: "unsimplified with common subexpressions shared");
- derivatives by forward differentiation line by line (:meth:`Tape.derivatives`), which is
  how the Christoffel symbols and ``g = dP/dq`` are found without differentiating a large
  expression;
- the code of a compiled function (:mod:`armkit.symbolic.lambdify`).

Line symbols are sympy Dummies, so they can never clash with a user's symbols.
"""

from __future__ import annotations

import weakref
from collections.abc import Iterable, Sequence
from typing import Any

import sympy as sp

__all__ = ["Tape", "cse", "free_symbols", "operation_count", "source_tape"]

_TAPES: weakref.WeakSet = weakref.WeakSet()  # the live tapes, for source_tape


def _is_leaf(e: sp.Basic) -> bool:
    return e.is_Atom


class Tape:
    """A list of lines ``(symbol, expr)`` in the order they were written."""

    def __init__(self) -> None:
        self.lines: list[tuple[sp.Dummy, sp.Expr]] = []
        self.defs: dict[sp.Dummy, sp.Expr] = {}
        self._memo: dict[sp.Expr, sp.Dummy] = {}
        self._inputs: dict[sp.Dummy, frozenset] = {}  # line -> the non-line symbols it uses
        self._full: dict[sp.Dummy, sp.Expr] = {}
        self._absorbed: dict[sp.Basic, sp.Expr] = {}
        self._uses: dict[sp.Dummy, list[sp.Dummy]] = {}  # the lines each line refers to
        self._order: dict[sp.Dummy, int] = {}
        self._line_of: dict[int, sp.Dummy] = {}  # id of a written-out line -> the line
        _TAPES.add(self)

    # ------------------------------------------------------------------ writing
    def let(self, e: Any) -> sp.Expr:
        """``e`` as an atom: itself if it is one (a number, a symbol, a number times a
        symbol), else the symbol of a line holding it (one line per distinct expression)."""
        e = sp.sympify(e)
        if _is_leaf(e):
            return e
        if e.is_Mul and len(e.args) == 2 and e.args[0].is_Number:
            return e.args[0] * self.let(e.args[1])
        s = self._memo.get(e)
        if s is not None:
            return s
        s = sp.Dummy(f"x{len(self.lines)}")
        self.lines.append((s, e))
        self.defs[s] = e
        self._memo[e] = s
        inputs: set = set()
        uses = []
        for f in e.free_symbols:
            got = self._inputs.get(f)
            if got is None:
                inputs.add(f)
            else:
                inputs |= got
                uses.append(f)
        self._inputs[s] = frozenset(inputs)
        self._uses[s] = uses
        self._order[s] = len(self.lines)
        return s

    def absorb(self, e: Any) -> sp.Expr:
        """Write any expression onto the tape, one line per distinct subexpression (its
        graph is walked once, and parts met by earlier calls are not walked again, so
        expressions of shared parts stay their true size)."""
        memo = self._absorbed
        root = sp.sympify(e)
        if root.is_Atom:
            return root
        stack: list[tuple[sp.Basic, bool]] = [(root, False)]
        while stack:
            node, done = stack.pop()
            if not done and node in memo:
                continue
            if not _walkable(node):  # a Piecewise, a relation: one line as it is
                memo[node] = self.let(node)
                continue
            if not done:
                stack.append((node, True))
                stack.extend((a, False) for a in node.args if not a.is_Atom and a not in memo)
                continue
            args = [a if a.is_Atom else memo[a] for a in node.args]
            changed = any(x is not y for x, y in zip(args, node.args, strict=True))
            memo[node] = self.let(_rebuild(node, args) if changed else node)
        return memo[root]

    def inputs(self, e: sp.Expr) -> frozenset:
        """The symbols that are not lines which ``e`` depends on."""
        out: set = set()
        for f in sp.sympify(e).free_symbols:
            out |= self._inputs.get(f, {f})
        return frozenset(out)

    # ------------------------------------------------------------------ reading
    def needed(self, outputs: Iterable[sp.Expr]) -> list[tuple[sp.Dummy, sp.Expr]]:
        """The lines the outputs depend on, in tape order (dead lines dropped)."""
        need = self._closure(f for o in outputs for f in sp.sympify(o).free_symbols)
        return [(s, self.defs[s]) for s in sorted(need, key=self._order.__getitem__)]

    def _closure(self, symbols: Iterable[sp.Basic], skip: Any = ()) -> set:
        need: set = set()
        stack = [f for f in symbols if f in self.defs]
        while stack:
            s = stack.pop()
            if s in need or s in skip:
                continue
            need.add(s)
            stack.extend(self._uses[s])
        return need

    def full(self, e: Any) -> sp.Expr:
        """``e`` with every line substituted back: an expression in the tape's inputs
        (joint symbols, parameters), its repeated parts shared. The lines are put together
        as they are, without sympy's evaluation (which would multiply out numbers into
        sums and re-sort them at every level): the result is the derivation, unsimplified."""
        e = sp.sympify(e)
        full = self._full
        todo = self._closure(e.free_symbols, skip=full)
        for s in sorted(todo, key=self._order.__getitem__):
            full[s] = _substitute(self.defs[s], full)
            self._line_of[id(full[s])] = s
        return _substitute(e, full)

    def line_of(self, e: sp.Basic) -> sp.Dummy | None:
        """The line that ``e`` is the written-out form of (:meth:`full`), or None."""
        s = self._line_of.get(id(e))
        return s if s is not None and self._full.get(s) is e else None

    # ------------------------------------------------------------------ derivatives
    def derivatives(
        self, outputs: Sequence[sp.Expr], wrt: Sequence[sp.Symbol]
    ) -> list[list[sp.Expr]]:
        """``d outputs[a] / d wrt[b]`` as tape expressions, by forward differentiation
        line by line: ``dx/dv = sum_f (d expr / d f) (df/dv)`` over the symbols ``f`` of the
        line. Each line's partial derivatives are taken once, on its small expression."""
        wrt = list(wrt)
        index = {v: b for b, v in enumerate(wrt)}
        # which of the wrt variables each line depends on, as a bit mask
        mask: dict[sp.Basic, int] = {v: 1 << b for v, b in index.items()}
        dline: dict[tuple[sp.Expr, int], sp.Expr] = {}
        for v, b in index.items():
            dline[(v, b)] = sp.S.One

        def mask_of(expr: sp.Expr) -> int:
            m = 0
            for f in expr.free_symbols:
                m |= mask.get(f, 0)
            return m

        def deriv_of(expr: sp.Expr, m: int) -> dict[int, sp.Expr]:
            fs = {f for f in expr.free_symbols if mask.get(f, 0)}
            parts = gradient(expr, fs)
            out = {}
            for b in range(len(wrt)):
                if not m >> b & 1:
                    continue
                terms = []
                for f, pf in parts.items():
                    df = dline.get((f, b))
                    if df is not None and pf != 0:
                        terms.append(pf if df == 1 else pf * df)
                out[b] = self.let(sp.Add(*terms)) if terms else sp.S.Zero
            return out

        for s, x in self.needed(outputs):
            m = mask_of(x)
            if not m:
                continue
            mask[s] = m
            for b, d in deriv_of(x, m).items():
                if d != 0:
                    dline[(s, b)] = d
        result = []
        for o in outputs:
            o = sp.sympify(o)
            if o in self.defs or o in index:
                result.append([dline.get((o, b), sp.S.Zero) for b in range(len(wrt))])
            else:
                d = deriv_of(o, mask_of(o))
                result.append([d.get(b, sp.S.Zero) for b in range(len(wrt))])
        return result

    def _dep(self, e: sp.Expr, index: dict) -> list[int]:
        return sorted(index[v] for v in self.inputs(e) if v in index)


def _walkable(node: sp.Basic) -> bool:
    """Sums, products, powers and functions of expressions: nodes a tape takes apart."""
    if node.is_Add or node.is_Mul or node.is_Pow:
        return True
    return isinstance(node, sp.Function) and all(isinstance(a, sp.Expr) for a in node.args)


def _rebuild(node: sp.Basic, args: list) -> sp.Basic:
    """``node`` with new arguments (symbols for its parts), without sympy's evaluation:
    the node was canonical already, and re-sorting a sum of hundreds of terms is slow."""
    if node.is_Add or node.is_Mul or node.is_Pow or isinstance(node, sp.Function):
        return node.func(*args, evaluate=False)
    return node.func(*args)


def _substitute(e: sp.Basic, mapping: dict) -> sp.Basic:
    """``e`` (a small expression) with the symbols in ``mapping`` replaced, unevaluated."""
    got = mapping.get(e)
    if got is not None:
        return got
    if e.is_Atom:
        return e
    args = [_substitute(a, mapping) for a in e.args]
    if all(x is y for x, y in zip(args, e.args, strict=True)):
        return e
    return _rebuild(e, args)


def gradient(e: sp.Expr, fs: set) -> dict[sp.Basic, sp.Expr]:
    """``{f: de/df}`` for the symbols ``fs`` of a small expression, in one walk (sum,
    product and chain rules; sympy's ``diff`` for other functions)."""
    terms: dict[sp.Basic, list[sp.Expr]] = {}

    def walk(x: sp.Expr, scale: sp.Expr) -> None:
        # add scale * dx/df to terms[f] for every f
        if x.is_Symbol:
            if x in fs:
                terms.setdefault(x, []).append(scale)
            return
        if x.is_Atom:
            return
        if x.is_Add:
            for a in x.args:
                walk(a, scale)
            return
        if x.is_Mul:
            args = x.args
            for i, a in enumerate(args):
                if not a.is_number:
                    walk(a, scale * sp.Mul(*args[:i], *args[i + 1 :]))
            return
        if x.is_Pow and x.args[1].is_Number:
            b, k = x.args
            walk(b, scale * k * b ** (k - 1))
            return
        if isinstance(x, sp.sin):
            walk(x.args[0], scale * sp.cos(x.args[0]))
            return
        if isinstance(x, sp.cos):
            walk(x.args[0], -scale * sp.sin(x.args[0]))
            return
        for f in x.free_symbols & fs:
            terms.setdefault(f, []).append(scale * x.diff(f))

    walk(e, sp.S.One)
    return {f: sp.Add(*t) for f, t in terms.items()}


def partial(e: sp.Expr, f: sp.Symbol) -> sp.Expr:
    """``de/df`` for the small expressions of a tape: sums, products, integer powers,
    sines and cosines by the rules (no Derivative objects); anything else by sympy."""
    if e == f:
        return sp.S.One
    if e.is_Atom:
        return sp.S.Zero
    if e.is_Add:
        return sp.Add(*[partial(a, f) for a in e.args if a.has(f)])
    if e.is_Mul:
        args = e.args
        terms = []
        for i, a in enumerate(args):
            if a.has(f):
                da = partial(a, f)
                if da != 0:
                    terms.append(sp.Mul(*args[:i], da, *args[i + 1 :]))
        return sp.Add(*terms)
    if e.is_Pow and e.args[1].is_Number:
        b, k = e.args
        return k * b ** (k - 1) * partial(b, f)
    if isinstance(e, sp.sin):
        return sp.cos(e.args[0]) * partial(e.args[0], f)
    if isinstance(e, sp.cos):
        return -sp.sin(e.args[0]) * partial(e.args[0], f)
    return e.diff(f)


def cse(
    exprs: Sequence[Any], prefix: str = "x"
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[Any]]:
    """``(replacements, reduced)`` as ``sympy.cse`` returns them: each subexpression that
    occurs more than once in the expressions' graph becomes a symbol ``x0, x1, ...``
    (one walk, so it stays fast on the large shared expressions of a 7-joint arm; it finds
    repeated subtrees, not sympy's reorderings of sums and products). Matrices keep their
    shape."""
    items = []
    for e in exprs:
        if isinstance(e, sp.MatrixBase):
            items.extend(e)
        else:
            items.append(sp.sympify(e))
    # count the occurrences of each node as an argument of distinct nodes (and as output)
    uses: dict[sp.Basic, int] = {}
    order: list[sp.Basic] = []
    seen: set = set()
    stack: list[tuple[sp.Basic, bool]] = [(e, False) for e in reversed(items)]
    for e in items:
        uses[e] = uses.get(e, 0) + 1
    while stack:
        node, done = stack.pop()
        if done:
            order.append(node)
            continue
        if node in seen or node.is_Atom:
            continue
        seen.add(node)
        stack.append((node, True))
        for a in node.args:
            if not a.is_Atom:
                uses[a] = uses.get(a, 0) + 1
                if a not in seen:
                    stack.append((a, False))
    repl: list[tuple[sp.Symbol, sp.Expr]] = []
    new: dict[sp.Basic, sp.Expr] = {}
    used = {s.name for s in free_symbols(*items)}
    counter = 0
    for node in order:  # children before parents
        args = [new.get(a, a) for a in node.args]
        rebuilt = (
            node.func(*args)
            if any(x is not y for x, y in zip(args, node.args, strict=True))
            else node
        )
        if uses.get(node, 0) >= 2 and not (
            rebuilt.is_Mul
            and len(rebuilt.args) == 2
            and rebuilt.args[0] == -1
            and rebuilt.args[1].is_Atom
        ):
            while f"{prefix}{counter}" in used:
                counter += 1
            s = sp.Symbol(f"{prefix}{counter}", real=True)
            counter += 1
            repl.append((s, rebuilt))
            new[node] = s
        else:
            new[node] = rebuilt
    reduced = []
    it = iter([new.get(e, e) for e in items])
    for e in exprs:
        if isinstance(e, sp.MatrixBase):
            reduced.append(sp.ImmutableMatrix(e.rows, e.cols, [next(it) for _ in range(len(e))]))
        else:
            reduced.append(next(it))
    return repl, reduced


def free_symbols(*exprs: Any) -> set:
    """The free symbols of expressions (or matrices of them), found in one walk over their
    graph: sympy's ``free_symbols`` walks every path of a graph of shared parts, which for
    a 7-joint arm's C is exponentially many."""
    out: set = set()
    seen: set = set()
    stack: list = []
    for e in exprs:
        if isinstance(e, sp.MatrixBase):
            stack.extend(e)
        elif isinstance(e, sp.NDimArray):
            stack.extend(array_items(e))
        else:
            stack.append(sp.sympify(e))
    while stack:
        node = stack.pop()
        if node in seen:
            continue
        seen.add(node)
        if node.is_Symbol:
            out.add(node)
        elif not node.is_Atom:
            stack.extend(node.args)
    return out


def operation_count(exprs: Iterable[Any]) -> int:
    """The operations of expressions written out as trees (an n-term sum is n - 1
    additions, a function call one), counted in one walk over their graph."""
    memo: dict[sp.Basic, int] = {}
    total = 0
    for root in exprs:
        stack: list[tuple[sp.Basic, bool]] = [(sp.sympify(root), False)]
        while stack:
            node, done = stack.pop()
            if node in memo:
                continue
            if node.is_Atom:
                memo[node] = 0
                continue
            if not done:
                stack.append((node, True))
                stack.extend((a, False) for a in node.args if a not in memo)
                continue
            own = len(node.args) - 1 if (node.is_Add or node.is_Mul) else 1
            memo[node] = own + sum(memo[a] for a in node.args)
        total += memo[sp.sympify(root)]
    return total


def array_items(a: sp.NDimArray) -> list[sp.Expr]:
    """The entries of a sympy N-dimensional array in row-major order (iterating over an
    array gives its sub-arrays)."""
    return list(sp.flatten(a.tolist())) if a.rank() else [a[()]]


def source_tape(exprs: Sequence[sp.Basic]) -> tuple[Tape, list[sp.Expr]] | None:
    """The tape the expressions were written out from (:meth:`Tape.full`), and each as an
    expression of its lines, when they all come from one tape (as a robot's results do);
    None otherwise. Compiling that tape is quicker than taking the written-out expressions
    apart again, and gives the same lines."""
    tape: Tape | None = None

    def as_line(e: sp.Basic) -> sp.Basic | None:
        nonlocal tape
        if e.is_Atom or e.is_number:
            return e
        for t in [tape] if tape is not None else list(_TAPES):
            s = t.line_of(e)
            if s is not None:
                tape = t
                return s
        return None

    out = []
    for e in exprs:
        got = as_line(e)
        if got is None and (e.is_Add or e.is_Mul):  # -x, 2*x, x/2 of a line
            args = [as_line(a) for a in e.args]
            got = None if any(a is None for a in args) else e.func(*args)
        if got is None:
            return None
        out.append(got)
    return (tape, out) if tape is not None else None
