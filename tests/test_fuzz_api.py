"""Fuzz every public function (``armkit.__all__``, ``armkit.plot``, the methods of Robot,
Link and Wrench): each argument in turn gets every class of value its kind has
(tests/fuzzing.py: dtypes, shapes, scales, special values, things that are not arrays),
the others staying valid, and the outcome must be an ArmkitError with a short message, or
a finite result of the promised shape whose flags are true. A function added to the API
is fuzzed too: its parameters' kinds come from their names (``KIND_OF``), and a name
armkit does not know fails ``test_every_public_name_is_fuzzed`` until it is added here.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armkit
from fuzzing import (
    COUNT_VALUES,
    FLAG_VALUES,
    LINK_VALUES,
    NUMBER_VALUES,
    ROWS_VALUES,
    SEED_VALUES,
    STRING_VALUES,
    Bad,
    Ctx,
    arrays_like,
    attempt,
    check_capacity,
    check_finite,
    check_ik,
    check_report,
    check_velocity_solution,
    ctx,
    junk,
)

DATA_URDF = Path(__file__).parent / "data" / "urdf" / "panda.urdf"

# --------------------------------------------------------------------- argument kinds
#: The kind of a parameter, by its name (a new function's parameters are read this way).
KIND_OF = {
    "robot": "robot",
    "source": "robot",
    "q": "q",
    "q0": "q",
    "qd": "q",
    "qdd": "q",
    "tau": "q",
    "path": "path",
    "T_target": "T",
    "T": "T",
    "target": "T",
    "J": "J",
    "xdot": "xdot",
    "F": "F",
    "wrench": "F",
    "link": "link",
    "point": "point",
    "rows": "rows",
    "frame": "frame",
    "method": "method",
    "representation": "representation",
    "mass": "mass",
    "payload": "payload",
    "direction": "vec3",
    "tau_max": "limits",
    "out": "out",
    "angles": "vec3",
    "f": "function",
    "secondary": "secondary",
    "z": "z",
    "step": "number",
    "tol": "number",
    "dt": "number",
    "duration": "number",
    "gain": "number",
    "damping": "number",
    "rcond": "number",
    "cond_max": "number",
    "cond_warn": "number",
    "rtol": "number",
    "atol": "number",
    "max_iter": "count",
    "restarts": "count",
    "seed": "seed",
    "applied": "flag",
    "friction": "flag",
    "armature": "flag",
    "joint_limits": "flag",
    "speed_limits": "flag",
    "refine": "flag",
    "include_gravity": "flag",
    "strict": "flag",
}


def values(kind: str, c: Ctx, spec: Spec) -> list[tuple[str, Any]]:
    """Every class of value for an argument of ``kind`` (the valid one first)."""
    n, robot = c.n, c.robot
    if kind == "robot":
        return [
            ("valid", robot),
            ("a robot's name", "puma560"),
            ("None", None),
            ("object", object()),
            ("packed array", robot.packed.copy()),
            ("a Link", armkit.Link()),
            ("dict", {"links": []}),
            ("another robot", ctx("planar-2r" if n != 2 else "puma560").robot),
        ]
    if kind in ("q", "z"):
        return arrays_like(c.q if kind == "q" else np.zeros(n))
    if kind == "path":
        return arrays_like(np.linspace(c.q, c.q + 0.4, 5))
    if kind == "T":
        bent = c.T.copy()
        bent[:3, :3] *= 1.1
        mirror = c.T.copy()
        mirror[:3, 0] *= -1
        row = c.T.copy()
        row[3, 0] = 1.0
        far = c.T.copy()
        far[:3, 3] = 1e308
        return [
            *arrays_like(c.T),
            ("batch", armkit.fk(robot, c.Q)),
            ("scaled rotation", bent),
            ("reflection", mirror),
            ("last row", row),
            ("translation 1e308", far),
            ("3x3", c.T[:3, :3]),
        ]
    if kind == "J":
        return [
            *arrays_like(c.J),
            ("rank-deficient", np.vstack([c.J[:3], np.zeros((3, n))])),
            ("1e-320 I", 1e-320 * np.eye(6)),
            ("1e300 and 1e-300", np.array([[1e300, 0.0], [0.0, 1e-300], [0.0, 0.0]])),
            ("zeros", np.zeros((6, n))),
            ("(6, 0)", np.zeros((6, 0))),
            ("(0, 6, n)", np.zeros((0, 6, n))),
            ("batch", armkit.jacobian(robot, c.Q)),
            ("tall", c.J[:, :2]),
            ("fat", c.J[:2]),
        ]
    if kind == "xdot":
        m = spec.rows_of_xdot(c)
        return arrays_like(np.linspace(0.1, -0.1, m))
    if kind == "F":
        return [
            *arrays_like(np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])),
            ("Wrench", armkit.Wrench([0, 0, -1])),
            ("Wrench at a point", armkit.Wrench([0, 0, -1], point=[0.1, 0.0, 0.3])),
            ("Wrench at 1e308", armkit.Wrench([1.0, 0, 0], point=[1e308, 0, 0])),
            ("Wrench of 1e308", armkit.Wrench([1e308, 1e308, 0], point=[-1e308, 0, 0])),
            (
                "Wrench in other axes",
                armkit.Wrench([1, 0, 0], frame="tool", R_world_frame=c.T[:3, :3]),
            ),
        ]
    if kind == "link":
        return [(lab, v) for lab, v in LINK_VALUES] + [("a name", robot.link_names[-1])]
    if kind == "point":
        return [("None", None), *arrays_like(np.array([0.0, 0.0, 0.1]))]
    if kind == "rows":
        return ROWS_VALUES
    if kind == "frame":
        return [
            ("world", "world"),
            ("ee", "ee"),
            ("local", "local"),
            ("bogus", "bogus"),
            ("None", None),
            ("3", 3),
            ("list", ["ee"]),
        ]
    if kind == "method":
        return [(m, m) for m in ("auto", "inverse", "left_pinv", "right_pinv", "svd", "damped")] + [
            ("bogus", "bogus"),
            ("None", None),
            ("array", np.array(["svd", "auto"])),
            ("3", 3),
        ]
    if kind == "representation":
        return [("rpy", "rpy"), ("zyz", "zyz"), ("xyz", "xyz"), ("None", None), ("list", ["rpy"])]
    if kind == "mass":
        return [("1 kg", 1.0), ("a Payload", armkit.Payload(2.0)), ("'abc'", "abc"), *NUMBER_VALUES]
    if kind == "payload":
        return [
            ("None", None),
            ("2 kg", 2.0),
            ("Payload at a link point", armkit.Payload(1.0, link=2, point=[0.1, 0, 0])),
            ("Payload of 1e308", armkit.Payload(1e308)),
            ("Payload far away", armkit.Payload(1.0, point=[1e200, 0, 0])),
            ("Payload on link 0", armkit.Payload(1.0, link=0)),
            ("Payload on a link not there", armkit.Payload(1.0, link=99)),
            *NUMBER_VALUES,
        ]
    if kind == "vec3":
        return arrays_like(np.array([0.1, -0.2, 0.3]))
    if kind == "limits":
        return [("None", None), *arrays_like(np.full(n, 100.0))]
    if kind == "out":
        good = np.empty(spec.out_shape(c))
        ro = np.empty(spec.out_shape(c))
        ro.setflags(write=False)
        wide = np.empty((*spec.out_shape(c)[:-1], 2 * spec.out_shape(c)[-1]))
        return [
            ("None", None),
            ("valid", good),
            ("wrong shape", np.empty((2, 3))),
            ("float32", np.empty(spec.out_shape(c), dtype=np.float32)),
            ("read-only", ro),
            ("strided", wide[..., ::2]),
            ("list", [0.0]),
            ("the input itself", "alias"),
        ]
    if kind == "function":
        return [
            ("sin", np.sin),
            ("returns a scalar", lambda q: float(np.sum(q**2))),
            ("returns NaN", lambda q: q * np.nan),
            ("returns text", lambda q: "x"),
            ("returns changing lengths", lambda q: np.zeros(1 + int(q[0] > 0.1))),
            ("returns complex", lambda q: q + 1j),
            ("returns 1e308", lambda q: q * 1e308 + 1e308),
            ("returns (2, 3) then (3, 2)", Alternating((2, 3), (3, 2))),
            ("returns (6,) then (2, 3)", Alternating((6,), (2, 3))),
            ("returns a scalar then (1,)", Alternating((), (1,))),
            ("not callable", 3),
            ("None", None),
        ]
    if kind == "secondary":
        return [
            ("None", None),
            ("joint_limits", "joint_limits"),
            ("manipulability", "manipulability"),
            ("bogus", "bogus"),
            *arrays_like(np.zeros(n)),
        ]
    if kind == "number":
        return NUMBER_VALUES
    if kind == "count":
        return COUNT_VALUES
    if kind == "seed":
        return SEED_VALUES
    if kind in ("flag", "optflag"):  # optflag: True, False or None (None: the default)
        return FLAG_VALUES
    if kind == "string":
        return STRING_VALUES
    if kind == "junk":
        return junk()
    raise KeyError(kind)


# ---------------------------------------------------------------------------- the specs
@dataclasses.dataclass
class Spec:
    """How to call one public function: its robot, its arguments (name: kind, with the
    valid value used while another argument is fuzzed), the shape of its result from the
    batch shape of its batched arguments, and a check that its flags are true."""

    fn: Callable[..., Any]
    robot: str = "puma560"
    args: tuple[str, ...] = ()  # positional parameter names
    kwargs: tuple[str, ...] = ()  # keyword parameter names fuzzed (others left default)
    valid: dict[str, Any] = dataclasses.field(default_factory=dict)  # overrides
    shape: Callable[[Ctx, tuple[int, ...]], tuple[int, ...]] | None = None
    batched: tuple[str, ...] = ()
    truth: Callable[[str, dict[str, Any], Any], None] | None = None
    kinds: dict[str, str] = dataclasses.field(default_factory=dict)  # overrides of KIND_OF
    slow: bool = False  # draws or integrates: fewer classes of value

    def kind(self, name: str) -> str:
        return self.kinds.get(name) or KIND_OF.get(name, "junk")

    def rows_of_xdot(self, c: Ctx) -> int:
        return 6

    def out_shape(self, c: Ctx) -> tuple[int, ...]:
        assert self.shape is not None
        return self.shape(c, ())

    def valid_value(self, name: str, c: Ctx) -> Any:
        """The value an argument has while another is fuzzed: the spec's, else the
        function's default, else the first (valid) value of its kind."""
        if name in self.valid:
            v = self.valid[name]
            return v(c) if callable(v) and not isinstance(v, (type, np.ufunc)) else v
        try:
            default = inspect.signature(self.fn).parameters[name].default
        except (KeyError, ValueError, TypeError):
            default = inspect.Parameter.empty
        if default is not inspect.Parameter.empty:
            return default
        return _extra_values(self.kind(name), c, self)[0][1]


