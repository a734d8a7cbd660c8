"""A restricted arithmetic parser for numbers written by people: ``pi/2``, ``-0.5*pi``,
``1e-3``, ``90`` ... Only numbers, ``pi``, ``e`` and ``tau``, ``+ - * / **`` and
parentheses are allowed; nothing is evaluated by Python's ``eval``.
"""

from __future__ import annotations

import ast
import math
import operator

_NAMES = {"pi": math.pi, "e": math.e, "tau": math.tau, "inf": math.inf}
_BIN = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}


def _shown(text: str) -> str:
    """The text for a message: at most 60 characters, plain ASCII."""
    short = text if len(text) <= 60 else text[:57] + "..."
    return ascii(short)


def parse_number(text: str) -> float:
    """The value of an arithmetic expression such as ``"pi/2"``; ValueError if it is not
    one, or if its value is not a real number (``(-8)**(1/3)`` is complex in Python, and
    ``inf - inf`` is NaN). The message repeats (the start of) the text."""
    if not isinstance(text, str):
        raise ValueError(
            f"expected a number or an arithmetic expression; got {type(text).__name__}"
        )
    if len(text) > 200:
        raise ValueError(f"expression too long ({len(text)} characters): {_shown(text)}")
    if not text.isascii() or not text.isprintable():
        raise ValueError(
            f"not a number or arithmetic expression: {_shown(text)} (only digits, pi, e, tau, "
            "+ - * / ** and parentheses)"
        )
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError):
        raise ValueError(f"not a number or arithmetic expression: {_shown(text)}") from None

    def ev(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and type(node.value) in (int, float):
            if type(node.value) is int and node.value.bit_length() > 1100:
                raise OverflowError
            return float(node.value)
        if isinstance(node, ast.Name) and node.id in _NAMES:
            return _NAMES[node.id]
        if isinstance(node, ast.BinOp) and type(node.op) in _BIN:
            left, right = ev(node.left), ev(node.right)
            if isinstance(node.op, ast.Pow) and abs(right) > 64:
                raise ValueError(f"exponent too large in {_shown(text)}")
            value = _BIN[type(node.op)](left, right)
            if isinstance(value, complex):  # (-8) ** (1/3)
                raise ValueError(
                    f"{_shown(text)} has no real value (a negative number to a fractional "
                    "power); write the real root, e.g. -(8 ** (1/3))"
                )
            return float(value)
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return float(_UNARY[type(node.op)](ev(node.operand)))
        raise ValueError(
            f"not a number or arithmetic expression: {_shown(text)} "
            "(allowed: numbers, pi, e, tau, + - * / ** and parentheses)"
        )

    try:
        value = ev(tree)
    except ZeroDivisionError:
        raise ValueError(f"division by zero in {_shown(text)}") from None
    except OverflowError:
        raise ValueError(f"number too large in {_shown(text)}") from None
    except RecursionError:
        raise ValueError(f"expression nested too deeply: {_shown(text)}") from None
    if math.isnan(value):
        raise ValueError(f"{_shown(text)} is not a number (NaN)")
    return value


def parse_vector(text: str) -> list[float]:
    """Comma- or space-separated expressions: ``"0, pi/2, -pi/4"`` -> ``[0.0, 1.57..., ...]``."""
    if not isinstance(text, str):  # argparse gives [] for "--q=--"
        raise ValueError("expected a list of numbers separated by commas; got nothing")
    if len(text) > 20_000:
        raise ValueError(f"too long: {len(text):,} characters (a list of numbers is shorter)")
    parts = [p for chunk in text.split(",") for p in chunk.split()]
    if not parts:
        raise ValueError("expected a list of numbers separated by commas; got nothing")
    return [parse_number(p) for p in parts]


_FUNCTIONS = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "exp": math.exp, "sqrt": math.sqrt,
    "abs": abs, "tanh": math.tanh,
}  # fmt: skip


def compile_expression(text: str, variables: tuple[str, ...]) -> tuple[object, set[str]]:
    """A function of named variables from an expression such as ``"2*sin(3*t) - 5*qd1"``:
    returns ``(f, used)``, where ``f(values)`` evaluates it for a dict of the variables'
    values and ``used`` is the set of variables it reads. Allowed: numbers, ``pi``, ``e``,
    the ``variables``, ``+ - * / **``, parentheses and the functions sin, cos, tan, exp,
    sqrt, abs, tanh of one argument. Nothing is evaluated by Python's ``eval``; a
    ValueError names what is not allowed."""
    if len(text) > 500:
        raise ValueError(f"expression too long: {text[:40]!r}...")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise ValueError(f"not an arithmetic expression: {text!r}") from None
    allowed = set(variables)
    used: set[str] = set()
    names = ", ".join(variables[:4]) + (", ..." if len(variables) > 4 else "")

    def build(node: ast.AST):  # -> a function of the values
        if isinstance(node, ast.Expression):
            return build(node.body)
        if isinstance(node, ast.Constant) and type(node.value) in (int, float):
            v = float(node.value)
            return lambda env: v
        if isinstance(node, ast.Name) and node.id in allowed:
            used.add(node.id)
            key = node.id
            return lambda env: env[key]
        if isinstance(node, ast.Name) and node.id in ("pi", "e"):
            v = _NAMES[node.id]
            return lambda env: v
        if isinstance(node, ast.BinOp) and type(node.op) in _BIN:
            op, left, right = _BIN[type(node.op)], build(node.left), build(node.right)
            if isinstance(node.op, ast.Pow):

                def power(env, left=left, right=right):
                    b, x = left(env), right(env)
                    if abs(x) > 64:
                        raise ValueError(f"exponent too large in {text!r}")
                    return float(b**x)

                return power
            return lambda env: float(op(left(env), right(env)))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            op, arg = _UNARY[type(node.op)], build(node.operand)
            return lambda env: float(op(arg(env)))
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in _FUNCTIONS
            and len(node.args) == 1
            and not node.keywords
        ):
            fn, arg = _FUNCTIONS[node.func.id], build(node.args[0])
            return lambda env: float(fn(arg(env)))
        what = ast.unparse(node) if hasattr(ast, "unparse") else type(node).__name__
        raise ValueError(
            f"{what!r} is not allowed in {text!r} (allowed: numbers, pi, e, {names}, "
            "+ - * / **, parentheses, sin cos tan exp sqrt abs tanh)"
        )

    f = build(tree)

    def evaluate(values: dict) -> float:
        try:
            return f(values)
        except ZeroDivisionError:
            raise ValueError(f"division by zero in {text!r}") from None
        except (OverflowError, ValueError) as e:
            raise ValueError(f"{text!r} cannot be evaluated here: {e}") from None

    return evaluate, used


def split_top_level(text: str) -> list[str]:
    """Split at the commas outside parentheses: ``"sin(t), 2*q1"`` -> two parts."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return [p.strip() for p in parts]
