"""The ``llvm`` backend of :func:`armkit.symbolic.lambdify`: a program written as LLVM IR
and compiled by llvmlite (numba's binding to LLVM) for this machine's CPU, with a loop over
a batch; the machine code is cached on disk (:func:`cache_dir`)."""

from __future__ import annotations

import ctypes
import hashlib
import os
import struct
import threading
from pathlib import Path
from typing import Any

import sympy as sp

from ..errors import InputError
from ._program import Program, Unsupported, named

__all__ = ["cache_dir", "compile_llvm"]

INTRINSICS = {sp.sin: "sin", sp.cos: "cos", sp.exp: "exp", sp.log: "log", sp.Abs: "fabs"}
LIBM_UNARY = {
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
        if f in INTRINSICS:
            return self._call(INTRINSICS[f], self._value(e.args[0]))
        if f in LIBM_UNARY:
            return self._call(LIBM_UNARY[f], self._value(e.args[0]), intrinsic=False)
        if f is sp.atan2:
            return self._call(
                "atan2", self._value(e.args[0]), self._value(e.args[1]), intrinsic=False
            )
        raise Unsupported(f.__name__)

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


_LLVM_LOCK = threading.Lock()
_LLVM_READY = False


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


_MAGIC = b"armkit-llvm-object-1\n"


def _read_cached(path: Path | None) -> bytes | None:
    """A cached object file, if it is there whole: it is stored after its SHA-256, so a
    truncated or damaged file is compiled again instead of being handed to LLVM."""
    if path is None:
        return None
    try:
        data = path.read_bytes()
    except OSError:
        return None
    head = len(_MAGIC) + 32
    if len(data) <= head or not data.startswith(_MAGIC):
        return None
    digest, obj = data[len(_MAGIC) : head], data[head:]
    return obj if hashlib.sha256(obj).digest() == digest else None


def _write_cached(path: Path, obj: bytes) -> None:
    try:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(_MAGIC + hashlib.sha256(obj).digest() + obj)
        os.replace(tmp, path)  # whole or not at all
    except OSError:
        pass


def compile_llvm(prog: Program) -> tuple[Any, Any, str, bool]:
    """``(single, batch, ir, cached)``: ctypes functions of the compiled program."""
    llvm = _llvm()
    ir, name = named(_IR(prog, "NAME").text())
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
        obj = _read_cached(obj_path)
        if obj is not None:
            engine = llvm.create_mcjit_compiler(llvm.parse_assembly(""), tm)
            engine.add_object_file(llvm.ObjectFileRef.from_data(obj))
            cached = True
        else:
            mod = llvm.parse_assembly(ir)
            mod.verify()
            _optimize(llvm, tm, mod)
            engine = llvm.create_mcjit_compiler(mod, tm)
            if obj_path is not None:
                _write_cached(obj_path, tm.emit_object(mod))
        engine.finalize_object()
        one = engine.get_function_address(name)
        many = engine.get_function_address(f"{name}_batch")
    if not one or not many:  # pragma: no cover
        raise RuntimeError("lambdify: LLVM did not produce the compiled function")
    single = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(one)
    batch = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int64)(many)
    # the machine code lives as long as the functions that call it (no process-wide list)
    single.engine = batch.engine = engine
    return single, batch, ir, cached