def _batch_settings_truth(label: str, a: dict[str, Any], settings: Any) -> None:
    from armkit import _batch

    with settings:
        if a.get("threads") is not None and _batch.threads() != a["threads"]:
            raise Bad(f"{label}: {_batch.threads()} threads within the block")


def _velocity_truth(label: str, a: dict[str, Any], sol: Any) -> None:
    check_velocity_solution(label, sol, a["J"], a["xdot"])


def _joint_velocity_truth(label: str, a: dict[str, Any], sol: Any) -> None:
    from armkit._inputs import task_rows

    J = armkit.jacobian(
        a["robot"], a["q"], link=a.get("link"), point=a.get("point"), frame=a.get("frame", "world")
    )
    idx = list(task_rows(a.get("rows")))
    x = np.asarray(a["xdot"], dtype=float)
    if x.shape[-1] == 6 and len(idx) != 6:
        x = x[..., idx]
    if a.get("secondary") is None:
        check_velocity_solution(label, sol, J[..., idx, :], x)


def _wrench_truth(label: str, a: dict[str, Any], sol: Any) -> None:
    from armkit._inputs import task_rows

    J = armkit.jacobian(a["robot"], a["q"], link=a.get("link"), point=a.get("point"))
    A = np.swapaxes(J[..., list(task_rows(a.get("rows"))), :], -1, -2)
    check_velocity_solution(label, sol.solution, A, a["tau"])


def _report_truth(label: str, a: dict[str, Any], rep: Any) -> None:
    check_report(label, rep)
    for part in (rep.linear, rep.angular):
        if part is not None:
            check_report(label + " (part)", part)
    assert isinstance(rep.explain(), str)


def _ellipsoid_truth(label: str, a: dict[str, Any], fe: Any) -> None:
    unbounded = bool(np.isinf(fe.radii).any())
    if fe.is_singular != unbounded or fe.is_singular != (fe.rank < len(fe.radii)):
        raise Bad(f"{label}: is_singular={fe.is_singular}, rank {fe.rank}, radii {fe.radii}")
    if unbounded and "unbounded" not in fe.explain():
        raise Bad(f"{label}: infinite radii that explain() does not mention")


#: Values no function may take (the result would mean nothing), whatever the argument.
MUST_REFUSE = {
    "returns (2, 3) then (3, 2)",
    "returns (6,) then (2, 3)",
    "returns a scalar then (1,)",
}


class Alternating:
    """A function whose value changes shape from one call to the next."""

    def __init__(self, *shapes: tuple[int, ...]) -> None:
        self.shapes, self.calls = shapes, 0

    def __call__(self, q: np.ndarray) -> np.ndarray:
        self.calls += 1
        return np.full(self.shapes[self.calls % len(self.shapes)], float(np.sum(q)))


def _ik_truth(label: str, a: dict[str, Any], res: Any) -> None:
    check_ik(label, res, a["robot"], a["T_target"], a.get("link"), a.get("point"))


def _capacity_truth(label: str, a: dict[str, Any], cap: Any) -> None:
    check_capacity(label, cap)


def _motion_truth(label: str, a: dict[str, Any], m: Any) -> None:
    if a.get("target") is not None and m.reached:
        tol = a.get("tol") or 1e-6
        if not m.error[-1] < tol:
            raise Bad(f"{label}: reached with a final error {m.error[-1]}")
    assert isinstance(m.explain(), str)


def _trajectory_truth(label: str, a: dict[str, Any], tr: Any) -> None:
    n = a["robot"].n
    if tr.q.ndim != 2 or tr.q.shape[1] != n or tr.t.shape != tr.q.shape[:1]:
        raise Bad(f"{label}: a trajectory of shape {tr.q.shape}")
    for field in ("t", "q", "qd", "qdd", "tau", "energy"):
        if not np.all(np.isfinite(getattr(tr, field))):
            raise Bad(f"{label}: {field} is not finite")
    assert isinstance(repr(tr), str)


def _scan_truth(label: str, a: dict[str, Any], scan: Any) -> None:
    if scan.singular and not scan.sigma <= 1e-9 * scan.report.singular_values[0] + 1e-300:
        raise Bad(f"{label}: singular with sigma {scan.sigma}")
    assert isinstance(str(scan), str) and len(repr(scan)) < 300


@dataclasses.dataclass
class RegressorSpec(Spec):
    """The regressor's width depends on its flags: its truth checks the shape, and an
    ``out`` is for the default columns (10 per link)."""

    def out_shape(self, c: Ctx) -> tuple[int, ...]:
        return (c.n, 10 * c.n)


