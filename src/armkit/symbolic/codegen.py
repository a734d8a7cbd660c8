"""Fast numeric functions from formulas: :func:`lambdify`.

The expressions are written onto a tape (one line per distinct subexpression: their
common subexpressions shared, see :mod:`armkit.symbolic._tape`) and the tape is compiled:

- ``backend="llvm"`` (the default): armkit writes the tape as LLVM IR and compiles it with
  llvmlite, numba's own binding to LLVM (always installed with numba), for this machine's
  CPU; a loop over a batch is compiled with it. The Panda's D, C and g (about 24,000
  operations) compile in about 1.5 s and evaluate in about 4 us. The machine code is
  cached on disk (``ARMKIT_CACHE_DIR``, default ``~/.cache/armkit``), so the next process
  loads it in milliseconds.
- ``backend="numba"``: the tape as Python source compiled by ``numba.njit(cache=True)``
  (the functions can be called from your own njit code: ``f.kernel(x, y)``); numba's
  compiler takes about 1 ms per operation (about 30 s for the Panda's D, C, g) the first
  time, then loads from its cache.
- ``backend="symengine"``: ``symengine.Lambdify(..., backend="llvm")`` when symengine is
  installed (the ``symbolic-fast`` extra).
- ``backend="python"``: the tape as plain Python (``math``), compiled by Python in
  milliseconds; slow to run, readable (``f.source``).

Every backend computes the same lines in the same order. A function of a robot's
equations of motion is checked, when it is made, against armkit's numeric kernels
(:func:`armkit.mass_matrix`, :func:`armkit.coriolis_matrix`, :func:`armkit.gravity_torques`)
at three random states.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.util
import math
import os
import struct
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from ..errors import InputError
from ._tape import Tape, array_items, free_symbols, operation_count
from .eom import EquationsOfMotion

__all__ = ["BACKENDS", "CompiledFunction", "DynamicsFunction", "LambdifyCheckError", "lambdify"]

BACKENDS = ("auto", "llvm", "numba", "symengine", "python")


class LambdifyCheckError(RuntimeError):
    """A compiled function disagrees with armkit's numeric kernels (a bug: please report)."""


# ------------------------------------------------------------------------- programs
class Program:
    """The tape of a list of outputs in a list of input symbols: ``lines`` in order, each
    ``(symbol, expr)`` with ``expr`` one operation on atoms; ``outputs`` atoms or lines."""

    def __init__(
        self,
        inputs: Sequence[sp.Symbol],
        outputs: Sequence[sp.Expr],
        tape: Tape | None = None,
        subs: dict | None = None,
    ) -> None:
        self.inputs = list(inputs)
        if tape is None:  # write the expressions onto a tape of their own
            tape = Tape()
            self.outputs = [tape.absorb(o) for o in outputs]
            self.lines = tape.needed(self.outputs)
        else:  # the tape they were derived on (a robot's), its lines as they are
            self.outputs = list(outputs)
            self.lines = tape.needed(self.outputs)
        if subs:
            self.lines = [(s, e.xreplace(subs)) for s, e in self.lines]
            self.outputs = [o.xreplace(subs) for o in self.outputs]
        known = set(self.inputs) | {s for s, _ in self.lines}
        self.free = {
            f for f in free_symbols(*[x for _, x in self.lines], *self.outputs) if f not in known
        }

    @property
    def operations(self) -> int:
        """Arithmetic operations and function calls of the lines (as ``count_ops``)."""
        return operation_count([e for _, e in self.lines])


def _named(text: str, placeholder: str = "NAME") -> tuple[str, str]:
    """Code with its placeholder function name replaced by one made from its hash (the
    same code gets the same name: a key for the caches)."""
    name = "armkit_" + hashlib.sha256(text.encode()).hexdigest()[:24]
    return text.replace(placeholder, name), name


