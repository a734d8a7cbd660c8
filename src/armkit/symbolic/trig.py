"""Simplification to textbook forms, structurally first.

A robot's formulas are polynomials in the sines and cosines of its joint angles (and of
any symbolic angles), with coefficients in its other parameters. :func:`simplify` works on
that structure before anything general:

1. **Normal form.** The expression is expanded into a polynomial in ``s_i = sin(u_i)``,
   ``c_i = cos(u_i)`` and the other symbols (angle sums are opened by the addition
   formulas; ``u_i`` is the angle, or ``q/2`` when half angles occur), and reduced by
   ``s_i^2 = 1 - c_i^2``. This form is canonical: two such expressions are equal exactly
   when their normal forms are, which is how :func:`armkit.symbolic.compare` decides.
2. **Candidates.** From the normal form: the polynomial reduced either way
   (``s^2 -> 1 - c^2`` or ``c^2 -> 1 - s^2``), its sum-of-angles (Fourier) form
   (``c1 c2 - s1 s2 -> cos(q1 + q2)``), its factorisation (``-5 (5 cos q3 + 9) sin q3``),
   each with coefficients factored and, for a robot, terms collected on the link masses
   (``m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2)``). The candidate with the fewest operations
   wins.
3. **Fallback.** An expression that is not such a polynomial (a square root of a joint
   angle, a division by one) goes to sympy's own ``simplify``, stopped at the time budget.

Each entry has a time budget and a size limit (the number of terms of its expanded form);
an entry over the limit is returned as it was, its repeated parts shared. Floating-point
coefficients smaller than ``1e-13`` of the largest in an entry are rounding left over
from cancellations and are dropped.
"""

from __future__ import annotations

import functools
import math
import signal
import threading
import time
from collections import defaultdict
from collections.abc import Iterable, Sequence
from fractions import Fraction
from typing import Any

import sympy as sp
from sympy.polys.domains import EX, QQ, RR
from sympy.polys.rings import ring

from ..errors import InputError
from ._tape import array_items

__all__ = ["TrigPolynomial", "normal_form", "simplify", "simplify_matrix"]

MAX_TERMS = 2000  # "auto": entries whose expanded form is larger stay as derived
BUDGET = 2.0  # seconds per entry
CHOP = 1e-13
MANY_FLOATS = 16  # more distinct float coefficients than this: arithmetic in floats
FACTOR_GENERATORS = 12  # factor only polynomials in this many symbols, floats, sin, cos


class TooBig(Exception):
    """The expanded form would exceed the term limit."""