def _regressor_truth(label: str, a: dict[str, Any], Y: Any) -> None:
    n = a["robot"].n
    width = 10 + 2 * bool(a.get("friction")) + bool(a.get("armature"))
    batch = np.broadcast_shapes(*(np.shape(a[k])[:-1] for k in ("q", "qd", "qdd")))
    if np.shape(Y) != (*batch, n, n * width):
        raise Bad(f"{label}: a regressor of shape {np.shape(Y)}")


def _parameters_truth(label: str, a: dict[str, Any], p: Any) -> None:
    width = 10 + 2 * bool(a.get("friction")) + bool(a.get("armature"))
    if p.values.shape != (a["robot"].n * width,) or len(p.names) != p.values.size:
        raise Bad(f"{label}: {p.values.shape} parameters")
    p.to_robot()


def _base_truth(label: str, a: dict[str, Any], b: Any) -> None:
    if not 0 < b.count <= b.matrix.shape[1] or b.matrix.shape[0] != b.count:
        raise Bad(f"{label}: {b.count} base parameters, matrix {b.matrix.shape}")
    assert len(b.expressions()) == b.count and isinstance(str(b), str)


def _identify_data(c: Ctx) -> dict[str, Any]:
    """Noise-free samples of a planar 2R along a few harmonics (what identify is given)."""
    t = np.linspace(0.0, 4.0, 200)
    q = np.stack([np.sin(1.3 * t) + 0.4 * np.sin(3.1 * t), np.cos(0.9 * t) * 1.2], axis=1)
    qd = np.gradient(q, t, axis=0)
    qdd = np.gradient(qd, t, axis=0)
    links = tuple(lk.replace(viscous=0.3, coulomb=0.2) for lk in c.robot.links)
    robot = c.robot.replace(links=links)
    return {"t": t, "q": q, "qd": qd, "qdd": qdd, "tau": armkit.inverse_dynamics(robot, q, qd, qdd)}


def _identify_truth(label: str, a: dict[str, Any], ident: Any) -> None:
    if ident.beta.shape != (ident.base.count,) or not np.all(np.isfinite(ident.std)):
        raise Bad(f"{label}: beta {ident.beta.shape}, std {ident.std}")
    tau = ident.predict(np.zeros(2), np.zeros(2), np.zeros(2))
    if tau.shape != (2,) or not np.all(np.isfinite(tau)):
        raise Bad(f"{label}: predicted {tau}")
    assert isinstance(ident.table(), str)


def _excitation_truth(label: str, a: dict[str, Any], e: Any) -> None:
    _, q, qd, _ = e.sampled(0.01)
    lo, hi = (np.array([lk.qlim[k] for lk in a["robot"].links]) for k in (0, 1))
    if not (np.isfinite(e.condition) and np.all(q >= lo) and np.all(q <= hi)):
        raise Bad(f"{label}: condition {e.condition}, q in [{q.min()}, {q.max()}]")
    np.testing.assert_allclose(qd[0], 0.0, atol=1e-9)


@functools.cache
def _upright() -> Any:
    """The linear model of the planar elbow arm upright (gravity -y)."""
    return armkit.linearize(armkit.load("planar-2r"), np.array([np.pi / 2, 0.0]))