# ------------------------------------------------------------------------- LLVM IR
_INTRINSIC = {sp.sin: "sin", sp.cos: "cos", sp.exp: "exp", sp.log: "log", sp.Abs: "fabs"}
_LIBM1 = {
    sp.tan: "tan",
    sp.asin: "asin",
    sp.acos: "acos",
    sp.atan: "atan",
    sp.sinh: "sinh",
    sp.cosh: "cosh",
    sp.tanh: "tanh",
}


def _double(v: float) -> str:
    return f"0x{struct.unpack('<Q', struct.pack('<d', v))[0]:016X}"


class _IR:
    """LLVM IR of a program: ``void NAME(double* x, double* y)`` and a batch loop."""

    def __init__(self, prog: Program, name: str) -> None:
        self.prog = prog
        self.name = name
        self.body: list[str] = []
        self.decls: set[str] = set()
        self.names: dict[sp.Basic, str] = {}
        self.count = 0
        for k, s in enumerate(prog.inputs):
            p = self._tmp()
            self.body.append(f"{p} = getelementptr double, double* %x, i64 {k}")
            v = self._tmp()
            self.body.append(f"{v} = load double, double* {p}, align 8")
            self.names[s] = v
        for s, e in prog.lines:
            self.names[s] = self._emit(e)
        for k, o in enumerate(prog.outputs):
            v = self._value(o)
            p = self._tmp()
            self.body.append(f"{p} = getelementptr double, double* %y, i64 {k}")
            self.body.append(f"store double {v}, double* {p}, align 8")

    def _tmp(self) -> str:
        self.count += 1
        return f"%t{self.count}"

    def _op(self, op: str, a: str, b: str) -> str:
        r = self._tmp()
        self.body.append(f"{r} = {op} contract double {a}, {b}")
        return r

    def _call(self, fn: str, *args: str, intrinsic: bool = True) -> str:
        name = f"llvm.{fn}.f64" if intrinsic else fn
        sig = ", ".join("double" for _ in args)
        self.decls.add(f"declare double @{name}({sig})")
        r = self._tmp()
        self.body.append(f"{r} = call double @{name}({', '.join('double ' + a for a in args)})")
        return r

    def _value(self, e: sp.Expr) -> str:
        got = self.names.get(e)
        if got is not None:
            return got
        if e.is_number:
            return _double(float(e))
        return self._emit(e)

    def _emit(self, e: sp.Expr) -> str:
        if e.is_number:
            return _double(float(e))
        if e.is_Symbol:
            if e in self.names:
                return self.names[e]
            raise InputError(f"lambdify: the symbol {e} has no value (give it in values=)")
        if e.is_Add or e.is_Mul:
            op = "fadd" if e.is_Add else "fmul"
            args = list(e.args)
            if e.is_Mul and args[0] == -1:
                v = self._emit(sp.Mul(*args[1:]))
                r = self._tmp()
                self.body.append(f"{r} = fneg double {v}")
                return r
            acc = self._value(args[0])
            for a in args[1:]:
                acc = self._op(op, acc, self._value(a))
            return acc
        if e.is_Pow:
            b, x = e.args
            bv = self._value(b)
            if x.is_Integer:
                k = int(x)
                r = self._ipow(bv, abs(k))
                return self._op("fdiv", _double(1.0), r) if k < 0 else r
            if x == sp.S.Half:
                return self._call("sqrt", bv)
            if x == -sp.S.Half:
                return self._op("fdiv", _double(1.0), self._call("sqrt", bv))
            return self._call("pow", bv, self._value(x))
        f = type(e)
        if f in _INTRINSIC:
            return self._call(_INTRINSIC[f], self._value(e.args[0]))
        if f in _LIBM1:
            return self._call(_LIBM1[f], self._value(e.args[0]), intrinsic=False)
        if f is sp.atan2:
            return self._call(
                "atan2", self._value(e.args[0]), self._value(e.args[1]), intrinsic=False
            )
        raise _Unsupported(f.__name__)

    def _ipow(self, b: str, k: int) -> str:
        if k == 0:
            return _double(1.0)
        result, base = None, b
        while k:
            if k & 1:
                result = base if result is None else self._op("fmul", result, base)
            k >>= 1
            if k:
                base = self._op("fmul", base, base)
        return result  # type: ignore[return-value]

    def text(self) -> str:
        nin, nout = len(self.prog.inputs), len(self.prog.outputs)
        n = self.name
        lines = sorted(self.decls)
        lines.append(
            f"define void @{n}(double* noalias nocapture readonly %x, "
            "double* noalias nocapture %y) {"
        )
        lines.append("entry:")
        lines += ["  " + x for x in self.body]
        lines += ["  ret void", "}"]
        lines += [
            f"define void @{n}_batch(double* noalias %X, double* noalias %Y, i64 %N) {{",
            "entry:",
            "  br label %loop",
            "loop:",
            "  %i = phi i64 [0, %entry], [%next, %loop]",
            f"  %xo = mul i64 %i, {nin}",
            f"  %yo = mul i64 %i, {nout}",
            "  %xp = getelementptr double, double* %X, i64 %xo",
            "  %yp = getelementptr double, double* %Y, i64 %yo",
            f"  call void @{n}(double* %xp, double* %yp)",
            "  %next = add i64 %i, 1",
            "  %more = icmp slt i64 %next, %N",
            "  br i1 %more, label %loop, label %done",
            "done:",
            "  ret void",
            "}",
        ]
        return "\n".join(lines) + "\n"


