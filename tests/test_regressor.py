"""The regressor ``tau = Y(q, qd, qdd) pi`` (armkit.regressor) and the parameter vector
(armkit.inertial_parameters): Y @ pi against inverse dynamics, Y's column space against
Pinocchio's computeJointTorqueRegressor, batches against loops, and pi and back."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

import armkit
from armkit import InputError, ModelError
from armkit.urdf import read_urdf_file
from conftest import random_chain, random_inertia
from pin_dh import build
from urdf_cases import DATA, REAL

TOL = 1e-12


def with_friction_and_armature(robot: armkit.Robot, seed: int = 4) -> armkit.Robot:
    """The robot with random friction and armature (and random inertial parameters for
    the links that have none: the SCARA and cylindrical files give geometry alone)."""
    rng = np.random.default_rng(seed)
    links = []
    for lk in robot.links:
        if not lk.has_inertia:
            lk = lk.replace(mass=rng.uniform(0.2, 3), com=rng.uniform(-0.2, 0.2, 3),
                            inertia=random_inertia(rng))  # fmt: skip
        links.append(lk.replace(viscous=rng.uniform(0.1, 2), coulomb=rng.uniform(0.1, 2),
                                armature=rng.uniform(0.01, 0.5)))  # fmt: skip
    return robot.replace(links=tuple(links))


def states(robot: armkit.Robot, count: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    q = robot.random_q(count, seed=rng)
    return q, rng.normal(size=q.shape), rng.normal(size=q.shape)


def assert_torques(robot: armkit.Robot, count: int = 6, seed: int = 1) -> None:
    """Y @ pi == inverse_dynamics, relative to the torques' size, with each choice of
    columns; one configuration (the single-call path) and a batch."""
    q, qd, qdd = states(robot, count, seed)
    for friction in (False, True):
        for armature in (False, True):
            options = dict(friction=friction, armature=armature)
            pi = armkit.inertial_parameters(robot, **options).values
            tau = armkit.inverse_dynamics(robot, q, qd, qdd, **options)
            Y = armkit.regressor(robot, q, qd, qdd, **options)
            assert Y.shape == (count, robot.n, pi.size)
            scale = max(1.0, np.abs(tau).max())
            np.testing.assert_allclose(Y @ pi, tau, rtol=0, atol=TOL * scale)
            one = armkit.regressor(robot, q[0], qd[0], qdd[0], **options)
            np.testing.assert_allclose(one @ pi, tau[0], rtol=0, atol=TOL * scale)


@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("seed", [3, 8])
def test_Y_pi_is_inverse_dynamics_on_random_chains(convention, seed):
    # random_chain: R P R R P R R joints, offsets, a base, a tool and a random gravity
    assert_torques(with_friction_and_armature(random_chain(seed, convention=convention)))


def test_Y_pi_is_inverse_dynamics_on_the_built_in_robots(builtin):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", armkit.ModelWarning)  # planar arms: idle gravity
        assert_torques(with_friction_and_armature(builtin))


@pytest.mark.parametrize("name", ["ur5_robot.urdf", "kinova.urdf"])
def test_Y_pi_is_inverse_dynamics_on_urdf_files(name):
    tip = next(tip for file, tip, _ in REAL if file == name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the files' implausible inertias
        robot = read_urdf_file(DATA / name, tip=tip).robot
    assert robot.convention == "general"
    assert_torques(with_friction_and_armature(robot))


def test_a_hand_checked_pendulum():
    """One revolute link about the world z, frame {1} at its tip ``o1 = l (cos q, sin q)``,
    gravity along -y: ``P = g (m l sin q + h_x sin q + h_y cos q)`` (``h = m c`` in frame
    {1}) and the inertia about the joint ``I_zz + 2 l h_x + l^2 m`` (``I_zz`` about o1), so
    ``tau = (I_zz + 2 l h_x + l^2 m) qdd + g ((m l + h_x) cos q - h_y sin q)``: the row,
    entry by entry."""
    l, g = 0.7, 9.81
    robot = armkit.Robot.from_dh(
        [dict(a=l, mass=2.0, com=[-l / 2, 0, 0], inertia=np.diag([0.0, 0.1, 0.1]))],
        convention="standard", gravity=[0, -g, 0],
    )  # fmt: skip
    q, qd, qdd = 0.3, 1.5, -0.4
    Y = armkit.regressor(robot, [q], [qd], [qdd])[0]
    names = armkit.inertial_parameters(robot).names
    row = dict(zip(names, Y, strict=True))
    assert row["I1_zz"] == pytest.approx(qdd, abs=TOL)
    assert row["mc1_x"] == pytest.approx(2 * l * qdd + g * np.cos(q), abs=TOL)
    assert row["mc1_y"] == pytest.approx(-g * np.sin(q), abs=TOL)
    assert row["m1"] == pytest.approx(l * l * qdd + g * l * np.cos(q), abs=TOL)
    for k in ("mc1_z", "I1_xx", "I1_xy", "I1_xz", "I1_yy", "I1_yz"):
        assert row[k] == pytest.approx(0.0, abs=TOL)


def pinocchio_regressor(robot: armkit.Robot, q, qd, qdd):
    model, data, _, _ = build(robot)
    return np.vstack([
        pin.computeJointTorqueRegressor(model, data, q[b], qd[b], qdd[b]).copy()
        for b in range(q.shape[0])
    ])  # fmt: skip


def rank(A: np.ndarray) -> int:
    s = np.linalg.svd(A, compute_uv=False)
    return int((s > s[0] * max(A.shape) * np.finfo(float).eps * 10).sum())


@pytest.mark.parametrize("name", ["puma560", "stanford", "panda", "random-modified"])
def test_column_space_is_pinocchios(name):
    """Over the same states, Y and Pinocchio's regressor (parameters in the joint frames,
    in its order m, mc, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz) span the same space: the rank
    of [Y, Y_pin] is the rank of each. Pinocchio's parameters of link i are an invertible
    linear map of armkit's, so the map is found by least squares and checked exact."""
    from conftest import make_robot

    robot = make_robot(name)
    q, qd, qdd = states(robot, 40, seed=5)
    Y = armkit.regressor(robot, q, qd, qdd).reshape(-1, 10 * robot.n)
    Yp = pinocchio_regressor(robot, q, qd, qdd)
    r = rank(Y)
    assert r == rank(Yp) == rank(np.hstack([Y, Yp]))
    assert r < 10 * robot.n  # a fixed base: some parameters never show
    # and link by link: Yp's block i is Y's block i times an invertible 10x10 map
    for i in range(robot.n):
        A, B = Y[:, 10 * i : 10 * i + 10], Yp[:, 10 * i : 10 * i + 10]
        X, *_ = np.linalg.lstsq(A, B, rcond=None)
        np.testing.assert_allclose(A @ X, B, rtol=0, atol=1e-9 * max(1.0, np.abs(B).max()))