class TrigPolynomial:
    """An expression as a polynomial in sines, cosines and other symbols (see the module
    docstring). ``poly`` is a sympy ``PolyElement``; ``angles`` the angle units ``u_v``;
    ``exact`` is False when a coefficient is a float (then the form is canonical only up to
    rounding)."""

    def __init__(self, expr: sp.Expr, max_terms: int = MAX_TERMS) -> None:
        self.expr = expr
        self.max_terms = max_terms
        self._build(expr)

    # ---------------------------------------------------------------- structure
    def _scan(self, expr: sp.Expr) -> None:
        """One walk over the expression's graph: the sines and cosines of linear
        arguments (``sum k_v v + c``, rational ``k_v``), the opaque parts (anything else
        that is not a polynomial operation: a square root, a division by a symbol, another
        function) and the numbers that become coefficients, which choose the domain."""
        self._linear: dict[sp.Basic, tuple[dict, sp.Expr]] = {}
        self.opaque: dict[sp.Basic, sp.Dummy] = {}
        den: dict[sp.Symbol, int] = {}
        coefficients: list[sp.Expr] = []
        symbols: set = set()
        stack = [expr]
        seen: set = set()
        while stack:
            node = stack.pop()
            if node in seen:
                continue
            seen.add(node)
            if node.is_number:
                coefficients.append(node)
            elif node.is_Symbol:
                symbols.add(node)
            elif node.is_Add or node.is_Mul:
                stack.extend(node.args)
            elif node.is_Pow and node.args[1].is_Integer and node.args[1] >= 0:
                stack.append(node.args[0])
            elif isinstance(node, (sp.sin, sp.cos)) and _linear(node.args[0]) is not None:
                lin = _linear(node.args[0])
                self._linear[node.args[0]] = lin
                symbols |= set(lin[0])
                for v, k in lin[0].items():
                    den[v] = math.lcm(den.get(v, 1), int(k.q))
                if lin[1] != 0:
                    coefficients += [sp.cos(lin[1]), sp.sin(lin[1])]
            else:
                self.opaque[node] = sp.Dummy("w")
        self.symbols = symbols
        self.den = den
        self.units = {v: (v / d if d != 1 else v) for v, d in den.items()}
        self.order = sorted(den, key=lambda s: s.name)
        self.S = {v: sp.Dummy(f"s_{v.name}") for v in self.order}
        self.C = {v: sp.Dummy(f"c_{v.name}") for v in self.order}
        floats = any(c.has(sp.Float) for c in coefficients)
        irrational = any(not c.is_Rational and not isinstance(c, sp.Float) for c in coefficients)
        # Floats are taken at their exact binary value (a rational), so that arithmetic is
        # exact and fast; coefficients with large denominators become floats again on the
        # way out, while 5/3 beside 9.81 stays 5/3.
        # ... unless there are many of them (a random arm's), whose exact products grow
        # into huge rationals: then floating point (RR), rounding dropped by the chop below.
        many = len({c for c in coefficients if isinstance(c, sp.Float)}) > MANY_FLOATS
        self.domain = EX if irrational else (RR if many else QQ)
        self.exact = not floats

    def _build(self, expr: sp.Expr) -> None:
        self._scan(expr)
        # every symbol is also a generator of its own (it may appear outside trig functions)
        self.plain = sorted(self.symbols, key=lambda s: s.name)
        gens = (
            [self.S[v] for v in self.order]
            + [self.C[v] for v in self.order]
            + self.plain
            + list(self.opaque.values())
        )
        self.ring, *self.gens = ring(gens or [sp.Dummy()], self.domain)
        self.gen_of = dict(zip(gens, self.gens, strict=False))
        self.nangle = len(self.order)
        self._memo: dict[sp.Basic, Any] = {}
        self._trig_memo: dict[tuple, tuple] = {}
        self.poly = self._convert(expr)

    # ---------------------------------------------------------------- conversion
    def _convert(self, expr: sp.Expr) -> Any:
        R, memo = self.ring, self._memo
        stack: list[tuple[sp.Basic, bool]] = [(expr, False)]
        while stack:
            node, done = stack.pop()
            if node in memo:
                continue
            if node in self.opaque:
                memo[node] = self.gen_of[self.opaque[node]]
                continue
            if node.is_Symbol:
                memo[node] = self.gen_of[node]
                continue
            if node.is_number:
                memo[node] = R(self._number(node))
                continue
            if isinstance(node, (sp.sin, sp.cos)):
                re, im = self._exp_i(node.args[0])
                memo[node] = re if isinstance(node, sp.cos) else im
                continue
            if not done:
                stack.append((node, True))
                stack.extend((a, False) for a in node.args if a not in memo)
                continue
            if node.is_Add:
                acc = R.zero
                for a in node.args:
                    acc += memo[a]
                memo[node] = self._check(acc)
            elif node.is_Mul:
                acc = R.one
                for a in node.args:
                    acc = self._product(acc, memo[a])
                memo[node] = acc
            elif node.is_Pow:
                base, e = memo[node.args[0]], int(node.args[1])
                acc = R.one
                for _ in range(e):
                    acc = self._product(acc, base)
                memo[node] = acc
            else:  # pragma: no cover - every other node is opaque
                raise TooBig
        return memo[expr]

    def _number(self, x: sp.Expr) -> Any:
        if self.domain is QQ and isinstance(x, sp.Float):
            f = Fraction(float(x))
            return QQ(f.numerator, f.denominator)
        return self.domain.from_sympy(x)

    def _check(self, p: Any) -> Any:
        if len(p) > self.max_terms:
            raise TooBig
        return p

    def _product(self, a: Any, b: Any) -> Any:
        """``a * b`` reduced (sines of degree <= 1), within the term limit: reducing after
        every product keeps the intermediate polynomials near their final size."""
        if len(a) * len(b) > 50 * self.max_terms:
            raise TooBig
        return self._reduce(self._check(a * b))

    def _exp_i(self, arg: sp.Expr) -> tuple[Any, Any]:
        """``(cos(arg), sin(arg))`` as polynomials, from the addition formulas."""
        coeffs, const = self._linear[arg]
        key = (tuple(sorted((v.name, k) for v, k in coeffs.items())), const)
        got = self._trig_memo.get(key)
        if got is not None:
            return got
        R = self.ring
        re, im = R.one, R.zero
        for v, k in sorted(coeffs.items(), key=lambda t: t[0].name):
            m = int(k * self.den[v])
            c, s = self._multiple(v, abs(m))
            if m < 0:
                s = -s
            re, im = (
                self._product(re, c) - self._product(im, s),
                self._product(re, s) + self._product(im, c),
            )
        if const != 0:
            c0 = R(self._number(sp.cos(const)))
            s0 = R(self._number(sp.sin(const)))
            re, im = self._reduce(re * c0 - im * s0), self._reduce(re * s0 + im * c0)
        self._trig_memo[key] = (re, im)
        return re, im

    def _multiple(self, v: sp.Symbol, m: int) -> tuple[Any, Any]:
        """``cos(m u)``, ``sin(m u)`` from ``(c + i s)^m``."""
        C, S = self.gen_of[self.C[v]], self.gen_of[self.S[v]]
        re, im = self.ring.zero, self.ring.zero
        for j in range(m + 1):
            term = math.comb(m, j) * C ** (m - j) * S**j
            # i^j: 1, i, -1, -i
            if j % 4 == 0:
                re += term
            elif j % 4 == 1:
                im += term
            elif j % 4 == 2:
                re -= term
            else:
                im -= term
        return re, im

    # ---------------------------------------------------------------- normal forms
    def reduced(self, prefer: str = "s") -> Any:
        """The polynomial with ``s^2 -> 1 - c^2`` (``prefer="s"``: sines of degree <= 1,
        the form kept throughout) or ``c^2 -> 1 - s^2`` (``"c"``), for every angle."""
        if prefer == "s":
            return self._chop(self.poly)
        return self._chop(self._reduce(self.poly, "c"))

    def _reduce(self, p: Any, prefer: str = "s") -> Any:
        """Rewrite ``x^2 = 1 - y^2`` (x the sine for ``"s"``, the cosine for ``"c"``) in
        every monomial where x has degree 2 or more."""
        n = self.nangle
        if not n:
            return p
        lo = 0 if prefer == "s" else n
        hi = lo + n
        if not any(e >= 2 for monom in p for e in monom[lo:hi]):
            return p
        dom = self.domain
        out: dict = {}
        for monom, coeff in p.items():
            todo = [(monom, coeff)]
            for a in range(lo, hi):
                other = a + n if prefer == "s" else a - n
                nxt = []
                for m, c in todo:
                    e = m[a]
                    if e < 2:
                        nxt.append((m, c))
                        continue
                    k, r = divmod(e, 2)
                    for j in range(k + 1):  # x^e = x^r (1 - y^2)^k
                        mm = list(m)
                        mm[a] = r
                        mm[other] += 2 * j
                        nxt.append((tuple(mm), c * dom.convert(math.comb(k, j) * (-1) ** j)))
                todo = nxt
            for m, c in todo:
                out[m] = out[m] + c if m in out else c
        return self._check(self.ring.from_dict({m: c for m, c in out.items() if c}))

    def _chop(self, p: Any) -> Any:
        """Drop coefficients below CHOP times the largest one when floats were involved
        (what is left of cancellations in their rounding)."""
        if self.exact or not p:
            return p
        return self.ring.from_dict(_chopped(dict(p), self.domain))

    def is_zero(self) -> bool | None:
        """True / False when the normal form decides it (exact coefficients), None when a
        float coefficient leaves it to rounding."""
        p = self.reduced("s")
        if not p:
            return True
        return False if self.exact else None

    # ---------------------------------------------------------------- back to sympy
    def _trig(self, v: sp.Symbol, sexp: int, cexp: int) -> sp.Expr:
        u = self.units[v]
        return sp.sin(u) ** sexp * sp.cos(u) ** cexp

    def _plain_expr(self, terms: dict) -> sp.Expr:
        """A polynomial in the non-angle generators (dict monom -> coeff) as sympy."""
        if not terms:
            return sp.S.Zero
        p = self.ring.from_dict(terms)
        e = p.as_expr()
        if not self.exact:  # a coefficient from floats: a float again (15 digits)
            big = {r: sp.Float(r, 15) for r in e.atoms(sp.Rational) if r.q > 10**4}
            if big:
                e = e.xreplace(big)
        return e.xreplace({d: node for node, d in self.opaque.items()})

    def grouped(self, p: Any) -> sp.Expr:
        """The polynomial as products of sines and cosines, each coefficient factored."""
        return self.series(p, [(v,) for v in self.order])

    def fourier(self, p: Any) -> sp.Expr:
        """The polynomial as ``sum_k A_k cos(k.u) + B_k sin(k.u)`` (sums of angles)."""
        return self.series(p, [tuple(self.order)] if self.order else [])

    def series(self, p: Any, groups: Sequence[tuple[sp.Symbol, ...]]) -> sp.Expr:
        """The polynomial with the angles of each group of two or more combined into sums
        (``cos(q2 + q3)``: the angles of parallel joint axes add) and the others kept as
        powers of their sine and cosine; coefficients factored."""
        n = self.nangle
        pos = {v: a for a, v in enumerate(self.order)}
        groups = [tuple(v for v in g if v in pos) for g in groups]
        groups = [g for g in groups if g]
        rest = [v for v in self.order if not any(v in g for g in groups)]
        groups += [(v,) for v in rest]
        dom = self.domain
        acc: dict[tuple, dict] = defaultdict(lambda: defaultdict(lambda: dom.zero))
        conv: dict[Fraction, Any] = {}
        limit = 2 * len(p) + 8

        def d(f: Fraction) -> Any:
            got = conv.get(f)
            if got is None:
                got = conv[f] = dom.convert(sp.Rational(f.numerator, f.denominator))
            return got

        for monom, coeff in p.items():
            plain = (0,) * (2 * n) + monom[2 * n :]
            basis: dict[tuple, Fraction] = {(): Fraction(1)}
            for g in groups:
                exps = tuple((monom[pos[v]], monom[n + pos[v]]) for v in g)
                part = _real_series(exps) if len(g) > 1 else {("m", *exps[0]): Fraction(1)}
                basis = {(*k1, k2): c1 * c2 for k1, c1 in basis.items() for k2, c2 in part.items()}
            for key, c in basis.items():
                acc[key][plain] += coeff * d(c)
            if len(acc) > limit:
                raise TooBig  # more trig terms than the polynomial: not a simpler form
        if not self.exact:
            big = max(
                (
                    abs(float(dom.to_sympy(c)))
                    for t in acc.values()
                    for c in t.values()
                    if dom.to_sympy(c).is_number
                ),
                default=0.0,
            )
            for key in acc:
                acc[key] = _chopped(acc[key], dom, big)
        out = []
        for key in sorted(acc, key=str):
            terms = _clean(acc[key])
            if not terms:
                continue
            trig = sp.Mul(*[self._basis(g, b) for g, b in zip(groups, key, strict=True)])
            out.append(_nice(self._plain_expr(terms)) * trig)
        return sp.Add(*out)

    def _basis(self, g: tuple[sp.Symbol, ...], b: tuple) -> sp.Expr:
        if b[0] == "m":
            return self._trig(g[0], b[1], b[2])
        if b[0] == "1":
            return sp.S.One
        angle = sp.Add(*[x * self.units[v] for x, v in zip(b[1], g, strict=True)])
        return sp.cos(angle) if b[0] == "c" else sp.sin(angle)