class _Unsupported(Exception):
    pass


_LLVM_LOCK = threading.Lock()
_LLVM_READY = False
_ENGINES: list[Any] = []  # compiled code stays alive for the life of the process


def _llvm() -> Any:
    global _LLVM_READY
    import llvmlite.binding as llvm

    with _LLVM_LOCK:
        if not _LLVM_READY:
            llvm.initialize_native_target()
            llvm.initialize_native_asmprinter()
            _LLVM_READY = True
    return llvm


def _target_machine(llvm: Any) -> Any:
    target = llvm.Target.from_default_triple()
    return target.create_target_machine(
        cpu=llvm.get_host_cpu_name(), features=llvm.get_host_cpu_features().flatten(), opt=2
    )


def _optimize(llvm: Any, tm: Any, mod: Any) -> None:
    if hasattr(llvm, "create_pipeline_tuning_options"):  # llvmlite >= 0.44: new pass manager
        pto = llvm.create_pipeline_tuning_options(speed_level=2)
        pb = llvm.create_pass_builder(tm, pto)
        pb.getModulePassManager().run(mod, pb)
    else:  # pragma: no cover - older llvmlite
        pmb = llvm.create_pass_manager_builder()
        pmb.opt_level = 2
        pm = llvm.create_module_pass_manager()
        pmb.populate(pm)
        pm.run(mod)


def cache_dir() -> Path | None:
    """Where compiled code is kept between processes: ``$ARMKIT_CACHE_DIR/symbolic``
    (default ``~/.cache/armkit/symbolic``; ``ARMKIT_CACHE_DIR=""`` for none). None when it
    cannot be written."""
    base = os.environ.get("ARMKIT_CACHE_DIR")
    if base == "":
        return None
    if base:
        root = Path(base)
    else:
        root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "armkit"
    path = root / "symbolic"
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return path if os.access(path, os.W_OK) else None


