"""Fast numeric functions from formulas: :func:`lambdify`.

The expressions are written onto a tape (one line per distinct subexpression: their
common subexpressions shared, see :mod:`armkit.symbolic._tape`) and the tape is compiled:

- ``backend="llvm"`` (the default, :mod:`armkit.symbolic._llvm`): armkit writes the tape
  as LLVM IR and compiles it with llvmlite, numba's own binding to LLVM (always installed
  with numba), for this machine's CPU; a loop over a batch is compiled with it. A 7-joint
  arm's D, C and g (about 10,000-22,000 operations) compile in about 1 s and evaluate in
  about 6 us. The machine code is cached on disk (``$ARMKIT_CACHE_DIR/symbolic``, default
  ``~/.cache/armkit/symbolic``), so the next process loads it in milliseconds.
- ``backend="numba"`` (:mod:`armkit.symbolic._pysource`): the tape as Python source
  compiled by ``numba.njit(cache=True)`` (the functions can be called from your own njit
  code: ``f.kernel(x, y)``); numba's compiler takes about 1 ms per operation (about 10 s
  for such an arm) the first time, then loads from its cache.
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

import math
import threading
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import sympy as sp

from .._inputs import all_finite, as_float_array, check_finite, flag
from ..errors import InputError
from ._llvm import cache_dir, compile_llvm
from ._program import Program, Unsupported
from ._pysource import compile_numba, compile_python, compile_symengine
from ._tape import array_items, free_symbols, source_tape
from .eom import EquationsOfMotion

__all__ = [
    "BACKENDS",
    "CompiledFunction",
    "DynamicsFunction",
    "LambdifyCheckError",
    "cache_dir",
    "lambdify",
]

BACKENDS = ("auto", "llvm", "numba", "symengine", "python")


class LambdifyCheckError(RuntimeError):
    """A compiled function disagrees with armkit's numeric kernels (a bug: please report)."""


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
                single, batch, ir, self.cached = compile_llvm(prog)
            except Unsupported as e:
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
                single, batch, src = compile_numba(prog)
            except Unsupported as e:
                raise InputError(f"lambdify: backend 'numba' cannot compile {e}") from None
            x, y = self._x, self._y
            self._one = lambda: single(x, y)
            self._many = lambda X, Y, N: batch(X, Y)
            self.kernel = single
            return "numba", src
        if backend == "symengine":
            f, kind = compile_symengine(prog)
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
                single, batch, src = compile_python(prog)
            except Unsupported as e:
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
        k = len(self.args)
        if len(values) == 1 and k > 1 and all(size == 1 for _, size in self.args):
            # scalar arguments (args=robot.q: q1, q2, q3) given as one array f(q), (..., k)
            try:
                group = as_float_array(values[0], "the argument")
            except InputError:
                group = None
            if group is not None and group.ndim and group.shape[-1] == k:
                values = [group[..., i] for i in range(k)]
        if len(values) != len(self.args):
            names = ", ".join(n for n, _ in self.args)
            one = (
                f", or one array of {len(self.args)}"
                if len(self.args) > 1 and all(s == 1 for _, s in self.args)
                else ""
            )
            raise InputError(
                f"this function takes {len(self.args)} argument(s) ({names}){one}; got "
                f"{len(values)}"
            )
        arrays, shapes = [], []
        for (name, size), v in zip(self.args, values, strict=True):
            a = as_float_array(v, name)  # armkit's check: numbers, no bool, text, complex
            if size == 1 and (a.ndim == 0 or a.shape[-1] != 1):
                a = a[..., None]
            if a.ndim == 0 or a.shape[-1] != size:
                raise InputError(
                    f"{name} must have shape ({size},) or (..., {size}); got shape {a.shape}"
                )
            check_finite(a, name)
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
                [
                    np.broadcast_to(a, (*bshape, a.shape[-1])).reshape(N, a.shape[-1])
                    for a in arrays
                ],
                axis=1,
            )
            if arrays
            else np.zeros((N, 1))
        )
        X = np.ascontiguousarray(X)
        Y = np.empty((N, max(self.nout, 1)))
        if N == 0:  # an empty batch: an empty result of its shape
            return Y[:, : self.nout], bshape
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
        if not all_finite(y):
            raise self._nonfinite(values)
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
        s = y.dot(y)
        if s - s != 0.0 and not all_finite(y):  # a NaN or an infinity (or 1e200 squared)
            raise self._nonfinite(values)
        if self._structure == "one":
            shape = self._shapes[0]
            return y.reshape(shape) if shape else float(y[0])
        out = [y[a:b].reshape(shape) if shape else float(y[a]) for a, b, shape in self._slices]
        return tuple(out) if self._structure == "tuple" else out

    def _nonfinite(self, values: tuple) -> InputError:
        big = max((float(np.max(np.abs(as_float_array(v, "x")), initial=0.0))
                   for v in values), default=0.0)  # fmt: skip
        return InputError(
            f"this function's result is NaN or beyond float64's range (|x| > 1.8e308) for "
            f"inputs up to {big:.3g} in size; scale them down (an angle of 1e308 rad has no "
            "meaningful sine)"
        )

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
    check = flag(check, "lambdify: check")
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
    source = source_tape(flat)
    if source is not None:  # a robot's results as derived: compile the tape they came from
        prog = Program(inputs, source[1], tape=source[0], subs=subs)
    else:
        prog = Program(inputs, [e.xreplace(subs) if subs else e for e in flat])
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