def _still(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A path that stays at the identity pose."""
    return np.eye(4), np.zeros(6), np.zeros(6)


def _linear_truth(label: str, a: dict[str, Any], lm: Any) -> None:
    n = a["robot"].n
    if lm.A.shape != (2 * n, 2 * n) or lm.B.shape != (2 * n, n):
        raise Bad(f"{label}: A {lm.A.shape}, B {lm.B.shape}")
    check_finite(label, lm.eigenvalues.real)
    assert isinstance(lm.is_equilibrium, bool) and isinstance(repr(lm), str)


def _matrices_truth(count: int, label: str, a: dict[str, Any], result: Any) -> None:
    """The derivatives of the dynamics: ``count`` matrices ``(..., n, n)`` of one shape."""
    n = a["robot"].n
    if not isinstance(result, tuple) or len(result) != count:
        raise Bad(f"{label}: expected {count} matrices, got {type(result).__name__}")
    for m in result:
        if m.shape[-2:] != (n, n) or m.shape != result[0].shape:
            raise Bad(f"{label}: a derivative of shape {m.shape}")


def joint(shape: tuple[int, ...]) -> Callable[[Ctx, tuple[int, ...]], tuple[int, ...]]:
    """The result's shape: the batch shape, then ``shape`` (``-1`` standing for n, ``-2`` for
    n + 1)."""

    def f(c: Ctx, batch: tuple[int, ...]) -> tuple[int, ...]:
        return (*batch, *(c.n if d == -1 else c.n + 1 if d == -2 else d for d in shape))

    return f


R, Q = ("robot", "q")
DYN = ("wrench", "applied", "payload", "friction", "armature", "out")
LP = ("link", "point")
URDF2 = lambda c: armkit.dumps_urdf(ctx("planar-2r").robot)  # noqa: E731
STRINGS = {"data": "string", "source": "string", "tip": "string", "base": "string"}
# fmt: off
SPECS: dict[str, Spec] = {
    "fk": Spec(armkit.fk, args=(R, Q), kwargs=("out",), shape=joint((4, 4)), batched=("q",)),
    "fk_all": Spec(armkit.fk_all, robot="stanford", args=(R, Q), kwargs=("out",),
                   shape=joint((-2, 4, 4)), batched=("q",)),
    "jacobian": Spec(armkit.jacobian, robot="panda-urdf", args=(R, Q),
                     kwargs=(*LP, "frame", "out"), shape=joint((6, -1)), batched=("q",)),
    "jacobian_numeric": Spec(armkit.jacobian_numeric, args=(R, Q), kwargs=(*LP, "frame", "step"),
                             shape=joint((6, -1)), batched=("q",)),
    "jacobian_of": Spec(armkit.jacobian_of, args=("f", "q"), kwargs=("step",),
                        valid={"f": np.sin}),
    "analytic_jacobian": Spec(armkit.analytic_jacobian, args=(R, Q, "representation"),
                              kwargs=(*LP, "tol"), shape=joint((6, -1)), batched=("q",)),
    "euler_rate_matrix": Spec(armkit.euler_rate_matrix, args=("angles", "representation"),
                              shape=lambda c, b: (*b, 3, 3), batched=("angles",)),
    "mass_matrix": Spec(armkit.mass_matrix, args=(R, Q), kwargs=("payload", "armature", "out"),
                        shape=joint((-1, -1)), batched=("q",)),
    "christoffel": Spec(armkit.christoffel, robot="stanford", args=(R, Q),
                        kwargs=("payload", "out"), shape=joint((-1, -1, -1)), batched=("q",)),
    "coriolis_matrix": Spec(armkit.coriolis_matrix, args=(R, Q, "qd"), kwargs=("payload", "out"),
                            shape=joint((-1, -1)), batched=("q", "qd")),
    "inverse_dynamics": Spec(armkit.inverse_dynamics, args=(R, Q, "qd", "qdd"), kwargs=DYN,
                             shape=joint((-1,)), batched=("q", "qd", "qdd", "wrench")),
    "forward_dynamics": Spec(armkit.forward_dynamics, robot="stanford", args=(R, Q, "qd", "tau"),
                             kwargs=DYN, shape=joint((-1,)),
                             batched=("q", "qd", "tau", "wrench")),
    "forward_dynamics@chain-30": Spec(armkit.forward_dynamics, robot="chain-30",
                                      args=(R, Q, "qd", "tau"), kwargs=DYN, shape=joint((-1,)),
                                      batched=("q", "qd", "tau", "wrench")),  # articulated
    "kinetic_energy": Spec(armkit.kinetic_energy, args=(R, Q, "qd"),
                           kwargs=("payload", "armature"), shape=joint(()), batched=("q", "qd")),
    "potential_energy": Spec(armkit.potential_energy, args=(R, Q), kwargs=("payload",),
                             shape=joint(()), batched=("q",)),
    "lagrangian": Spec(armkit.lagrangian, args=(R, Q, "qd"), kwargs=("payload", "armature"),
                       shape=joint(()), batched=("q", "qd")),
    "gravity_torques": Spec(armkit.gravity_torques, robot="stanford", args=(R, Q),
                            shape=joint((-1,)), batched=("q",)),
    "joint_torques": Spec(armkit.joint_torques, args=(R, Q, "F"), kwargs=(*LP, "applied"),
                          shape=joint((-1,)), batched=("q", "F")),
    "inverse_dynamics_derivatives": Spec(
        armkit.inverse_dynamics_derivatives, args=(R, Q, "qd", "qdd"), kwargs=DYN[:-1],
        batched=("q", "qd", "qdd", "wrench"), truth=lambda *a: _matrices_truth(2, *a)),
    "forward_dynamics_derivatives": Spec(
        armkit.forward_dynamics_derivatives, robot="stanford", args=(R, Q, "qd", "tau"),
        kwargs=DYN[:-1], batched=("q", "qd", "tau", "wrench"),
        truth=lambda *a: _matrices_truth(3, *a)),
    "jacobian_derivative": Spec(armkit.jacobian_derivative, robot="panda-urdf", args=(R, Q, "qd"),
                                kwargs=(*LP, "frame"), shape=joint((6, -1)), batched=("q", "qd")),
    "bias_acceleration": Spec(armkit.bias_acceleration, args=(R, Q, "qd"), kwargs=(*LP, "frame"),
                              shape=joint((6,)), batched=("q", "qd")),
    "linearize": Spec(armkit.linearize, robot="planar-2r", args=(R, "q0"),
                      kwargs=("qd0", "tau0", "friction", "armature"),
                      kinds={"qd0": "q", "tau0": "q"}, truth=_linear_truth),
    "LinearModel.lqr": Spec(lambda Q, R: _upright().lqr(Q, R), robot="planar-2r", args=("Q", "R"),
                            valid={"Q": np.eye(4), "R": np.eye(2)}),
    "LQR": Spec(lambda model, Q, R, tau_max: armkit.LQR(model, Q, R, tau_max=tau_max),
                robot="planar-2r", args=("model", "Q", "R", "tau_max"),
                valid={"model": lambda c: _upright(), "Q": np.eye(4), "R": np.eye(2),
                       "tau_max": None}),
    "ResolvedAcceleration": Spec(
        lambda robot, path, kp, kd, rows, kn, damping: armkit.ResolvedAcceleration(
            robot, path, kp, kd, rows=rows, kn=kn, damping=damping),
        robot="planar-3r", args=(R, "path_of_t", "kp", "kd", "rows", "kn", "damping"),
        kinds={"path_of_t": "junk", "kp": "number", "kd": "number", "kn": "number"},
        valid={"path_of_t": lambda c: _still, "kp": 100.0,
               "kd": 20.0, "rows": None, "kn": 1.0, "damping": 1e-6}),
    "payload_torques": Spec(armkit.payload_torques, args=(R, Q, "mass"), kwargs=LP,
                            shape=joint((-1,)), batched=("q",)),
    "payload_capacity": Spec(armkit.payload_capacity, robot="ur5", args=(R, Q),
                             kwargs=(*LP, "tau_max", "include_gravity"), truth=_capacity_truth),
    "force_capacity": Spec(armkit.force_capacity, robot="ur5", args=(R, Q, "direction"),
                           kwargs=(*LP, "tau_max", "include_gravity"), truth=_capacity_truth),
    "force_ellipsoid": Spec(armkit.force_ellipsoid, args=(R, Q), kwargs=("rows", *LP, "rtol"),
                            truth=_ellipsoid_truth),
    # at a singular configuration (the elbow stretched): unbounded radii, flagged
    "force_ellipsoid@singular": Spec(armkit.force_ellipsoid, robot="planar-2r", args=(R, Q),
                                     kwargs=("rows", *LP, "rtol"),
                                     valid={"q": np.array([0.3, 0.0]), "rows": "x,y"},
                                     truth=_ellipsoid_truth),
    "wrench_from_torques": Spec(armkit.wrench_from_torques, robot="panda", args=(R, Q, "tau"),
                                kwargs=(*LP, "rows", "method", "rcond"), truth=_wrench_truth),
    "solve_velocity": Spec(armkit.solve_velocity, args=("J", "xdot"),
                           kwargs=("method", "damping", "rcond", "z", "cond_max"),
                           truth=_velocity_truth),
    "joint_velocity": Spec(armkit.joint_velocity, args=(R, Q, "xdot"),
                           kwargs=("rows", *LP, "frame", "method", "damping", "rcond",
                                   "secondary", "gain"),
                           truth=_joint_velocity_truth),
    "left_pinv": Spec(armkit.left_pinv, args=("J",)),
    "right_pinv": Spec(armkit.right_pinv, args=("J",), valid={"J": lambda c: c.J[:3]}),
    "null_space": Spec(armkit.null_space, robot="panda", args=("J",), kwargs=("rcond",)),
    "null_space_projector": Spec(armkit.null_space_projector, robot="panda", args=("J",),
                                 kwargs=("rcond",)),
    "joint_limit_gradient": Spec(armkit.joint_limit_gradient, robot="scara", args=(R, Q),
                                 shape=joint((-1,)), batched=("q",)),
    "manipulability_gradient": Spec(armkit.manipulability_gradient, args=(R, Q),
                                    kwargs=("rows", *LP, "step"), shape=joint((-1,)),
                                    batched=("q",)),
    # the Stanford arm's prismatic joint: at q = 1e308 the product of the singular values
    # is beyond float64's range
    "singularity@stanford": Spec(armkit.singularity, robot="stanford", args=("source", "q"),
                                 kwargs=("rows", *LP, "rcond"), truth=_report_truth),
    "singularity": Spec(armkit.singularity, args=("source", "q"), kwargs=("rows", *LP, "rcond"),
                        truth=_report_truth),
    "singular_values": Spec(armkit.singular_values, args=("source", "q"), kwargs=("rows", *LP)),
    "manipulability": Spec(armkit.manipulability, args=("source", "q"), kwargs=("rows", *LP)),
    "condition_number": Spec(armkit.condition_number, args=("source", "q"),
                             kwargs=("rows", *LP)),
    "is_singular": Spec(armkit.is_singular, args=("source", "q"), kwargs=("rows", *LP, "rcond")),
    "nearest_singularity": Spec(armkit.nearest_singularity, robot="planar-2r", args=(R, "path"),
                                kwargs=("rows", *LP, "rcond", "refine"), valid={"rows": "x,y"},
                                truth=_scan_truth),
    "ik": Spec(armkit.ik, args=(R, "T_target"),
               kwargs=("q0", "rows", *LP, "tol", "max_iter", "restarts", "joint_limits", "seed",
                       "damping"),
               valid={"restarts": 2}, truth=_ik_truth),
    "pose_error": Spec(armkit.pose_error, args=("T_target", "T"),
                       valid={"T": lambda c: armkit.fk(c.robot, c.q + 0.01)}),
    "resolved_rate": Spec(armkit.resolved_rate, robot="planar-3r", args=(R, "q0"),
                          kwargs=("target", "rows", "dt", "duration", "gain", "damping", "tol",
                                  "cond_warn", "joint_limits", "speed_limits"),
                          valid={"target": lambda c: armkit.fk(c.robot, c.q + 0.05),
                                 "rows": "x,y", "dt": 0.02, "duration": 0.1},
                          truth=_motion_truth),
    "simulate": Spec(armkit.simulate, robot="planar-2r", args=(R, "q0"),
                     kwargs=("qd0", "duration", "tau", "method", "dt", "rtol", "atol",
                             "friction", "armature", "joint_limits", "progress"),
                     valid={"duration": 0.02, "method": "rk4", "dt": 1e-3, "progress": False,
                            "joint_limits": "stop"},
                     kinds={"method": "string", "joint_limits": "string", "progress": "flag",
                            "qd0": "q"},
                     truth=_trajectory_truth, slow=True),
    "batch_settings": Spec(armkit.batch_settings, kwargs=("threads", "progress"),
                           kinds={"threads": "count", "progress": "optflag"},
                           truth=_batch_settings_truth),
    "load": Spec(armkit.load, args=("name_or_path",), kwargs=("tip", "base", "strict"),
                 kinds={"name_or_path": "loadpath", "tip": "string", "base": "string"},
                 valid={"name_or_path": "planar-2r"}),
    "loads": Spec(armkit.loads, args=("text", "source"), kwargs=("strict",),
                  kinds={"text": "string", "source": "string"},
                  valid={"text": "links:\n  - {joint: revolute, a: 1}\n", "source": "<t>"}),
    "loads_urdf": Spec(armkit.loads_urdf, args=("data", "source"),
                       kwargs=("tip", "base", "strict"), kinds=STRINGS,
                       valid={"data": URDF2, "source": "<u>"}),
    "read_urdf": Spec(armkit.read_urdf, args=("data", "source"), kwargs=("tip", "base", "strict"),
                      kinds=STRINGS, valid={"data": URDF2, "source": "<u>"}),
    "dumps": Spec(armkit.dumps, robot="panda-urdf", args=(R,)),
    "dumps_urdf": Spec(armkit.dumps_urdf, args=(R,)),
    "save": Spec(armkit.save, args=(R, "path"), kinds={"path": "savepath"},
                 valid={"path": "SAVE"}),
    "regressor": RegressorSpec(armkit.regressor, args=(R, Q, "qd", "qdd"),
                               kwargs=("friction", "armature", "out"), truth=_regressor_truth),
    "inertial_parameters": Spec(armkit.inertial_parameters, args=(R,),
                                kwargs=("friction", "armature"), truth=_parameters_truth),
    "base_parameters": Spec(armkit.base_parameters, robot="planar-2r", args=(R,),
                            kwargs=("friction", "armature", "samples", "seed"),
                            kinds={"samples": "count"}, truth=_base_truth),
    "identify": Spec(armkit.identify, robot="planar-2r", args=(R, "data"),
                     kwargs=("method", "friction", "armature", "physical", "cutoff"),
                     valid={"data": _identify_data, "physical": False},
                     kinds={"data": "junk", "method": "string", "physical": "flag",
                            "cutoff": "number"},
                     truth=_identify_truth),
    "excitation_trajectory": Spec(
        armkit.excitation_trajectory, robot="planar-2r", args=(R,),
        kwargs=("duration", "harmonics", "samples", "margin", "friction", "armature", "starts",
                "iterations", "seed"),
        valid={"duration": 2.0, "harmonics": 3, "samples": 20, "starts": 2, "iterations": 0},
        kinds={"harmonics": "count", "samples": "count", "margin": "number", "starts": "count",
               "iterations": "count"},
        truth=_excitation_truth),
}


# ----------------------------------------------- classes and their methods, as callables
def _methods(c: Ctx) -> dict[str, Spec]:
    """Robot, Link, Wrench and Payload: constructors and methods."""
    robot = c.robot
    w = armkit.Wrench([1.0, 2.0, 3.0], [0.1, 0, 0], point=[0.1, 0.2, 0.3])
    robot_fields = ("links", "convention", "name", "base", "tool", "gravity", "description",
                    "sources")
    link_fields = ("joint", "a", "mass", "com", "inertia", "qlim", "placement", "axis")
    return {
        "Robot": Spec(
            lambda *a: armkit.Robot(*a), args=robot_fields,
            kinds={"links": "junk", "convention": "string", "name": "string", "base": "T",
                   "tool": "T", "gravity": "vec3", "description": "string", "sources": "junk"},
            valid={"links": robot.links, "convention": "standard", "name": "r",
                   "base": np.eye(4), "tool": np.eye(4), "gravity": np.array([0, 0, -9.81]),
                   "description": "", "sources": ()}),
        "Robot.from_dh": Spec(
            lambda rows, convention, name: armkit.Robot.from_dh(rows, convention=convention,
                                                                name=name),
            args=("rows", "convention", "name"),
            kinds={"rows": "junk", "convention": "string", "name": "string"},
            valid={"rows": [{"joint": "revolute", "a": 1.0}], "convention": "standard",
                   "name": "r"}),
        "Robot.from_placements": Spec(
            lambda placements, axes, joints: armkit.Robot.from_placements(placements, axes,
                                                                          joints),
            args=("placements", "axes", "joints"),
            kinds={"placements": "T", "axes": "junk", "joints": "string"},
            valid={"placements": [np.eye(4), np.eye(4)], "axes": None, "joints": "RP"}),
        "Robot.random_q": Spec(lambda size, seed: robot.random_q(size, seed),
                               args=("size", "seed"), kinds={"size": "count"},
                               valid={"size": 2, "seed": 1}),
        "Robot.replace": Spec(lambda name, gravity: robot.replace(name=name, gravity=gravity),
                              args=("name", "gravity"),
                              kinds={"name": "string", "gravity": "vec3"},
                              valid={"name": "r2", "gravity": np.zeros(3)}),
        "Robot.to_dh": Spec(lambda r: r.to_dh(), robot="panda-urdf", args=("robot",),
                            kinds={"robot": "anyrobot"}),
        "Robot.to_symbolic": Spec(lambda parameters: robot.to_symbolic(parameters),
                                  args=("parameters",), kinds={"parameters": "string"},
                                  valid={"parameters": "symbolic"}),
        "Robot.with_massless_links": Spec(lambda r: r.with_massless_links(), robot="scara",
                                          args=("robot",), kinds={"robot": "anyrobot"}),
        "Robot.describe": Spec(lambda degrees: robot.describe(degrees=degrees),
                               args=("degrees",), kinds={"degrees": "flag"},
                               valid={"degrees": True}),
        "Link": Spec(
            lambda *a: armkit.Link(**dict(zip(link_fields, a, strict=True))), args=link_fields,
            kinds={"joint": "string", "a": "number", "mass": "number", "com": "vec3",
                   "inertia": "inertia", "qlim": "junk", "placement": "T", "axis": "vec3"},
            valid={"joint": "revolute", "a": 0.5, "mass": 1.0, "com": [0, 0, 0],
                   "inertia": np.diag([0.1, 0.1, 0.1]), "qlim": (-1.0, 1.0),
                   "placement": None, "axis": None}),
        "Link.replace": Spec(lambda mass, d: robot.links[1].replace(mass=mass, d=d),
                             args=("mass", "d"), kinds={"mass": "number", "d": "number"},
                             valid={"mass": None, "d": 0.1}),
        "Wrench": Spec(
            lambda *a: armkit.Wrench(*a), args=("force", "moment", "point", "frame", "R"),
            kinds={"force": "vec3", "moment": "vec3", "point": "point", "frame": "string",
                   "R": "rotation"},
            valid={"frame": "world", "R": np.eye(3)}),
        "Wrench.from_vector": Spec(lambda F, point: armkit.Wrench.from_vector(F, point),
                                   args=("F", "point")),
        "Wrench.at": Spec(lambda point: w.at(point), args=("point",),
                          valid={"point": [1.0, 0, 0]}),
        "Wrench.expressed_in": Spec(lambda R: w.expressed_in(R), args=("R",),
                                    kinds={"R": "rotation"}, valid={"R": np.eye(3)}),
        "Wrench.equivalent": Spec(lambda other, atol: w.equivalent(other, atol),
                                  args=("other", "atol"),
                                  kinds={"other": "junk", "atol": "number"},
                                  valid={"other": w.at([0, 0, 0]), "atol": 1e-9}),
        "Wrench.__add__": Spec(lambda other: w + other, args=("other",),
                               kinds={"other": "junk"}, valid={"other": w}),
        "Payload": Spec(lambda mass, link, point: armkit.Payload(mass, link, point),
                        args=("mass", "link", "point"), kinds={"mass": "number"},
                        valid={"mass": 1.0, "link": None, "point": None}),
    }
# fmt: on


def _extra_values(kind: str, c: Ctx, spec: Spec) -> list[tuple[str, Any]]:
    if kind == "savepath":  # placeholders, made paths in the test's folder by _call
        return [
            ("valid", "SAVE"),
            ("urdf", "SAVE_URDF"),
            ("missing folder", "MISSING_DIR"),
            ("a folder", "DIR"),
            ("''", ""),
            ("NUL", "TMP/a\x00b.yaml"),
            ("None", None),
            ("5", 5),
            ("bytes", b"TMP"),
            ("object", object()),
        ]
    if kind == "loadpath":
        return [
            ("valid", "planar-2r"),
            ("upper case", "PUMA560"),
            ("a folder", "DIR"),
            ("/dev/null", "/dev/null"),
            ("missing", "MISSING_DIR"),
            ("a URDF", str(DATA_URDF)),
            ("binary", "BINARY"),
            ("too big", "BIG"),
            ("bytes path", b"planar-2r"),
            *STRING_VALUES,
            ("path object", Path("planar-2r")),
        ]
    if kind == "anyrobot":  # a method of a robot: every kind of robot, none that is not one
        return [(name, ctx(name).robot) for name in ("panda-urdf", "puma560", "stanford", "scara")]
    if kind == "rotation":
        return [
            *arrays_like(np.eye(3)),
            ("scaled", 2 * np.eye(3)),
            ("reflection", np.diag([1, 1, -1.0])),
        ]
    if kind == "inertia":
        return [
            ("valid", np.diag([0.1, 0.1, 0.1])),
            ("three moments", [0.1, 0.2, 0.25]),
            ("named", {"zz": 0.35}),
            ("named, urdf style", {"ixx": 0.1, "IYZ": 0.01, "izz": 0.1}),
            ("unknown name", {"qq": 1.0}),
            ("textbook [0, 0, I]", [0, 0, 0.3]),
            ("asymmetric", [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]),
            ("negative", np.diag([-1.0, 1, 1])),
            ("huge", np.diag([1e308, 1e308, 1e308])),
            *arrays_like(np.diag([0.1, 0.1, 0.1])),
        ]
    return values(kind, c, spec)


# ------------------------------------------------------------------------- plot specs
PLOT_KINDS = {
    "frames": "flag",
    "jacobian_columns": "flag",
    "labels": "flag",
    "trace": "flag",
    "axes_length": "number",
    "velocity_scale": "number",
    "force_scale": "number",
    "fps": "number",
    "speed": "number",
    "dpi": "number",
    "samples": "count",
    "max_frames": "count",
    "view": "string",
    "cmap": "string",
    "title": "string",
    "ellipsoid": "string",
    "layout": "string",
    "size": "junk",
    "kind": "string",
    "what": "string",
    "close": "flag",
    "t": "junk",
    "ax": "junk",
    "fields": "junk",
    "trajectory": "junk",
    "fig": "junk",
}
#: Classes of value tried on a drawing function (drawing is slow; these are enough to meet
#: every check that runs before anything is drawn).
PLOT_VALUE_LABELS = {
    "valid",
    "nan",
    "inf",
    "complex",
    "string",
    "None",
    "object",
    "one too many",
    "True",
    "negative",
    "'no'",
    "1.7e308",
    "'x'",
    "long",
    "surrogate",
    "5",
    "bogus",
    "0",
    "2.5",
    "-5",
    "'abc'",
}


def _plot_specs() -> dict[str, Spec]:
    from armkit import plot

    motion = armkit.resolved_rate(
        ctx("planar-2r").robot, [0.3, 0.4], xdot=[0.1, 0.0], rows="x,y", duration=0.04
    )
    valid = {
        "robot": lambda c: ctx("planar-2r").robot,
        "q": np.array([0.3, 0.4]),
        "path": np.linspace([0.3, 0.4], [0.3, -0.4], 5),
        "trajectory": motion,
        "samples": 30,
        "out": None,
    }
    out: dict[str, Spec] = {}
    for name in plot.__all__:
        obj = getattr(plot, name)
        if inspect.isclass(obj):
            continue
        params = [p for p in inspect.signature(obj).parameters.values()]
        kinds = {p.name: PLOT_KINDS.get(p.name, KIND_OF.get(p.name, "junk")) for p in params}
        if name in ("save", "output_path"):
            kinds["path"] = "string"
        args = tuple(p.name for p in params if p.default is inspect.Parameter.empty)
        kw = tuple(
            p.name
            for p in params
            if p.default is not inspect.Parameter.empty and p.name not in ("out", "ax")
        )
        v = {p.name: p.default for p in params if p.default is not inspect.Parameter.empty}
        v.update({k: val for k, val in valid.items() if k in kinds})
        if name == "animate":
            v["path"] = "GIF"
        if name == "save":
            v["fig"] = lambda c: plot.arm(ctx("planar-2r").robot, [0.3, 0.4])
            v["path"] = "PNG"
        if name == "output_path":
            v["path"] = "PNG"
        out[f"plot.{name}"] = Spec(
            obj, robot="planar-2r", args=args, kwargs=kw, valid=v, kinds=kinds, slow=True
        )
    return out


# ----------------------------------------------------------------- names not called
#: Public names that are not functions to call, and why.
NOT_CALLED = {
    "robots": "a module: names() and path() are fuzzed through load",
    "view": "each call serves a page: fuzzed in tests/test_view_fuzz.py, which closes them",
    "teach": "the same as view (tests/test_view_fuzz.py)",
    "Viewer": "made by view (tests/test_view_fuzz.py)",
    "ArmkitError": "exceptions",
    "ChainError": "exceptions",
    "FileFormatError": "exceptions",
    "InputError": "exceptions",
    "ModelError": "exceptions",
    "RobotNotFoundError": "exceptions",
    "SingularityError": "exceptions",
    "PhysicallyImplausibleWarning": "a warning category",
    "ModelWarning": "a warning category",
    "Capacity": "a result type (armkit makes it); its fields are checked on every result",
    "ForceEllipsoid": "a result type",
    "IKResult": "a result type",
    "Motion": "a result type",
    "PathScan": "a result type",
    "SingularityReport": "a result type",
    "UrdfChain": "a result type",
    "VelocitySolution": "a result type",
    "WrenchSolution": "a result type",
    "Trajectory": "a result type (armkit.simulate makes it; Trajectory.load is tested in "
    "tests/test_simulate_api.py)",
    "EnergyBalance": "a result type",
    "Parameters": "a result type (inertial_parameters makes it; to_robot is fuzzed there)",
    "BaseParameters": "a result type",
    "Identification": "a result type",
    "Excitation": "a result type (excitation_trajectory makes it)",
    "SimulationWarning": "a warning category",
    "StoppedEarlyWarning": "a warning category",
    "PD": "a controller: its gains are checked by tests/test_simulate_api.py",
    "PDGravity": "a controller: its gains are checked by tests/test_simulate_api.py",
    "ComputedTorque": "a controller: its gains are checked by tests/test_simulate_api.py",
    "LinearModel": "a result type of armkit.linearize (its lqr: the Spec 'LinearModel.lqr')",
    "plot.ArmScene": "a result type of plot.scene",
    "plot.ArmkitFigure": "a matplotlib Figure subclass",
    "plot.Plane": "a result type of plot.plane_of",
}


def all_specs() -> dict[str, Spec]:
    specs = dict(SPECS)
    specs.update(_methods(ctx("puma560")))
    specs.update(_plot_specs())
    # A public function not listed above: its parameters' kinds from their names.
    for name in armkit.__all__:
        obj = getattr(armkit, name)
        if name in specs or name in NOT_CALLED or inspect.isclass(obj) or not callable(obj):
            continue
        params = list(inspect.signature(obj).parameters.values())
        specs[name] = Spec(
            obj,
            args=tuple(p.name for p in params if p.default is inspect.Parameter.empty),
            kwargs=tuple(p.name for p in params if p.default is not inspect.Parameter.empty),
            valid={p.name: p.default for p in params if p.default is not inspect.Parameter.empty},
        )
    return specs


ALL = all_specs()


def test_every_public_name_is_fuzzed():
    from armkit import plot

    public = set(armkit.__all__) | {f"plot.{n}" for n in plot.__all__}
    missing = sorted(public - set(ALL) - set(NOT_CALLED))
    assert not missing, f"add a Spec (or a reason in NOT_CALLED) for {missing}"
    unknown = {
        name: [a for a in spec.args if spec.kind(a) == "junk" and a not in spec.valid]
        for name, spec in ALL.items()
    }
    unknown = {k: v for k, v in unknown.items() if v}
    assert not unknown, f"give these required parameters a kind (KIND_OF or Spec.kinds): {unknown}"


# --------------------------------------------------------------------------- running
PLACES = {
    "SAVE": "r.yaml",
    "SAVE_URDF": "r.urdf",
    "GIF": "m.gif",
    "PNG": "p.png",
    "MISSING_DIR": "missing/r.yaml",
    "DIR": ".",
    "BINARY": "binary.yaml",
    "BIG": "big.yaml",
}


def _call(name: str, spec: Spec, c: Ctx, given: dict[str, Any], tmp: Any) -> tuple[str, Any]:
    a = dict(given)
    for k, v in a.items():
        if isinstance(v, str) and v in PLACES:
            a[k] = str(tmp / PLACES[v])
            if v == "BINARY":
                (tmp / PLACES[v]).write_bytes(bytes(range(256)) * 4)
            if v == "BIG":
                (tmp / PLACES[v]).write_text("# " + "x" * (2**20 + 10) + "\n")
        elif isinstance(v, str) and v.startswith("TMP/"):
            a[k] = str(tmp) + v[3:]
        elif isinstance(v, bytes) and v == b"TMP":
            a[k] = bytes(str(tmp / "b.yaml"), "utf-8")
    if "out" in a and isinstance(a["out"], str) and a["out"] == "alias":
        a["out"] = a["q"] if isinstance(a.get("q"), np.ndarray) else None
    args = [a[p] for p in spec.args]
    kwargs = {p: a[p] for p in spec.kwargs if p in a}
    label = f"{name}({', '.join(spec.args)}; {', '.join(f'{k}=' for k in kwargs)})"
    return attempt(label, spec.fn, *args, **kwargs)


def _batch(spec: Spec, a: dict[str, Any]) -> tuple[int, ...] | None:
    shapes = []
    for p in spec.batched:
        v = a.get(p)
        if v is None or isinstance(v, armkit.Wrench):
            continue
        shapes.append(np.shape(np.asarray(v, dtype=object))[:-1])
    try:
        return np.broadcast_shapes(*shapes) if shapes else ()
    except ValueError:
        return None


def check_outcome(
    name: str, spec: Spec, c: Ctx, a: dict[str, Any], label: str, outcome: Any
) -> None:
    kind, result = outcome
    if kind == "error":
        return
    check_finite(label, result)
    if spec.shape is not None and isinstance(result, (np.ndarray, float, np.floating)):
        batch = _batch(spec, a)
        want = spec.shape(c, batch) if batch is not None else None
        if want is not None and np.shape(result) != want:
            raise Bad(f"{label}: result of shape {np.shape(result)}, expected {want}")
    if spec.truth is not None:
        spec.truth(label, a, result)


@pytest.mark.parametrize("name", sorted(ALL))
def test_every_argument_with_every_class_of_value(name, tmp_path):
    """Each argument in turn gets each class of value of its kind; the others are valid."""
    spec = ALL[name]
    c = ctx(spec.robot)
    base = {p: spec.valid_value(p, c) for p in (*spec.args, *spec.kwargs)}
    base.setdefault("robot", c.robot)
    tried = 0
    for p in (*spec.args, *spec.kwargs):
        kind = spec.kind(p)
        for label, value in _extra_values(kind, c, spec):
            if spec.slow and label not in PLOT_VALUE_LABELS:
                continue
            a = dict(base, **{p: value})
            full = f"{name}: {p} = {label}"
            try:
                outcome = _call(name, spec, c, a, tmp_path)
                check_outcome(name, spec, c, a, full, outcome)
                if label in MUST_REFUSE and outcome[0] != "error":
                    raise Bad("this is refused with an ArmkitError; it returned a result")
                if kind in ("flag", "optflag") and not (
                    isinstance(value, (bool, np.bool_)) or (kind == "optflag" and value is None)
                ):
                    if outcome[0] != "error":  # "no" is not False, 1 is not True
                        raise Bad("a boolean option took a value that is not True or False")
                    if not re.search(r"\bTrue\b.*\bFalse\b", str(outcome[1])):
                        raise Bad(f"the message does not say True or False: {outcome[1]}")
            except Bad as e:
                raise Bad(f"{full}: {e}") from None
            tried += 1
    assert tried >= len(spec.args) + len(spec.kwargs)


# ------------------------------------------------------------------- hypothesis arrays
FLOATS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([0.0, -0.0, 1e-320, 5e-324, 1e-300, 1e154, 1e200, 1e300, 1.7e308, -1.7e308]),
)
DTYPES = st.sampled_from(
    ["f8", "f4", "f2", ">f8", "i8", "u1", "c16", "?", "M8[s]", "m8[s]", "U3", "O", "g"]
)


@st.composite
def any_array(draw: Any, n: int) -> Any:
    """An array of any dtype and shape around ``n`` (often ``(..., n)``), of any scale and
    special values, sometimes masked, sometimes not an array at all."""
    batch = draw(st.lists(st.integers(0, 3), max_size=3))
    last = draw(st.sampled_from([n, n, n, n - 1, n + 1, 0, 1]))
    shape = (*batch, last) if draw(st.booleans()) or last != n else tuple(batch)
    size = math.prod(shape)
    vals = draw(st.lists(FLOATS, min_size=size, max_size=size))
    dtype = draw(DTYPES)
    with np.errstate(all="ignore"):
        base = np.array(vals, dtype=float).reshape(shape)
        try:
            arr = (
                base.astype(dtype)
                if dtype not in ("O", "U3")
                else base.astype(object if dtype == "O" else "U3")
            )
        except (ValueError, OverflowError, TypeError):
            arr = base
    form = draw(st.sampled_from(["array", "array", "list", "masked", "0-d"]))
    if form == "list":
        return arr.tolist()
    if form == "masked":
        return np.ma.masked_array(arr, mask=np.zeros(arr.shape, dtype=bool) | draw(st.booleans()))
    if form == "0-d":
        return np.array(vals[0] if vals else 0.0)
    return arr


JOINT_FUNCTIONS = [
    "fk",
    "jacobian",
    "mass_matrix",
    "inverse_dynamics",
    "forward_dynamics",
    "inverse_dynamics_derivatives",
    "forward_dynamics_derivatives",
    "jacobian_derivative",
    "gravity_torques",
    "coriolis_matrix",
    "kinetic_energy",
    "joint_torques",
    "manipulability",
    "joint_limit_gradient",
]


@settings(max_examples=120, deadline=None)
@given(
    data=st.data(),
    which=st.sampled_from(JOINT_FUNCTIONS),
    robot=st.sampled_from(["puma560", "stanford"]),
)
def test_joint_arrays_of_any_dtype_shape_and_scale(data, which, robot):
    """The core functions on arrays drawn across dtypes, shapes, scales and special values:
    an ArmkitError or a finite result of the batch's shape."""
    spec = ALL[which]
    c = ctx(robot)
    a = {p: spec.valid_value(p, c) for p in (*spec.args, *spec.kwargs)}
    a["robot"] = c.robot
    for p in spec.args:
        if spec.kind(p) == "q" and data.draw(st.booleans()):
            a[p] = data.draw(any_array(c.n))
    if "F" in a:
        a["F"] = data.draw(st.one_of(st.just(a["F"]), any_array(6)))
    label = f"{which} on {robot}"
    args = [a[p] for p in spec.args]
    outcome = attempt(label, spec.fn, *args)
    spec_c = dataclasses.replace(spec, robot=robot)
    check_outcome(which, spec_c, c, a, label, outcome)