_SERIES: dict[tuple, dict] = {}


def _real_series(exps: tuple[tuple[int, int], ...]) -> dict[tuple, Fraction]:
    """``prod_v s_v^a c_v^b`` as a real Fourier series over the group's angles:
    ``{("c", k): A_k, ("s", k): B_k, ("1",): A_0}`` with ``k`` the integer multiples (first
    nonzero entry positive)."""
    got = _SERIES.get(exps)
    if got is not None:
        return got
    terms: dict[tuple, tuple[Fraction, Fraction]] = {(): (Fraction(1), Fraction(0))}
    for a, b in exps:
        table = _laurent(a, b)
        new: dict[tuple, tuple[Fraction, Fraction]] = {}
        for k1, (r1, i1) in terms.items():
            for k2, (r2, i2) in table.items():
                key = (*k1, k2)
                r, i = new.get(key, (Fraction(0), Fraction(0)))
                new[key] = (r + r1 * r2 - i1 * i2, i + r1 * i2 + i1 * r2)
        terms = new
    out: dict[tuple, Fraction] = {}
    zero = (Fraction(0), Fraction(0))
    for k, (r, i) in terms.items():
        if all(x == 0 for x in k):
            if r:
                out[("1",)] = r
            continue
        first = next(x for x in k if x != 0)
        if first < 0:
            continue
        neg = tuple(-x for x in k)
        rn, i_n = terms.get(neg, zero)
        # G_k e^{i phi} + G_-k e^{-i phi} = (G_k + G_-k) cos phi + i (G_k - G_-k) sin phi
        if r + rn:
            out[("c", k)] = r + rn
        if i_n - i:
            out[("s", k)] = i_n - i
    _SERIES[exps] = out
    return out


