"""The batches of inverse dynamics and of the Coriolis matrix run on blocks of
configurations in SIMD lanes (``rnea_block``, ``coriolis_block``): they must give the
single-configuration kernel's numbers for every kind of joint and chain, for every batch
size (a partial last block, a batch smaller than a block, one configuration), and with the
extras (armature, friction, an external wrench, a payload)."""

from __future__ import annotations

import numpy as np
import pytest

import armkit
from armkit._kernels import dynamics as kd
from armkit.dynamics import _inertial
from armkit.model import HAS_POST, HAS_PRE, PRISMATIC
from conftest import make_robot, random_chain
from test_chain_steps import general_chain
from test_dynamics import with_armature

B = kd.BLOCK
SIZES = [1, 2, B - 1, B, B + 1, 3 * B + 5, 200]  # 200: the parallel chunks of the batch


def friction(robot, seed=6):
    rng = np.random.default_rng(seed)
    links = tuple(
        lk.replace(viscous=rng.uniform(0.1, 2.0), coulomb=rng.uniform(0.1, 1.0))
        for lk in robot.links
    )
    return robot.replace(links=links)


def chain_kinds(seed, flags):
    """``general_chain`` with the factors ``flags`` says (only pre, only post, neither)."""
    robot = general_chain(seed)
    for i in range(robot.n):
        robot._flags[i] = flags | (PRISMATIC if i % 3 == 1 else 0)
    return robot


ROBOTS = {
    "puma560": lambda: make_robot("puma560"),
    "panda": lambda: make_robot("panda"),
    "stanford (prismatic)": lambda: make_robot("stanford"),
    "random standard DH": lambda: make_robot("random-standard"),
    "random modified DH": lambda: make_robot("random-modified"),
    "general pre and post": lambda: general_chain(31),
    "general pre only": lambda: chain_kinds(32, HAS_PRE),
    "general post only": lambda: chain_kinds(33, HAS_POST),
    "general neither": lambda: chain_kinds(34, 0),
    "one joint": lambda: random_chain(35, n=1),
    "two joints, modified": lambda: random_chain(36, n=2, convention="modified"),
    "armature and friction": lambda: friction(with_armature(make_robot("random-modified"))),
}


def looped(robot, Q, QD, QDD, **kw):
    """The single-configuration call, row by row."""
    rows = zip(Q, QD, QDD, strict=True)
    return np.array([armkit.inverse_dynamics(robot, q, qd, qdd, **kw) for q, qd, qdd in rows])


def assert_close(batch, ref):
    scale = np.maximum(1.0, np.abs(ref))
    assert np.all(np.abs(batch - ref) <= 1e-12 * scale)


@pytest.mark.parametrize("name", list(ROBOTS))
def test_blocks_equal_the_single_configuration_kernel(name):
    robot = ROBOTS[name]()
    rng = np.random.default_rng(1)
    for N in SIZES:
        Q = robot.random_q(N, seed=N)
        QD, QDD = rng.normal(size=(2, N, robot.n)) * 2
        assert_close(armkit.inverse_dynamics(robot, Q, QD, QDD), looped(robot, Q, QD, QDD))


@pytest.mark.parametrize("name", ["puma560", "general pre and post", "armature and friction"])
def test_blocks_with_a_wrench_per_row_and_options(name):
    robot = ROBOTS[name]()
    rng = np.random.default_rng(2)
    N = 2 * B + 3
    Q = robot.random_q(N, seed=3)
    QD, QDD = rng.normal(size=(2, N, robot.n))
    F = rng.normal(size=(N, 6))
    for kw in ({"friction": False}, {"armature": False}, {"payload": 1.5}, {"applied": True}):
        batch = armkit.inverse_dynamics(robot, Q, QD, QDD, wrench=F, **kw)
        ref = np.array([armkit.inverse_dynamics(robot, Q[b], QD[b], QDD[b], wrench=F[b], **kw)
                        for b in range(N)])  # fmt: skip
        assert_close(batch, ref)
    one = armkit.inverse_dynamics(robot, Q, QD, QDD, wrench=F[0])  # one wrench for all rows
    assert_close(one, looped(robot, Q, QD, QDD, wrench=F[0]))


def test_large_joint_values_take_the_c_librarys_cos_sin():
    """A block with a joint value past the inline cos/sin's reduction (|q| >= 1e5) computes
    that joint's cos and sin with the C library for every lane, as the single kernel does."""
    robot = make_robot("puma560")
    rng = np.random.default_rng(4)
    N = B + 7
    Q = robot.random_q(N, seed=4)
    Q[3, 1], Q[B + 2, 4] = 3e7, -1e12
    QD, QDD = rng.normal(size=(2, N, robot.n))
    assert_close(armkit.inverse_dynamics(robot, Q, QD, QDD), looped(robot, Q, QD, QDD))


