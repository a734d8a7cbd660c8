"""The simulation's names (armkit._simlayout), checked on the source: every code (torque
law, method, limit mode, status) and every offset into a run's state or samples is written
there and nowhere else, and a controller is its TorqueLaw value, its torque step and its
class."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np

import armkit
from armkit import _simlayout, controllers
from armkit._simlayout import Status, TorqueLaw, columns, joints

SRC = Path(armkit.__file__).parent
#: The modules of the simulation: what they index is a run's state or samples.
SIMULATION = sorted(
    [SRC / "simulate.py", SRC / "controllers.py", SRC / "trajectory.py", SRC / "cli/simulate.py",
     SRC / "_kernels/integrate.py", *(SRC / "simulation").glob("*.py")]
)  # fmt: skip
CODES = {m.name for e in (_simlayout.TorqueLaw, _simlayout.Method, _simlayout.LimitMode,
                          _simlayout.Status) for m in e}  # fmt: skip
CODE_WORDS = ("status", "kind", "method", "mode", "law", "code")


def size_names(node: ast.AST) -> bool:
    """The expression reads n or m (a joint count, a state length): ``n``, ``self.n``."""
    for sub in ast.walk(node):
        if isinstance(sub, ast.Name) and sub.id in ("n", "m"):
            return True
        if isinstance(sub, ast.Attribute) and sub.attr in ("n", "m"):
            return True
    return False


def extent(node: ast.AST) -> bool:
    """``c.q : c.q + n``: n numbers from a named column (a quantity's extent, not an offset)."""
    return (
        isinstance(node, ast.Slice)
        and isinstance(node.lower, ast.Attribute)
        and isinstance(node.upper, ast.BinOp)
        and isinstance(node.upper.op, ast.Add)
        and ast.unparse(node.upper.left) == ast.unparse(node.lower)
        and not size_names(node.lower)
    )


def offsets(tree: ast.AST) -> list[str]:
    """Subscripts that compute a position from n or m (``y[n : 2 * n]``, ``OUT[b, r, m +
    j]``, ``y[:n]``), and ``(m - 2) // 2`` written out."""
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Subscript):
            parts = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
            if any(size_names(p) and not extent(p) for p in parts):
                bad.append(ast.unparse(node))
        if (
            isinstance(node, ast.BinOp)
            and isinstance(node.op, ast.FloorDiv)
            and isinstance(node.left, ast.BinOp)
            and size_names(node.left)
        ):
            bad.append(ast.unparse(node))
    return bad


def literal(node: ast.AST) -> bool:
    """An int written as a number (``1``, ``-1``), or a dict or list of them."""
    if isinstance(node, ast.UnaryOp):
        node = node.operand
    if isinstance(node, (ast.Dict, ast.List)):
        items = node.values if isinstance(node, ast.Dict) else node.elts
        return bool(items) and all(literal(v) for v in items)
    return isinstance(node, ast.Constant) and type(node.value) is int


def assigned(node: ast.AST) -> list[tuple[str, ast.AST]]:
    """``(name, value)`` of each name an assignment gives a value (tuples paired up)."""
    if not isinstance(node, (ast.Assign, ast.AnnAssign)) or node.value is None:
        return []
    pairs = []
    for target in node.targets if isinstance(node, ast.Assign) else [node.target]:
        if isinstance(target, ast.Tuple) and isinstance(node.value, ast.Tuple):
            pairs += zip(target.elts, node.value.elts, strict=False)
        else:
            pairs.append((target, node.value))
    return [
        (t.id if isinstance(t, ast.Name) else t.attr, v)
        for t, v in pairs
        if isinstance(t, (ast.Name, ast.Attribute))
    ]


def codes(tree: ast.AST) -> list[str]:
    """A code written as a number: ``OK = 0``, ``kind = 1``, ``status != 0``,
    ``mode_code = {"ignore": 0, ...}``."""
    bad = []
    for node in ast.walk(tree):
        for name, value in assigned(node):
            if literal(value) and (name in CODES or any(w in name.lower() for w in CODE_WORDS)):
                bad.append(ast.unparse(node))
        if isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            words = any(
                any(w in ast.unparse(s).lower() for w in CODE_WORDS)
                for s in sides if not literal(s)
            )  # fmt: skip
            if words and any(literal(s) for s in sides):
                bad.append(ast.unparse(node))
    return bad