def _compile_llvm(prog: Program) -> tuple[Any, Any, str, bool]:
    """``(single, batch, ir, cached)``: ctypes functions of the compiled program."""
    llvm = _llvm()
    ir, name = _named(_IR(prog, "NAME").text())
    tm = _target_machine(llvm)
    import llvmlite

    key = hashlib.sha256(
        (
            ir
            + llvm.get_host_cpu_name()
            + llvm.get_host_cpu_features().flatten()
            + llvmlite.__version__
        ).encode()
    ).hexdigest()[:32]
    where = cache_dir()
    obj_path = where / f"{key}.o" if where else None
    cached = False
    with _LLVM_LOCK:
        if obj_path is not None and obj_path.exists():
            engine = llvm.create_mcjit_compiler(llvm.parse_assembly(""), tm)
            engine.add_object_file(llvm.ObjectFileRef.from_data(obj_path.read_bytes()))
            cached = True
        else:
            mod = llvm.parse_assembly(ir)
            mod.verify()
            _optimize(llvm, tm, mod)
            engine = llvm.create_mcjit_compiler(mod, tm)
            if obj_path is not None:
                try:
                    tmp = obj_path.with_suffix(f".{os.getpid()}.tmp")
                    tmp.write_bytes(tm.emit_object(mod))
                    os.replace(tmp, obj_path)
                except OSError:
                    pass
        engine.finalize_object()
        _ENGINES.append(engine)
        one = engine.get_function_address(name)
        many = engine.get_function_address(f"{name}_batch")
    if not one or not many:  # pragma: no cover
        raise RuntimeError("lambdify: LLVM did not produce the compiled function")
    single = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(one)
    batch = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int64)(many)
    return single, batch, ir, cached


# ------------------------------------------------------------------------- Python
_PYFUNC = {
    sp.sin: "sin",
    sp.cos: "cos",
    sp.tan: "tan",
    sp.exp: "exp",
    sp.log: "log",
    sp.Abs: "fabs",
    sp.asin: "asin",
    sp.acos: "acos",
    sp.atan: "atan",
    sp.sinh: "sinh",
    sp.cosh: "cosh",
    sp.tanh: "tanh",
    sp.atan2: "atan2",
}


def _python_source(prog: Program, name: str, numba: bool) -> str:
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
        raise _Unsupported(f.__name__)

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


def _compile_python(prog: Program) -> tuple[Any, Any, str]:
    src, name = _named(_python_source(prog, "NAME", numba=False))
    ns: dict[str, Any] = {}
    exec(compile(src, f"<{name}>", "exec"), ns)  # our own generated code, no user text
    return ns[name], ns[f"{name}_batch"], src


def _compile_numba(prog: Program) -> tuple[Any, Any, str]:
    src, name = _named(_python_source(prog, "NAME", numba=True))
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


def _compile_symengine(prog: Program) -> tuple[Any, str]:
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