def test_a_bad_row_is_reported_by_the_kernel():
    """The kernel marks a row with a non-finite input (the API has rejected it before)."""
    robot = make_robot("panda")
    N = B + 3
    Q = robot.random_q(N, seed=5)
    QD = np.zeros((N, robot.n))
    Q[B + 1, 2] = np.inf
    out = np.empty((N, robot.n))
    bad = kd.newton_euler_batch(False, Q, QD, QD, robot._geom, robot._flags, robot._inertial,
                                robot._gravity, np.zeros((1, 6)), out)  # fmt: skip
    assert bad == B + 2
    ref = looped(robot, Q[:B], QD[:B], QD[:B])
    assert_close(out[:B], ref)


# ---------------------------------------------------------------- the mass matrix in blocks
def crba_looped(robot, Q, **kw):
    """The single-configuration mass matrix, row by row."""
    return np.array([armkit.mass_matrix(robot, q, **kw) for q in Q])


@pytest.mark.parametrize("name", list(ROBOTS))
def test_crba_blocks_equal_the_single_configuration_kernel(name):
    """``crba_block`` gives ``crba_one``'s matrices (the same operations in the same order:
    bit for bit), for every kind of joint and chain and every batch size."""
    robot = ROBOTS[name]()
    for N in SIZES:
        Q = robot.random_q(N, seed=N)
        D = armkit.mass_matrix(robot, Q)
        ref = crba_looped(robot, Q)
        assert_close(D, ref)
        assert np.array_equal(D, ref)
        assert np.array_equal(D, np.swapaxes(D, 1, 2))


@pytest.mark.parametrize("name", ["puma560", "stanford (prismatic)", "armature and friction"])
def test_crba_blocks_with_options(name):
    robot = ROBOTS[name]()
    N = 2 * B + 3
    Q = robot.random_q(N, seed=7)
    for kw in ({"armature": False}, {"payload": 1.5}):
        assert_close(armkit.mass_matrix(robot, Q, **kw), crba_looped(robot, Q, **kw))


def test_crba_blocks_take_the_c_librarys_cos_sin_for_large_joint_values():
    robot = make_robot("panda")
    N = B + 7
    Q = robot.random_q(N, seed=8)
    Q[3, 1], Q[B + 2, 4] = 3e7, -1e12
    assert_close(armkit.mass_matrix(robot, Q), crba_looped(robot, Q))


def test_crba_block_reports_a_bad_row():
    robot = make_robot("puma560")
    N = 2 * B + 3
    Q = robot.random_q(N, seed=9)
    Q[B + 4, 0] = np.nan
    out = np.empty((N, robot.n, robot.n))
    bad = kd.crba_batch(Q, robot._geom, robot._flags, robot._inertial, out)
    assert bad == B + 5
    assert np.array_equal(out[: B + 4], crba_looped(robot, Q[: B + 4]))


# --------------------------------------------------------------- forward dynamics in blocks
def fd_looped(robot, Q, QD, TAU, **kw):
    rows = zip(Q, QD, TAU, strict=True)
    return np.array([armkit.forward_dynamics(robot, q, qd, tau, **kw) for q, qd, tau in rows])


@pytest.mark.parametrize("name", list(ROBOTS))
def test_fd_blocks_equal_the_single_configuration_kernel(name):
    """``fd_block`` (the RNEA block for the bias, the CRBA block for D, Cholesky in the lanes)
    gives ``fd_one``'s accelerations, bit for bit."""
    robot = ROBOTS[name]()
    if name == "one joint" or name.startswith("general"):
        robot = with_armature(robot)  # a random chain may have a joint that moves no inertia
    rng = np.random.default_rng(10)
    for N in SIZES:
        Q = robot.random_q(N, seed=N)
        QD, TAU = rng.normal(size=(2, N, robot.n)) * 2
        qdd = armkit.forward_dynamics(robot, Q, QD, TAU)
        ref = fd_looped(robot, Q, QD, TAU)
        assert_close(qdd, ref)
        assert np.array_equal(qdd, ref)