def _chopped(terms: dict, dom: Any, big: float | None = None) -> dict:
    """The terms without the numeric coefficients below CHOP times ``big`` (default: the
    largest numeric coefficient)."""
    sizes = {}
    for m, c in terms.items():
        v = dom.to_sympy(c)
        if v.is_number:
            sizes[m] = abs(float(v))
    if big is None:
        big = max(sizes.values(), default=0.0)
    return {m: c for m, c in terms.items() if c and not (m in sizes and sizes[m] <= CHOP * big)}


def _clean(terms: dict) -> dict:
    return {m: c for m, c in terms.items() if c}


_LAURENT: dict[tuple[int, int], dict[int, tuple[Fraction, Fraction]]] = {}


def _laurent(a: int, b: int) -> dict[int, tuple[Fraction, Fraction]]:
    """``s^a c^b`` with ``s = (z - 1/z)/(2i)``, ``c = (z + 1/z)/2``: ``{k: (re, im)}`` of
    the coefficients of ``z^k``."""
    got = _LAURENT.get((a, b))
    if got is not None:
        return got
    # (z - 1/z)^a (z + 1/z)^b / (2^(a+b) i^a)
    poly: dict[int, int] = {0: 1}
    for factor in [(1, -1)] * a + [(1, 1)] * b:
        new: dict[int, int] = defaultdict(int)
        for k, c in poly.items():
            new[k + 1] += c * factor[0]
            new[k - 1] += c * factor[1]
        poly = new
    scale = Fraction(1, 2 ** (a + b))
    # 1 / i^a = (-i)^a
    unit = [(1, 0), (0, -1), (-1, 0), (0, 1)][a % 4]
    out = {}
    for k, c in poly.items():
        if c:
            out[k] = (scale * c * unit[0], scale * c * unit[1])
    _LAURENT[(a, b)] = out
    return out


