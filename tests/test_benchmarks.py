"""The benchmark harness: its Modern Robotics model is the same robot, and it refuses to
time a wrong answer. (Timings themselves are never asserted.)"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

import armkit
from conftest import random_chain

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import compare
from _adapters import Models, mr_jacobian_to_armkit, mr_model
from _cases import Bound, Impl, Operation


def hat6(S: np.ndarray) -> np.ndarray:
    """The 4x4 matrix of a screw ``[omega; v]`` (Lynch & Park's ``[S]``)."""
    w, v = S[:3], S[3:]
    out = np.zeros((4, 4))
    out[:3, :3] = [[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]
    out[:3, 3] = v
    return out


def adjoint(T: np.ndarray) -> np.ndarray:
    """``Ad_T`` acting on ``[omega; v]``."""
    R, p = T[:3, :3], T[:3, 3]
    p_hat = hat6(np.r_[p, 0, 0, 0])[:3, :3]
    return np.block([[R, np.zeros((3, 3))], [p_hat @ R, R]])


ROBOTS = [armkit.load("puma560"), armkit.load("panda"), armkit.load("stanford")]
ROBOTS += [random_chain(3, 7, "standard"), random_chain(4, 6, "modified")]


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_mr_model_is_the_same_robot(robot: armkit.Robot) -> None:
    """The product of exponentials of the screw axes reproduces armkit's FK, and the space
    Jacobian (``Ad`` of the partial products times ``S_i``), converted, armkit's J."""
    mr = mr_model(robot)
    for q in robot.random_q(4, seed=1):
        T = np.eye(4)
        Js = np.zeros((6, robot.n))
        for i in range(robot.n):
            Js[:, i] = adjoint(T) @ mr.Slist[:, i]
            T = T @ expm(hat6(mr.Slist[:, i]) * q[i])
        T_world_ee = T @ mr.M
        np.testing.assert_allclose(T_world_ee, armkit.fk(robot, q), atol=1e-12)
        J = mr_jacobian_to_armkit(Js, T_world_ee[:3, 3])
        np.testing.assert_allclose(J, armkit.jacobian(robot, q), atol=1e-12)


@pytest.mark.parametrize("robot", ROBOTS[:2], ids=lambda r: r.name)
def test_mr_dynamics_model_places_the_links(robot: armkit.Robot) -> None:
    """``Mlist`` chains the centre-of-mass frames at home and ends at the end effector;
    ``Glist`` holds each link's inertia and mass."""
    mr = mr_model(robot)
    T = np.eye(4)
    frames = armkit.fk_all(robot, np.zeros(robot.n))
    for i, lk in enumerate(robot.links):
        T = T @ mr.Mlist[i]
        com_world = (frames[i + 1] @ np.r_[lk.com, 1.0])[:3]
        np.testing.assert_allclose(T[:3, 3], com_world, atol=1e-12)
        np.testing.assert_allclose(T[:3, :3], frames[i + 1][:3, :3], atol=1e-12)
        np.testing.assert_allclose(mr.Glist[i, :3, :3], lk.inertia)
        np.testing.assert_allclose(np.diag(mr.Glist[i, 3:, 3:]), [lk.mass] * 3)
    np.testing.assert_allclose(T @ mr.Mlist[-1], armkit.fk(robot, np.zeros(robot.n)), atol=1e-12)


def test_driver_times_only_right_answers() -> None:
    """A wrong implementation and a missing library are reported, not timed; armkit is the
    reference for the ratios."""

    def armkit_fk(m: Models) -> Bound:
        return Bound(one=lambda q: armkit.fk(m.robot, q), many=lambda Q: armkit.fk(m.robot, Q))

    def off_by_a_micron(m: Models) -> Bound:
        def one(q):
            T = armkit.fk(m.robot, q)
            T[0, 3] += 1e-6
            return T

        return Bound(one=one)

    def slow_loop(m: Models) -> Bound:
        return Bound(one=lambda q: armkit.fk(m.robot, q) + 0.0)

    def missing(m: Models) -> Bound:
        raise ImportError("no module named 'nowhere'", name="nowhere")

    op = Operation(
        "fk",
        "T_world_ee",
        ("q",),
        (
            Impl("armkit", armkit_fk),
            Impl("wrong", off_by_a_micron),
            Impl("loop", slow_loop),
            Impl("missing", missing),
        ),
    )
    robot = armkit.load("puma560")
    s = compare.Settings(batch=50, repeats=2, batch_repeats=2, target=1e-4, loop_budget=1e-3)
    Q = compare.make_inputs(robot, s.batch, s.seed)["q"]
    rows = compare.run_operation(op, list(op.impls), Models(robot), [Q], s)
    by = {(r["implementation"], r["mode"]): r for r in rows}
    assert len(rows) == 8
    for mode in compare.MODES:
        assert by["armkit", mode]["status"] == "ok"
        assert by["armkit", mode]["ratio_to_armkit"] == 1.0
        assert by["loop", mode]["status"] == "ok"
        assert by["loop", mode]["median_us"] > 0
        assert by["wrong", mode]["status"].startswith("wrong")
        assert by["wrong", mode]["median_us"] is None
        assert by["missing", mode]["status"] == "not installed (nowhere)"
    assert by["wrong", "one call"]["max_abs_error"] == pytest.approx(1e-6)
    assert by["armkit", "batch"]["batch_as"] == "batched call"
    assert by["loop", "batch"]["batch_as"] == "Python loop"
    assert by["loop", "batch"]["configs"] == 50  # a loop runs over the whole of a small batch


def test_operation_needs_armkit_first() -> None:
    with pytest.raises(ValueError, match="armkit's implementation must come first"):
        Operation("fk", "T", ("q",), (Impl("pinocchio", lambda m: Bound(one=len)),))


def test_dynamics_cases_agree_with_pinocchio() -> None:
    """The dynamics case module's armkit and Pinocchio calls pass the driver's check (the
    other libraries need the bench extras, which the test suite does not install)."""
    import cases_dynamics

    s = compare.Settings(batch=30, repeats=2, batch_repeats=2, target=1e-4, loop_budget=1e-3)
    for name in cases_dynamics.ROBOTS:
        robot = cases_dynamics.make_robot(name)
        assert not any(lk.armature or lk.viscous or lk.coulomb for lk in robot.links)
        inputs = compare.make_inputs(robot, s.batch, s.seed)
        for op in cases_dynamics.OPERATIONS:
            impls = [i for i in op.impls if i.name in ("armkit", "armkit, out=", "pinocchio")]
            rows = compare.run_operation(
                op, impls, Models(robot), [inputs[k] for k in op.inputs], s
            )
            assert {r["status"] for r in rows} == {"ok"}, (op.name, name, rows)
            # armkit and Pinocchio: one call and batch; armkit with out=: the batch only
            modes = [(r["implementation"], r["mode"]) for r in rows]
            assert len(modes) == 5 and ("armkit, out=", "batch") in modes
            assert ("armkit, out=", "one call") not in modes


def test_single_call_cases_agree_with_their_references() -> None:
    """The case module of issue 10's other single calls (gravity, energies beside Pinocchio;
    statics, velocity solving and singularity reports beside NumPy) passes the driver's
    check for every implementation; a singularity report is compared one call at a time."""
    import cases_single

    s = compare.Settings(batch=30, repeats=2, batch_repeats=2, target=1e-4, loop_budget=1e-3)
    robot = cases_single.make_robot("puma560")
    inputs = compare.make_inputs(robot, s.batch, s.seed)
    for op in cases_single.OPERATIONS:
        rows = compare.run_operation(
            op, list(op.impls), Models(robot), [inputs[k] for k in op.inputs], s
        )
        assert {r["status"] for r in rows} == {"ok"}, (op.name, rows)
        modes = {r["mode"] for r in rows}
        assert modes == ({"one call"} if op.name == "singularity" else {"one call", "batch"})
        assert all(r["max_abs_error"] <= 1e-9 for r in rows)


@pytest.mark.parametrize("name", ["planar-3r", "standard-rpr", "modified-rpr"])
def test_the_symbolic_benchmarks_sympy_models_are_the_same_arms(name: str) -> None:
    """The symbolic benchmark's sympy.physics.mechanics models (LagrangesMethod from frames
    and points, System with PinJoint/PrismaticJoint) give armkit's D and C qd + g at a
    state (their own check raises otherwise): the comparison is between the same arms.
    The random RPR chains have offsets in every DH entry and general inertias."""
    import sympy as sp

    import symbolic as bench

    if name.endswith("-rpr"):
        robot = random_chain(5, n=3, convention=name.split("-")[0]).replace(base=np.eye(4))
    else:
        robot = armkit.load(name)
    system, q, u = bench.system_model(robot)
    system.form_eoms()
    kde = {qi.diff(): ui for qi, ui in zip(q, u, strict=True)}
    M, F = system.mass_matrix.xreplace(kde), system.forcing.xreplace(kde)
    bench.mechanics_check(robot, M, F, q, u)
    LM, q_l, qd_l = bench.mechanics_model(robot)
    LM.form_lagranges_equations()
    bench.mechanics_check(robot, LM.mass_matrix, LM.forcing, q_l, qd_l)
    with pytest.raises(SystemExit, match="disagrees"):  # and the check can fail
        bench.mechanics_check(robot, 2 * M, sp.zeros(robot.n, 1), q, u)


def test_the_cpp_benchmarks_model_file_is_the_same_robot(tmp_path, monkeypatch) -> None:
    """benchmarks/pinocchio_cpp.py hands its C++ RK4 the robot as a text file: read back the
    way the C++ program reads it (joint kinds, placements, inertias, armature, gravity), it
    gives armkit's forward dynamics, on a chain with prismatic joints, base and tool."""
    import pinocchio as pin

    import pinocchio_cpp as bench

    monkeypatch.setattr(bench, "BUILD", tmp_path)
    robot = random_chain(8, n=7, convention="modified")
    assert "prismatic" in robot.joint_types
    q0 = robot.random_q(1, seed=2)[0]
    words = bench.model_file(robot, q0, 1e-3, 10, 3).read_text().split()
    n = int(words[0])
    head = [float(w) for w in words[1 : 7 + 2 * n]]
    assert n == robot.n and np.allclose(head[:3], robot.gravity) and head[3:6] == [1e-3, 10, 3]
    np.testing.assert_array_equal(head[6 : 6 + n], q0)
    model, parent, armature = pin.Model(), 0, []
    rows = np.array(words[7 + 2 * n :], dtype=float).reshape(n, 27)
    for j, r in enumerate(rows):
        joint = pin.JointModelRZ() if r[0] == 0 else pin.JointModelPZ()
        placement = pin.SE3(r[1:10].reshape(3, 3), r[10:13])
        parent = model.addJoint(parent, joint, placement, f"joint{j + 1}")
        inertia = pin.Inertia(r[13], r[14:17], r[17:26].reshape(3, 3))
        model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())  # as the C++ default
        armature.append(r[26])
    model.armature = np.array(armature)
    model.gravity = pin.Motion(np.array(head[:3]), np.zeros(3))
    data = model.createData()
    for q, qd in zip(robot.random_q(3, seed=4), robot.random_q(3, seed=5), strict=True):
        tau = np.linspace(-1, 1, n)
        qdd = armkit.forward_dynamics(robot, q, qd, tau, friction=False)
        np.testing.assert_allclose(pin.aba(model, data, q, qd, tau), qdd, rtol=1e-9, atol=1e-9)
