"""The ``python``, ``numba`` and ``symengine`` backends of :func:`armkit.symbolic.lambdify`:
a program as Python source (run by Python, or compiled by ``numba.njit(cache=True)``), or
handed to ``symengine.Lambdify``."""

from __future__ import annotations

import importlib.util
import os
import sys
from typing import Any

import sympy as sp

from ..errors import InputError
from ._llvm import INTRINSICS, LIBM_UNARY, cache_dir
from ._program import Program, Unsupported, named

__all__ = ["compile_numba", "compile_python", "compile_symengine"]

# The C library's names, as the LLVM backend calls them, are the math module's too.
_PYFUNC = {**INTRINSICS, **LIBM_UNARY, sp.atan2: "atan2"}


def python_source(prog: Program, name: str, numba: bool) -> str:
    names = {s: f"x[{k}]" for k, s in enumerate(prog.inputs)}
    names.update({s: f"t{k}" for k, (s, _) in enumerate(prog.lines)})

    def val(e: sp.Expr) -> str:
        got = names.get(e)
        if got is not None:
            return got
        if e.is_number:
            return repr(float(e))
        return expr(e)

    def expr(e: sp.Expr) -> str:
        if e.is_number:
            return repr(float(e))
        if e.is_Symbol:
            if e in names:
                return names[e]
            raise InputError(f"lambdify: the symbol {e} has no value (give it in values=)")
        if e.is_Add:
            return "(" + " + ".join(val(a) for a in e.args) + ")"
        if e.is_Mul:
            return "(" + "*".join(val(a) for a in e.args) + ")"
        if e.is_Pow:
            b, x = e.args
            if x == sp.S.Half:
                return f"sqrt({val(b)})"
            if x.is_Integer and 0 < int(x) <= 4:
                return "(" + "*".join([val(b)] * int(x)) + ")"
            return f"({val(b)}**{val(x)})"
        f = type(e)
        if f in _PYFUNC:
            return f"{_PYFUNC[f]}({', '.join(val(a) for a in e.args)})"
        raise Unsupported(f.__name__)

    head = [
        "from math import sin, cos, tan, exp, log, fabs, sqrt, asin, acos, atan, sinh, "
        "cosh, tanh, atan2"
    ]
    if numba:
        head += ["from numba import njit", "", "", "@njit(cache=True, fastmath=False)"]
    body = [f"def {name}(x, y):"]
    body += [f"    t{k} = {expr(e)}" for k, (_, e) in enumerate(prog.lines)]
    body += [f"    y[{k}] = {val(o)}" for k, o in enumerate(prog.outputs)]
    if len(body) == 1:
        body.append("    pass")
    batch = [
        "",
        "",
        "@njit(cache=True)" if numba else "",
        f"def {name}_batch(X, Y):",
        "    for i in range(X.shape[0]):",
        f"        {name}(X[i], Y[i])",
    ]
    return "\n".join(head + body + [b for b in batch if b or not numba]) + "\n"


def compile_python(prog: Program) -> tuple[Any, Any, str]:
    src, name = named(python_source(prog, "NAME", numba=False))
    ns: dict[str, Any] = {}
    exec(compile(src, f"<{name}>", "exec"), ns)  # our own generated code, no user text
    return ns[name], ns[f"{name}_batch"], src


def compile_numba(prog: Program) -> tuple[Any, Any, str]:
    src, name = named(python_source(prog, "NAME", numba=True))
    where = cache_dir()
    if where is None:
        raise InputError(
            "lambdify: backend 'numba' needs a writable cache directory "
            "(ARMKIT_CACHE_DIR) for its source file"
        )
    path = where / f"{name}.py"
    if not path.exists() or path.read_text() != src:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(src)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    sys.modules[name] = module
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    single = getattr(module, name)
    single.compile("void(float64[::1], float64[::1])")  # now, not at the first call
    return single, getattr(module, f"{name}_batch"), src


def compile_symengine(prog: Program) -> tuple[Any, str]:
    try:
        import symengine as se
    except ImportError:
        raise InputError(
            "lambdify: backend 'symengine' needs symengine (pip install 'armkit[symbolic-fast]')"
        ) from None
    conv: dict[sp.Basic, Any] = {s: se.Symbol(f"i{k}") for k, s in enumerate(prog.inputs)}

    def to_se(e: sp.Expr) -> Any:
        subs = {f: sp.Symbol(f"__a{k}") for k, f in enumerate(e.free_symbols)}
        x = se.sympify(e.xreplace(subs))
        return x.xreplace({se.Symbol(t.name): conv[f] for f, t in subs.items()}) if subs else x

    for s, e in prog.lines:
        conv[s] = to_se(e)
    outs = [conv[o] if o in conv else to_se(o) for o in prog.outputs]
    args = [conv[s] for s in prog.inputs]
    try:
        f = se.Lambdify(args, outs, backend="llvm", cse=True)
        kind = "llvm"
    except (RuntimeError, ValueError):  # pragma: no cover - symengine without LLVM
        f = se.Lambdify(args, outs, cse=True)
        kind = "lambda"
    return f, kind