@pytest.mark.parametrize("shape", [(), (1,), (5,), (3, 1, 2)])
def test_batched_equals_looped(shape):
    robot = with_friction_and_armature(armkit.load("puma560"))
    rng = np.random.default_rng(2)
    q = rng.uniform(-2, 2, (*shape, 6))
    qd, qdd = rng.normal(size=(*shape, 6)), rng.normal(size=(6,))  # qdd broadcasts
    Y = armkit.regressor(robot, q, qd, qdd, friction=True, armature=True)
    assert Y.shape == (*shape, 6, 78)
    for idx in np.ndindex(*shape):
        one = armkit.regressor(robot, q[idx], qd[idx], qdd, friction=True, armature=True)
        np.testing.assert_array_equal(Y[idx], one)


def test_a_robot_without_masses_has_a_regressor_but_no_parameters():
    robot = random_chain(3, n=4, inertia=False)
    q, qd, qdd = states(robot, 3)
    assert armkit.regressor(robot, q, qd, qdd).shape == (3, 4, 40)
    with pytest.raises(ModelError, match="inertial parameters"):
        armkit.inertial_parameters(robot)


def test_inputs_are_checked_as_inverse_dynamics_checks_them():
    robot = armkit.load("puma560")
    z = np.zeros(6)
    with pytest.raises(InputError, match=r"qd must have shape \(6,\)"):
        armkit.regressor(robot, z, np.zeros(5), z)
    with pytest.raises(InputError, match="qdd"):
        armkit.regressor(robot, z, z, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(InputError, match="friction must be True or False"):
        armkit.regressor(robot, z, z, z, friction="yes")
    with pytest.raises(InputError, match="robot"):
        armkit.regressor("puma560", z, z, z)
    out = np.empty((6, 60))
    assert armkit.regressor(robot, z, z, z, out=out) is out
    with pytest.raises(InputError, match="out"):
        armkit.regressor(robot, z, z, z, out=np.empty((6, 61)))


def test_parameters_and_back(robot):
    robot = with_friction_and_armature(robot)
    p = armkit.inertial_parameters(robot, friction=True, armature=True)
    assert len(p) == 13 * robot.n and p.names[:4] == ("m1", "mc1_x", "mc1_y", "mc1_z")
    assert p.names[4:13] == ("I1_xx", "I1_xy", "I1_xz", "I1_yy", "I1_yz", "I1_zz",
                             "fv1", "fc1", "Ia1")  # fmt: skip
    lk = robot.links[1]
    assert p["m2"] == lk.mass
    np.testing.assert_allclose([p["mc2_x"], p["mc2_y"], p["mc2_z"]], lk.mass * lk.com)
    c = lk.com  # the parallel-axis step, entry by entry
    assert p["I2_xx"] == pytest.approx(lk.inertia[0, 0] + lk.mass * (c[1] ** 2 + c[2] ** 2))
    assert p["I2_xy"] == pytest.approx(lk.inertia[0, 1] - lk.mass * c[0] * c[1])
    back = p.to_robot()
    for a, b in zip(back.links, robot.links, strict=True):
        assert a.mass == pytest.approx(b.mass, rel=1e-14)
        np.testing.assert_allclose(a.com, b.com, rtol=0, atol=1e-14)
        np.testing.assert_allclose(a.inertia, b.inertia, rtol=0, atol=1e-14)
        assert (a.viscous, a.coulomb, a.armature) == (b.viscous, b.coulomb, b.armature)
    # without friction and armature in the vector, to_robot keeps the robot's own
    kept = armkit.inertial_parameters(robot).to_robot()
    assert [k.viscous for k in kept.links] == [k.viscous for k in robot.links]


def test_to_robot_refuses_what_no_body_has():
    robot = armkit.load("puma560")
    p = armkit.inertial_parameters(robot)
    pi = p.values.copy()
    pi[10] = -1.0
    with pytest.raises(ModelError, match=r"link 2 .*mass m2 = -1 is negative"):
        p.to_robot(pi)
    pi = p.values.copy()
    pi[0], pi[1] = 0.0, 0.5
    with pytest.raises(ModelError, match="mass m1 is 0 but the first moment"):
        p.to_robot(pi)
    pi = p.values.copy()
    pi[14] = -5.0  # I2_xx about the origin far below what the mass needs
    with pytest.raises(ModelError, match="positive semi-definite"):
        p.to_robot(pi)
    with pytest.raises(InputError, match=r"shape \(60,\)"):
        p.to_robot(np.zeros(59))
    pi = p.values.copy()
    pi[3] = np.nan
    with pytest.raises(InputError, match="mc1_z is nan"):
        p.to_robot(pi)
    with pytest.raises(KeyError, match="no parameter"):
        p["m9"]