# ------------------------------------------------------------------------- functions
class CompiledFunction:
    """A compiled function of arrays: ``f(*args)``.

    Attributes:
        args: ``(name, size)`` of each argument: an array of that many numbers, or a batch
            ``(..., size)`` (batch shapes broadcast).
        backend: ``"llvm"``, ``"numba"``, ``"symengine"`` or ``"python"``.
        compile_seconds: how long making it took (tape, code and compiling).
        operations: the number of operations of the tape.
        source: the LLVM IR or Python source (none for symengine).
        kernel: the compiled ``f(x, y)`` on flat float64 arrays (inputs, outputs).
    """

    def __init__(
        self,
        prog: Program,
        arg_spec: list[tuple[str, int]],
        shapes: list[tuple[int, ...]],
        backend: str,
        structure: str,
    ) -> None:
        t0 = time.perf_counter()
        self.args = arg_spec
        self._shapes = shapes
        self._structure = structure
        self.nin = len(prog.inputs)
        self.nout = len(prog.outputs)
        self.operations = prog.operations
        self.cached = False
        self._lock = threading.Lock()
        self._x = np.zeros(max(self.nin, 1))
        self._y = np.zeros(max(self.nout, 1))
        self.backend, self.source = self._build(prog, backend)
        self._slices, k = [], 0
        for shape in shapes:
            self._slices.append((k, k + math.prod(shape), shape))
            k += math.prod(shape)
        self.compile_seconds = time.perf_counter() - t0

    def _build(self, prog: Program, backend: str) -> tuple[str, str]:
        if backend in ("auto", "llvm"):
            try:
                single, batch, ir, self.cached = _compile_llvm(prog)
            except _Unsupported as e:
                if backend == "llvm":
                    raise InputError(
                        f"lambdify: backend 'llvm' cannot compile {e}; use backend='python'"
                    ) from None
                backend = "python"
            else:
                xp, yp = self._x.ctypes.data, self._y.ctypes.data
                self._one = lambda: single(xp, yp)
                self._many = lambda X, Y, N: batch(X.ctypes.data, Y.ctypes.data, N)
                self.kernel = single
                return "llvm", ir
        if backend == "numba":
            try:
                single, batch, src = _compile_numba(prog)
            except _Unsupported as e:
                raise InputError(f"lambdify: backend 'numba' cannot compile {e}") from None
            x, y = self._x, self._y
            self._one = lambda: single(x, y)
            self._many = lambda X, Y, N: batch(X, Y)
            self.kernel = single
            return "numba", src
        if backend == "symengine":
            f, kind = _compile_symengine(prog)
            x, y = self._x, self._y

            def one() -> None:
                y[: self.nout] = np.asarray(f(x[: self.nin])).reshape(-1)

            def many(X: np.ndarray, Y: np.ndarray, N: int) -> None:
                for i in range(N):
                    Y[i] = np.asarray(f(X[i])).reshape(-1)

            self._one, self._many = one, many
            self.kernel = f
            return f"symengine ({kind})", ""
        if backend == "python":
            try:
                single, batch, src = _compile_python(prog)
            except _Unsupported as e:
                raise InputError(
                    f"lambdify: cannot compile {e} (it compiles + - * / **, sin, cos, tan, exp, "
                    "log, sqrt, abs, asin, acos, atan, atan2, sinh, cosh, tanh)"
                ) from None
            x, y = self._x, self._y
            self._one = lambda: single(x, y)
            self._many = lambda X, Y, N: batch(X, Y)
            self.kernel = single
            return "python", src
        raise InputError(f"lambdify: backend must be one of {list(BACKENDS)}; got {backend!r}")

    # ---------------------------------------------------------------- calling
    def _inputs(self, values: Sequence[Any]) -> tuple[list[np.ndarray], tuple[int, ...]]:
        if len(values) != len(self.args):
            names = ", ".join(n for n, _ in self.args)
            raise InputError(
                f"this function takes {len(self.args)} argument(s) ({names}); got {len(values)}"
            )
        arrays, shapes = [], []
        for (name, size), v in zip(self.args, values, strict=True):
            try:
                a = np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                raise InputError(f"{name} must be numbers; got {v!r}") from None
            if size == 1 and (a.ndim == 0 or a.shape[-1] != 1):
                a = a[..., None]
            if a.ndim == 0 or a.shape[-1] != size:
                raise InputError(
                    f"{name} must have shape ({size},) or (..., {size}); got shape {a.shape}"
                )
            if not np.all(np.isfinite(a)):
                raise InputError(f"{name} must be finite; got {v!r}")
            arrays.append(a)
            shapes.append(a.shape[:-1])
        try:
            bshape = np.broadcast_shapes(*shapes) if shapes else ()
        except ValueError:
            raise InputError(f"the arguments' batch shapes {shapes} do not broadcast") from None
        return arrays, bshape

    def _raw(self, *values: Any) -> tuple[np.ndarray, tuple[int, ...]]:
        arrays, bshape = self._inputs(values)
        if not bshape:
            with self._lock:
                if arrays:
                    np.concatenate(arrays, out=self._x[: self.nin])
                self._one()
                return self._y[: self.nout].copy(), ()
        N = math.prod(bshape)
        X = (
            np.concatenate(
                [np.broadcast_to(a, (*bshape, a.shape[-1])).reshape(N, -1) for a in arrays], axis=1
            )
            if arrays
            else np.zeros((N, 1))
        )
        X = np.ascontiguousarray(X)
        Y = np.empty((N, max(self.nout, 1)))
        self._many(X, Y, N)
        return Y[:, : self.nout], bshape

    def _split(self, y: np.ndarray, bshape: tuple[int, ...]) -> list[np.ndarray]:
        out, k = [], 0
        for shape in self._shapes:
            size = math.prod(shape)
            part = y[..., k : k + size].reshape((*bshape, *shape))
            out.append(part if (shape or bshape) else float(part))
            k += size
        return out

    def __call__(self, *values: Any) -> Any:
        fast = self._fast(values)
        if fast is not None:
            return fast
        y, bshape = self._raw(*values)
        parts = self._split(y, bshape)
        if self._structure == "one":
            return parts[0]
        return tuple(parts) if self._structure == "tuple" else list(parts)

    def _fast(self, values: tuple) -> Any:
        """One configuration of float64 arrays of the right sizes: no broadcasting, the
        inputs copied into the function's buffer (a NaN or inf goes to the general path,
        which names it)."""
        if len(values) != len(self.args):
            return None
        x = self._x
        with self._lock:
            k = 0
            for v, (_, size) in zip(values, self.args, strict=True):
                if type(v) is not np.ndarray or v.shape != (size,) or v.dtype != np.float64:
                    return None
                x[k : k + size] = v
                k += size
            s = x.dot(x)
            if s - s != 0.0:
                return None
            self._one()
            y = self._y[: self.nout].copy()
        if self._structure == "one":
            shape = self._shapes[0]
            return y.reshape(shape) if shape else float(y[0])
        out = [y[a:b].reshape(shape) if shape else float(y[a]) for a, b, shape in self._slices]
        return tuple(out) if self._structure == "tuple" else out

    def __repr__(self) -> str:
        args = ", ".join(f"{n}: ({s},)" for n, s in self.args)
        return (
            f"CompiledFunction({args}; {self.nout} outputs, {self.operations} operations, "
            f"backend {self.backend!r}, made in {self.compile_seconds:.2f} s)"
        )