@pytest.mark.parametrize("name", ["puma560", "stanford (prismatic)", "armature and friction"])
def test_fd_blocks_with_a_wrench_per_row_and_options(name):
    robot = ROBOTS[name]()
    rng = np.random.default_rng(11)
    N = 2 * B + 3
    Q = robot.random_q(N, seed=12)
    QD, TAU = rng.normal(size=(2, N, robot.n))
    F = rng.normal(size=(N, 6))
    for kw in ({"friction": False}, {"armature": False}, {"payload": 1.5}, {"applied": True}):
        batch = armkit.forward_dynamics(robot, Q, QD, TAU, wrench=F, **kw)
        ref = np.array([armkit.forward_dynamics(robot, Q[b], QD[b], TAU[b], wrench=F[b], **kw)
                        for b in range(N)])  # fmt: skip
        assert_close(batch, ref)
    one = armkit.forward_dynamics(robot, Q, QD, TAU, wrench=F[0])
    assert_close(one, fd_looped(robot, Q, QD, TAU, wrench=F[0]))


def test_fd_block_reports_the_first_singular_row():
    """A configuration where D is not positive definite gets status 2 in its lane; the batch
    returns 1 + the index of the first bad row, and the other rows are right."""
    tip = dict(joint="revolute", a=1.0, mass=1.0, inertia=np.zeros((3, 3)))
    robot = armkit.Robot.from_dh([{**tip, "mass": 0.0}, tip], convention="standard")
    N = 2 * B + 3
    Q = np.full((N, 2), 0.3)
    Q[:, 1] = 0.5
    Q[B + 4, 1] = Q[B + 9, 1] = np.pi  # the tip on joint 1's axis: D_11 = 0
    QD, TAU = np.zeros((N, 2)), np.ones((N, 2))
    out = np.empty((N, 2))
    bad = kd.newton_euler_batch(True, Q, QD, TAU, robot._geom, robot._flags, robot._inertial,
                                robot._gravity, np.zeros((1, 6)), out)  # fmt: skip
    assert bad == B + 5
    good = np.ones(N, dtype=bool)
    good[[B + 4, B + 9]] = False
    assert np.array_equal(out[good], fd_looped(robot, Q[good], QD[good], TAU[good]))
    with pytest.raises(armkit.SingularityError, match=rf"at configuration \({B + 4},\)"):
        armkit.forward_dynamics(robot, Q, QD, TAU)


# ------------------------------------------------------------------------ Coriolis matrix
def looped_coriolis(robot, Q, QD):
    """The single-configuration call (``coriolis_one``), row by row."""
    return np.array([armkit.coriolis_matrix(robot, q, qd) for q, qd in zip(Q, QD, strict=True)])


@pytest.mark.parametrize("name", list(ROBOTS))
def test_coriolis_blocks_equal_the_single_configuration_kernel(name):
    robot = ROBOTS[name]()
    rng = np.random.default_rng(7)
    for N in SIZES:
        Q = robot.random_q(N, seed=N)
        QD = rng.normal(size=(N, robot.n)) * 2
        assert_close(armkit.coriolis_matrix(robot, Q, QD), looped_coriolis(robot, Q, QD))


@pytest.mark.parametrize("name", ["puma560", "general pre and post", "armature and friction"])
def test_coriolis_blocks_with_a_payload(name):
    """The payload path (a changed inertial array) takes the same block kernel."""
    robot = ROBOTS[name]()
    rng = np.random.default_rng(8)
    N = 2 * B + 3
    Q = robot.random_q(N, seed=9)
    QD = rng.normal(size=(N, robot.n))
    for payload in (1.5, armkit.Payload(0.7, link=2, point=[0.1, -0.05, 0.2])):
        batch = armkit.coriolis_matrix(robot, Q, QD, payload=payload)
        inertial = _inertial(robot, "coriolis_matrix", payload)
        ref, w = np.empty((N, robot.n, robot.n)), np.empty((robot.n, 37))
        geom, flags = robot._geom, robot._flags
        for b in range(N):  # the scalar kernel, with the payload's inertial parameters
            assert kd.coriolis_into(Q[b], QD[b], geom, flags, inertial, ref[b], w) == 0
        assert_close(batch, ref)


def test_coriolis_blocks_large_joint_values():
    robot = make_robot("puma560")
    rng = np.random.default_rng(10)
    N = B + 7
    Q = robot.random_q(N, seed=10)
    Q[3, 1], Q[B + 2, 4] = 3e7, -1e12
    QD = rng.normal(size=(N, robot.n))
    assert_close(armkit.coriolis_matrix(robot, Q, QD), looped_coriolis(robot, Q, QD))


def test_coriolis_a_bad_row_is_reported_by_the_kernel():
    robot = make_robot("panda")
    N = B + 3
    Q = robot.random_q(N, seed=11)
    QD = np.ones((N, robot.n))
    QD[B + 1, 2] = np.nan
    out = np.empty((N, robot.n, robot.n))
    bad = kd.coriolis_batch(Q, QD, robot._geom, robot._flags, robot._inertial, out)
    assert bad == B + 2
    assert_close(out[:B], looped_coriolis(robot, Q[:B], QD[:B]))