def _linear(arg: sp.Expr) -> tuple[dict, sp.Expr] | None:
    """``arg = sum k_v v + c`` with rational ``k_v`` and a number ``c``: ``({v: k_v}, c)``,
    or None."""
    coeffs: dict[sp.Symbol, sp.Rational] = {}
    const = sp.S.Zero
    for term in sp.Add.make_args(sp.expand(arg)):
        if term.is_number:
            const += term
            continue
        k, rest = term.as_coeff_Mul()
        if not (rest.is_Symbol and k.is_Rational):
            return None
        coeffs[rest] = coeffs.get(rest, sp.S.Zero) + k
    coeffs = {v: k for v, k in coeffs.items() if k != 0}
    return coeffs, const


@functools.lru_cache(maxsize=4096)
def _nice(e: sp.Expr) -> sp.Expr:
    """A coefficient with common factors taken out, factored when that is cheap and
    shorter."""
    if e.is_Atom or e.is_number:
        return e
    terms = sp.Add.make_args(e)
    if len(terms) == 1:
        return e
    f = sp.factor_terms(e)
    if len(terms) <= 6 and not e.has(sp.Float):  # factor_terms did what floats allow
        try:
            g = _factor(e)
        except (sp.PolynomialError, NotImplementedError):  # pragma: no cover
            g = f
        if _cost(g) < _cost(f):
            f = g
    return f if _cost(f) < _cost(e) else e