@settings(max_examples=80, deadline=None)
@given(
    k=st.integers(-300, 300),
    j=st.integers(-300, 300),
    seed=st.integers(0, 10),
    shape=st.sampled_from([(6, 6), (6, 3), (3, 6), (6, 7)]),
)
def test_velocity_flags_do_not_depend_on_scale(k, j, seed, shape):
    """Item 5: ``solve_velocity(a J, b x)`` picks the same method, rank and exactness as
    ``solve_velocity(J, x)`` for any scales a = 10^k, b = 10^j (1e-300 .. 1e300), or
    refuses an answer beyond float64's range; never NaN, never 'exact' for a wrong qdot."""
    rng = np.random.default_rng(seed)
    J = rng.normal(size=shape)
    if seed % 3 == 0:
        J[-1] = J[0]  # rank-deficient
    x = J @ rng.normal(size=shape[1]) if seed % 2 else rng.normal(size=shape[0])
    ref = armkit.solve_velocity(J, x)
    a, b = 10.0**k, 10.0**j
    outcome = attempt("solve_velocity", armkit.solve_velocity, a * J, b * x)
    if outcome[0] == "error":
        assert "beyond float64's range" in str(outcome[1])
        assert abs(j - k) > 290  # only when |qdot| ~ b / a really is out of range
        return
    sol = outcome[1]
    check_finite("solve_velocity", sol)
    assert (sol.method, sol.rank, sol.exact) == (ref.method, ref.rank, ref.exact)
    assert sol.condition == pytest.approx(ref.condition, rel=1e-6)
    np.testing.assert_allclose(
        sol.qdot, ref.qdot * (b / a), rtol=1e-9, atol=1e-12 * abs(b / a) + 1e-300
    )
    check_velocity_solution("solve_velocity", sol, a * J, b * x)