def test_the_checks_see_what_they_look_for():
    """The checks below find the old code's positional offsets and bare codes."""
    old = ast.parse(
        "y[n : 2 * n] = qd\nOUT[b, r, m + 2 * n] = K\nq = y[:n]\nn = (m - 2) // 2\n"
        "kind = 1\nif status != 0:\n    pass\nOK, SINGULAR = 0, 1\nmode_code = {'stop': 1}\n"
    )
    assert len(offsets(old)) == 4
    assert len(codes(old)) == 5
    fine = ast.parse("y[c.qd : c.qd + k] = qd\nOUT[b, r, c.kinetic] = K\nkind = TorqueLaw.PD\n")
    assert offsets(fine) == [] and codes(fine) == []


def test_no_offset_or_code_is_written_outside_the_layout():
    bad = []
    for path in SIMULATION:
        tree = ast.parse(path.read_text())
        bad += [f"{path.relative_to(SRC)}: {b}" for b in offsets(tree) + codes(tree)]
    assert not bad, "\n".join(bad)


def test_the_codes_are_defined_once():
    """The codes' names are given numbers nowhere but armkit._simlayout: not in the
    simulation's modules, not in any kernel module."""
    bad = []
    for path in sorted({*SIMULATION, *(SRC / "_kernels").glob("*.py")}):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and node.name in ("TorqueLaw", "Method", "Status",
                                                                 "LimitMode"):  # fmt: skip
                bad.append(f"{path.relative_to(SRC)}: class {node.name}")
            bad += [
                f"{path.relative_to(SRC)}: {ast.unparse(node)}"
                for name, value in assigned(node)
                if name in CODES and literal(value)
            ]
    assert not bad, "\n".join(bad)


def test_the_columns_follow_one_another():
    for n in (1, 2, 6, 7):
        c = columns(n)
        assert (c.q, c.qd, c.work, c.dissipated, c.state) == (0, n, 2 * n, 2 * n + 1, 2 * n + 2)
        assert (c.qdd, c.tau, c.kinetic, c.potential) == (c.state, c.state + n, c.state + 2 * n,
                                                          c.state + 2 * n + 1)  # fmt: skip
        assert c.width == c.potential + 1 and joints(c.state) == n
    from armkit._kernels import integrate

    assert integrate.columns(6) == columns(6) and integrate.joints(14) == 6  # compiled, too


def test_a_controller_is_its_law_its_torque_step_and_its_class():
    """Every TorqueLaw a controller has: one class in armkit.controllers of that kind, and a
    branch of its own in the compiled torque source; the kinds reach the kernels as codes."""
    from armkit._kernels import integrate

    classes = {
        cls.kind: cls
        for _, cls in inspect.getmembers(controllers, inspect.isclass)
        if issubclass(cls, controllers.Controller) and cls is not controllers.Controller
    }
    steps = inspect.getsource(integrate.source_torque) + inspect.getsource(integrate.pd_law)
    for law in TorqueLaw:
        if law is TorqueLaw.TABLE:
            continue
        assert law in classes, law
        assert f"TorqueLaw.{law.name}" in steps, law
    robot = armkit.load("planar-2r")
    from armkit.simulation.sources import System

    with System(robot, classes[TorqueLaw.PD](1, 1, [0, 0])) as system:
        assert system.source.kind == TorqueLaw.PD and system.source.callback == -1


def test_how_a_segment_ended_is_a_record():
    end = np.zeros(2, dtype=_simlayout.RUN_END)
    end[1]["status"], end[1]["joint"] = Status.LIMIT, 1
    assert end.dtype.names == ("status", "step", "joint")
    assert Status(end[1]["status"]).name == "LIMIT"