@functools.lru_cache(maxsize=4096)
def _factor(e: sp.Expr) -> sp.Expr:
    """``sympy.factor`` with each float kept as the number it is (factor would otherwise
    turn them into rationals and back, scaling them: ``1.0*cos(q2)``)."""
    floats = {f: sp.Dummy() for f in e.atoms(sp.Float)}
    gens = len(floats) + len(e.atoms(sp.Symbol)) + len(e.atoms(sp.sin, sp.cos))
    if gens > FACTOR_GENERATORS:  # multivariate factoring gets slow; not worth it here
        return e
    if not floats:
        return sp.factor(e)
    back = {d: f for f, d in floats.items()}
    return sp.factor(e.xreplace(floats)).xreplace(back)


def _collect(e: sp.Expr, syms: Sequence[sp.Symbol]) -> sp.Expr | None:
    syms = [s for s in syms if e.has(s)]
    if not syms:
        return None
    parts = sp.collect(sp.expand(e), syms, evaluate=False)
    out = []
    for key, coeff in parts.items():
        out.append(key * _nice(coeff))
    return sp.Add(*out)


def _cost(e: sp.Expr) -> tuple[int, int]:
    """(operations, trig functions) of the expression written out as a tree, counted as
    ``count_ops`` does (an n-term sum is n - 1 additions; a fraction is a division) in one
    walk over the graph, so an unsimplified expression of shared parts is cheap to cost."""
    memo: dict[sp.Basic, tuple[int, int]] = {}
    stack: list[tuple[sp.Basic, bool]] = [(e, False)]
    while stack:
        node, done = stack.pop()
        if node in memo:
            continue
        if node.is_Atom:
            memo[node] = (1 if node.is_Rational and not node.is_Integer else 0, 0)
            continue
        if not done:
            stack.append((node, True))
            stack.extend((a, False) for a in node.args if a not in memo)
            continue
        ops = sum(memo[a][0] for a in node.args)
        trig = sum(memo[a][1] for a in node.args)
        if node.is_Add or node.is_Mul:
            ops += len(node.args) - 1
        else:
            ops += 1
            trig += isinstance(node, (sp.sin, sp.cos))
        memo[node] = (ops, trig)
    return memo[e]


def normal_form(expr: Any, max_terms: int = MAX_TERMS) -> TrigPolynomial:
    """The :class:`TrigPolynomial` of an expression (raises :class:`TooBig` over the
    term limit)."""
    return TrigPolynomial(sp.sympify(expr), max_terms)


def _simplify_one(
    e: sp.Expr,
    budget: float,
    max_terms: int,
    collect: Sequence[sp.Symbol] = (),
    groups: Sequence[tuple[sp.Symbol, ...]] = (),
) -> sp.Expr:
    t0 = time.perf_counter()
    if e.is_Atom or e.is_number:
        return e
    try:
        tp = TrigPolynomial(e, max_terms)
    except TooBig:
        return e
    try:
        ps = tp.reduced("s")
    except TooBig:
        return e
    if not ps:
        return sp.S.Zero
    forms = [lambda: tp.grouped(ps), lambda: tp.fourier(ps), lambda: tp.grouped(tp.reduced("c"))]
    if any(len(g) > 1 for g in groups) and len(tp.order) > 1:
        forms.insert(1, lambda: tp.series(ps, groups))
    candidates: list[sp.Expr] = []

    def left() -> bool:
        return time.perf_counter() - t0 < budget

    for form in forms:  # each form may be too long to be worth it (TooBig): skip it
        if candidates and not left():
            break
        try:
            candidates.append(form())
        except TooBig:
            continue
    shapes = list(candidates)
    if candidates and len(ps) <= 16 and left():
        candidates.append(_factor(candidates[0]))
    for c in shapes if collect else ():
        if not left():
            break
        got = _collect(c, collect)
        if got is not None:
            candidates.append(got)
    if tp.opaque:  # not only a trig polynomial: let sympy try too, in the time left
        got = _sympy_simplify(e, budget - (time.perf_counter() - t0))
        if got is not None:
            candidates.append(got)
    candidates.append(e)
    return min(candidates, key=_cost)