# --------------------------------------------------- None and missing array arguments
#: The public functions that take joint rates, accelerations, torques or a wrench, and
#: their array arguments in order (after the robot).
ARRAY_ARGS = {
    "kinetic_energy": ("q", "qd"),
    "lagrangian": ("q", "qd"),
    "coriolis_matrix": ("q", "qd"),
    "inverse_dynamics": ("q", "qd", "qdd"),
    "forward_dynamics": ("q", "qd", "tau"),
    "inverse_dynamics_derivatives": ("q", "qd", "qdd"),
    "forward_dynamics_derivatives": ("q", "qd", "tau"),
    "jacobian_derivative": ("q", "qd"),
    "bias_acceleration": ("q", "qd"),
    "joint_torques": ("q", "F"),
    "wrench_from_torques": ("q", "tau"),
}


def _valid_arrays(robot: armkit.Robot, names: tuple[str, ...], batch: tuple[int, ...]) -> list:
    rng = np.random.default_rng(len(batch))
    return [rng.uniform(-1, 1, (*batch, 6 if p == "F" else robot.n)) for p in names]


@settings(max_examples=80, deadline=None)
@given(
    name=st.sampled_from(sorted(ARRAY_ARGS)),
    which=st.integers(0, 2),
    batch=st.sampled_from([(), (1,), (3,), (2, 1)]),
    robot=st.sampled_from(["puma560", "panda", "chain-30"]),
)
def test_a_none_array_gets_the_error_of_every_path(name, which, batch, robot):
    """None for any of the arrays, on one configuration (the fast path) or a batch: the
    error every path gives (``qd must be numeric``), never a number computed without it
    (``kinetic_energy(robot, q, None)`` was the potential energy)."""
    r = ctx(robot).robot
    names = ARRAY_ARGS[name]
    args = _valid_arrays(r, names, batch)
    p = names[which % len(names)]
    args[which % len(names)] = None
    with pytest.raises(armkit.InputError, match=rf"^{p} must be numeric"):
        getattr(armkit, name)(r, *args)