class DynamicsFunction(CompiledFunction):
    """The equations of motion compiled: ``D, C, g = f(q, qd)`` in one evaluation (their
    common subexpressions computed once); ``f.D(q)``, ``f.C(q, qd)``, ``f.g(q)`` and
    ``f.tau(q, qd, qdd) = D qdd + C qd + g``. Batches ``(..., n)`` work too."""

    def D(self, q: Any) -> np.ndarray:
        return self(q, np.zeros(np.shape(q)))[0]

    def C(self, q: Any, qd: Any) -> np.ndarray:
        return self(q, qd)[1]

    def g(self, q: Any) -> np.ndarray:
        return self(q, np.zeros(np.shape(q)))[2]

    def tau(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        D, C, g = self(q, qd)
        qd = np.asarray(qd, dtype=float)
        qdd = np.asarray(qdd, dtype=float)
        return (D @ qdd[..., None])[..., 0] + (C @ qd[..., None])[..., 0] + g


# ------------------------------------------------------------------------- lambdify
def _flatten(expr: Any) -> tuple[list[sp.Expr], list[tuple[int, ...]], str]:
    """Outputs as one list, the shape of each part, and how to return them."""
    if isinstance(expr, sp.MatrixBase):
        return list(expr), [expr.shape], "one"
    if isinstance(expr, sp.NDimArray):
        return array_items(expr), [tuple(expr.shape)], "one"
    if isinstance(expr, (list, tuple)):
        flat, shapes = [], []
        for item in expr:
            f, s, _ = _flatten(item)
            flat += f
            shapes += s
        return flat, shapes, "tuple" if isinstance(expr, tuple) else "list"
    from ._numbers import to_expr

    return [to_expr(expr, "lambdify: expression")], [()], "one"


def _joint_groups(free: set, n: int | None = None) -> list[tuple[str, list[sp.Symbol]]]:
    """The joint symbols in the expressions, as array arguments ``q``, ``qd``, ``qdd``
    (each of length n: given, or the highest index found); ``q`` always."""
    import re

    found: dict[str, int] = {"q": 0}
    for s in free:
        m = re.fullmatch(r"(qdd|qd|q)([1-9][0-9]*)", s.name)
        if m and s.is_real:
            found[m.group(1)] = max(found.get(m.group(1), 0), int(m.group(2)))
    highest = max(found.values())
    if n is not None and highest > n:
        raise InputError(f"lambdify: the expression uses joint {highest} of a {n}-joint robot")
    n = highest if n is None else n
    groups = []
    for prefix in ("q", "qd", "qdd"):
        if prefix in found and n:
            groups.append((prefix, [sp.Symbol(f"{prefix}{i}", real=True) for i in range(1, n + 1)]))
    return groups


def lambdify(
    expr: Any,
    args: Sequence[Any] | None = None,
    *,
    values: dict | None = None,
    backend: str = "auto",
    check: bool = True,
) -> CompiledFunction:
    """A fast numeric function of a formula, a matrix, a list of them, or equations of
    motion.

    Args:
        expr: a sympy expression, matrix or array, a list or tuple of them, or an
            :class:`EquationsOfMotion` (then ``D, C, g = f(q, qd)``: a
            :class:`DynamicsFunction`).
        args: the arguments, each a symbol or a list of symbols (an array argument); by
            default the joint symbols found, grouped: ``f(q)``, ``f(q, qd)`` or
            ``f(q, qd, qdd)``, each of length n, the highest joint index found; or a robot
            (or n): the same groups of that robot's n joints (the Jacobian of link 3 of a
            6-joint arm does not contain q4..q6, but takes all six).
        values: numbers for the other symbols (e.g. :func:`parameter_values`); for
            equations of motion with symbolic parameters, their robot's values are used
            when not given.
        backend: ``"auto"`` (= ``"llvm"``, or ``"python"`` for functions LLVM is not given
            here), ``"llvm"``, ``"numba"``, ``"symengine"`` or ``"python"`` (see the module
            docstring).
        check: for equations of motion of an :class:`armkit.Robot`, compare with armkit's
            numeric kernels at three random states (relative 1e-9) and raise
            :class:`LambdifyCheckError` if they differ.

    Returns:
        A :class:`CompiledFunction`: ``f(*arrays)`` returns a float (a scalar expression), an
        array of the matrix's shape, or a tuple/list of them; batches ``(..., size)`` give
        results with the batch shape in front.
    """
    if backend not in BACKENDS:
        raise InputError(f"lambdify: backend must be one of {list(BACKENDS)}; got {backend!r}")
    if isinstance(expr, EquationsOfMotion):
        return _lambdify_eom(expr, values, backend, check)
    flat, shapes, structure = _flatten(expr)
    free = free_symbols(*flat)
    if args is None or _robot_size(args) is not None:
        groups = _joint_groups(free, None if args is None else _robot_size(args))
        arg_spec = [(name, len(syms)) for name, syms in groups]
        inputs = [s for _, syms in groups for s in syms]
    else:
        if isinstance(args, (sp.Symbol, str)) or not isinstance(args, Sequence):
            args = [args]
        from ._numbers import to_symbols

        arg_spec, inputs = [], []
        for k, a in enumerate(args):
            if isinstance(a, (sp.Symbol, str)):
                syms = to_symbols([a], f"lambdify: args[{k}]")
                arg_spec.append((syms[0].name, 1))
            else:
                syms = to_symbols(a, f"lambdify: args[{k}]")
                arg_spec.append((f"args[{k}]", len(syms)))
            inputs += list(syms)
        dup = sorted({s.name for s in inputs if inputs.count(s) > 1})
        if dup:
            raise InputError(f"lambdify: each symbol may be one argument only; repeated: {dup}")
    by_name = {s.name: s for s in free}  # values by name: a plain Symbol('m') is this m
    subs = {by_name.get(k.name, k): v for k, v in _values(values, "lambdify").items()}
    flat = [e.xreplace(subs) if subs else e for e in flat]
    prog = Program(inputs, flat)
    if prog.free:
        names = ", ".join(sorted(s.name for s in prog.free))
        raise InputError(
            f"lambdify: the expression uses {names}, which are not arguments; give them "
            "numbers with values={...} or name them in args"
        )
    return CompiledFunction(prog, arg_spec, shapes, backend, structure)


def _robot_size(args: Any) -> int | None:
    from ..model import Robot
    from .model import SymbolicRobot

    if isinstance(args, (Robot, SymbolicRobot)):
        return args.n
    if isinstance(args, (int, np.integer)) and not isinstance(args, bool):
        if args < 1:
            raise InputError(f"lambdify: a number of joints must be >= 1; got {args}")
        return int(args)
    return None


def _values(values: dict | None, where: str) -> dict:
    if not values:
        return {}
    out = {}
    for k, v in dict(values).items():
        if isinstance(k, str):
            k = sp.Symbol(k, real=True)
        if not isinstance(k, sp.Symbol):
            raise InputError(f"{where}: values must map symbols to numbers; got key {k!r}")
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise InputError(f"{where}: values[{k}] must be a number; got {v!r}") from None
        if not math.isfinite(x):
            raise InputError(f"{where}: values[{k}] must be finite; got {v!r}")
        out[k] = sp.Float(x)
    return out


def _lambdify_eom(
    eom: EquationsOfMotion, values: dict | None, backend: str, check: bool
) -> DynamicsFunction:
    n = eom.n
    robot = eom.robot
    given = _values(values, "lambdify")
    subs: dict = {}
    if robot is not None and robot.values:
        subs.update({s: sp.Float(v) for s, v in robot.values.items()})
    by_name = {
        s.name: s
        for s in (robot.parameters if robot is not None else free_symbols(eom.D, eom.C, eom.g))
    }
    for k, v in given.items():
        subs[by_name.get(k.name, k)] = v
    inputs = list(eom.q) + list(eom.qd)
    if eom.tape_outputs is not None:
        tape, outs = eom.tape_outputs
        prog = Program(inputs, outs, tape=tape, subs=subs)
    else:
        flat = [e.xreplace(subs) if subs else e for M in (eom.D, eom.C, eom.g) for e in M]
        prog = Program(inputs, flat)
    if prog.free:
        names = ", ".join(sorted(s.name for s in prog.free))
        raise InputError(
            f"lambdify: the equations use {names}; give them numbers with values={{...}}"
        )
    f = DynamicsFunction(prog, [("q", n), ("qd", n)], [(n, n), (n, n), (n,)], backend, "tuple")
    if check and robot is not None and robot.source is not None and not given:
        _check_against_kernels(f, robot.source, eom)
    return f


def _check_against_kernels(f: DynamicsFunction, robot: Any, eom: EquationsOfMotion) -> None:
    import armkit

    rng = np.random.default_rng(20261213)
    arm = eom.armature
    for _ in range(3):
        q = robot.random_q(seed=rng)
        qd = rng.normal(size=robot.n)
        D, C, g = f(q, qd)
        want = (
            armkit.mass_matrix(robot, q, armature=arm),
            armkit.coriolis_matrix(robot, q, qd),
            armkit.gravity_torques(robot, q),
        )
        for name, got, ref in zip("DCg", (D, C, g), want, strict=True):
            err = float(np.max(np.abs(got - ref))) / max(1.0, float(np.max(np.abs(ref))))
            if not err <= 1e-9:
                raise LambdifyCheckError(
                    f"lambdify: {name} of robot {robot.name!r} from backend {f.backend!r} "
                    f"differs from armkit's numeric kernel by {err:.3g} (relative) at q = "
                    f"{q.tolist()} (a bug: please report it)"
                )