def _sympy_simplify(e: sp.Expr, seconds: float) -> sp.Expr | None:
    """sympy's general ``simplify``, stopped after ``seconds`` where a timer can stop it
    (the main thread on POSIX); elsewhere only for small expressions."""
    if seconds <= 0:
        return None
    can_stop = (
        hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    )
    if not can_stop:
        return sp.simplify(e) if sp.count_ops(e) <= 40 else None

    def stop(signum: int, frame: Any) -> None:
        raise _Timeout

    old = signal.signal(signal.SIGALRM, stop)
    try:
        signal.setitimer(signal.ITIMER_REAL, seconds)
        try:
            return sp.simplify(e)
        except _Timeout:
            return None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


class _Timeout(Exception):
    pass


def simplify(
    expr: Any,
    *,
    budget: float = BUDGET,
    max_terms: int = 20 * MAX_TERMS,
    collect: Iterable[sp.Symbol] = (),
    groups: Iterable[Iterable[sp.Symbol]] = (),
) -> Any:
    """Textbook forms of an expression or of each entry of a matrix (see the module
    docstring): ``5/3 + cos(q2)``, ``-5 (5 cos q3 + 9) sin q3``.

    Args:
        expr: a sympy expression, matrix or array (or a list of expressions).
        budget: seconds per entry; when it runs out, the best form found so far is kept.
        max_terms: an entry whose expanded form has more terms is returned as it is.
        collect: symbols to collect terms on (a robot's masses), e.g. ``[m1, m2]``.
        groups: groups of angles to write as sums (``[(q2, q3)]``: ``cos(q2 + q3)``, the
            angles of parallel joint axes); every other angle keeps its own sine and
            cosine. Sums of all the angles are always one of the forms tried.
    """
    collect = tuple(collect)
    groups = tuple(tuple(g) for g in groups)
    if isinstance(expr, sp.MatrixBase):
        return sp.ImmutableMatrix(
            expr.rows,
            expr.cols,
            [_simplify_one(x, budget, max_terms, collect, groups) for x in expr],
        )
    if isinstance(expr, sp.NDimArray):
        return sp.ImmutableDenseNDimArray(
            [_simplify_one(x, budget, max_terms, collect, groups) for x in array_items(expr)],
            expr.shape,
        )
    if isinstance(expr, (list, tuple)):
        return type(expr)(
            simplify(x, budget=budget, max_terms=max_terms, collect=collect, groups=groups)
            for x in expr
        )
    if not isinstance(expr, sp.Basic):
        from ._numbers import to_expr

        expr = to_expr(expr, "simplify")
    return _simplify_one(expr, budget, max_terms, collect, groups)


def simplify_matrix(
    M: sp.MatrixBase,
    mode: Any,
    collect: Sequence[sp.Symbol] = (),
    what: str = "result",
    groups: Sequence[tuple[sp.Symbol, ...]] = (),
) -> sp.ImmutableMatrix:
    """Apply a ``simplify=`` option: ``"auto"`` (entries whose expanded form has at most
    :data:`MAX_TERMS` terms), ``True`` (every entry, 20x the limit), ``False`` (none)."""
    if mode is False or mode is None:
        return sp.ImmutableMatrix(M)
    if mode == "auto":
        limit = MAX_TERMS
    elif mode is True:
        limit = 20 * MAX_TERMS
    else:
        raise InputError(f"{what}: simplify must be 'auto', True or False; got {mode!r}")
    return sp.ImmutableMatrix(
        M.rows, M.cols, [_simplify_one(x, BUDGET, limit, tuple(collect), groups) for x in M]
    )