@pytest.mark.parametrize("name", sorted(ARRAY_ARGS))
def test_a_missing_array_is_a_type_error(name):
    """Fewer arrays than the function takes: Python's TypeError naming the missing one,
    by position or by keyword, never a result."""
    r = ctx("puma560").robot
    names = ARRAY_ARGS[name]
    args = _valid_arrays(r, names, ())
    fn = getattr(armkit, name)
    with pytest.raises(TypeError, match=names[-1]):
        fn(r, *args[:-1])
    with pytest.raises(TypeError, match=names[0]):
        fn(r, **dict(zip(names[1:], args[1:], strict=True)))


def test_wrench_none_is_no_wrench():
    r = ctx("panda").robot
    q, qd, x = _valid_arrays(r, ("q", "qd", "qdd"), (3,))
    for fn in (armkit.inverse_dynamics, armkit.forward_dynamics):
        np.testing.assert_array_equal(fn(r, q, qd, x, wrench=None), fn(r, q, qd, x))
        np.testing.assert_array_equal(fn(r, q[0], qd[0], x[0], wrench=None), fn(r, q, qd, x)[0])


# ------------------------------------------- the symbolic arguments of issue 21, fuzzed
def test_the_symbolic_robots_new_arguments_take_any_value():
    """to_robot(values), subs(expr, values), jacobian_det(rows=...) and a lambdified
    function of one group, each argument given every class of value: an ArmkitError with a
    short message, or a finite result."""
    import sympy as sp

    import armkit.symbolic as S
    from fuzzing import STRING_VALUES, arrays_like

    robot = ctx("planar-2r").robot
    srobot = S.symbolic_robot(robot, "symbolic")
    D = S.mass_matrix(robot, parameters="symbolic")
    f = S.lambdify(S.fk(robot), args=srobot.q)
    mappings = [
        ("valid", {"a1": 2.0}),
        ("a Symbol key", {sp.Symbol("lc1"): 0.3}),
        ("an unknown name", {"c1x": 1.0}),
        ("a joint symbol", {"q1": 1.0}),
        ("a non-number", {"a1": "x"}),
        ("nan", {"a1": float("nan")}),
        ("inf", {"m1": float("inf")}),
        ("an expression", {"a1": sp.Symbol("q1")}),
        ("a number key", {3: 1.0}),
        ("a list", [("a1", 1.0)]),
        *junk(),
    ]
    rows = [*ROWS_VALUES, *STRING_VALUES, ("'x,y,wz'", "x,y,wz"), ("'x,x'", "x,x")]
    calls = [(f"to_robot(values={label})", srobot.to_robot, (v,)) for label, v in mappings]
    calls += [(f"subs(D, {label})", S.subs, (D, v)) for label, v in mappings]
    calls += [(f"jacobian_det(rows={label})", S.jacobian_det, (robot, v)) for label, v in rows]
    calls += [(f"f(q = {label})", f, (v,)) for label, v in arrays_like(np.array([0.3, 0.2]))]
    for label, fn, args in calls:
        kind, result = attempt(label, fn, *args)
        if kind == "ok" and not isinstance(result, (armkit.Robot, sp.Basic, sp.MatrixBase)):
            if isinstance(result, S.Determinant):
                result = result.value
            else:
                check_finite(label, result)
