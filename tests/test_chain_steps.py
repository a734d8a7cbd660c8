"""The two ways along the chain: the fused DH step (a robot built from a DH table) and the
general ``pre @ M(q) @ post`` step (any other chain), and the inline cos/sin both use."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from numba import njit

import armkit
from armkit._kernels import chain
from armkit.interop import to_pinocchio
from armkit.model import DH_MODIFIED, DH_STANDARD, HAS_POST, HAS_PRE, PRISMATIC
from conftest import random_inertia, random_transform


# ------------------------------------------------------------------------------ cos, sin
@pytest.fixture(scope="module")
def cos_sin_many():
    @njit
    def run(x, out):
        for i in range(x.shape[0]):
            out[i, 0], out[i, 1] = chain.cos_sin(x[i])

    def call(x):
        out = np.empty((x.shape[0], 2))
        run(x, out)
        return out

    return call


def units_of_2_52(got, ref):
    """``|got - ref|`` in units of ``2^-52 |ref|`` (about one ulp)."""
    return np.abs(got - ref) / (2.0**-52 * np.maximum(np.abs(ref), 2.0**-1022))


def test_cos_sin_is_the_c_librarys_to_1_5_units(cos_sin_many):
    rng = np.random.default_rng(7)
    x = np.concatenate(
        [
            rng.uniform(-4, 4, 200_000),
            rng.uniform(-1e3, 1e3, 100_000),
            rng.uniform(-1e5, 1e5, 100_000),  # up to the end of the cheap reduction
            np.arange(-2000, 2001) * (np.pi / 2),  # sin or cos is near 0: the reduction
            np.arange(-2000, 2001) * (np.pi / 4),
            [0.0, 1e-300, 5e-324, -1e-8, 0.7853981633974483, 1e5, -1e5, 3e7, -1e12],
        ]
    )
    cs = cos_sin_many(x)
    assert units_of_2_52(cs[:, 0], np.cos(x)).max() <= 1.5
    assert units_of_2_52(cs[:, 1], np.sin(x)).max() <= 1.5
    # quadrant by quadrant, the signs
    y = np.array([0.3, 0.3 + np.pi / 2, 0.3 + np.pi, 0.3 + 3 * np.pi / 2, -0.3])
    np.testing.assert_allclose(cos_sin_many(y), np.c_[np.cos(y), np.sin(y)], rtol=1e-15)


def test_cos_sin_of_non_finite_values_is_nan(cos_sin_many):
    assert np.isnan(cos_sin_many(np.array([np.inf, -np.inf, np.nan]))).all()


# ------------------------------------------------------------- fused DH vs the general step
def general_path(robot: armkit.Robot) -> armkit.Robot:
    """The same robot with the DH bits cleared: every kernel takes the general step
    ``pre @ M(q) @ post`` with the same factors."""
    copy = robot.replace()
    object.__setattr__(copy, "_flags", copy._flags & ~(DH_STANDARD | DH_MODIFIED))
    return copy


def all_quantities(robot, Q, QD, QDD):
    return {
        "fk": armkit.fk(robot, Q),
        "fk_all": armkit.fk_all(robot, Q),
        "jacobian": armkit.jacobian(robot, Q),
        "jacobian ee": armkit.jacobian(robot, Q, frame="ee"),
        "jacobian link 2": armkit.jacobian(robot, Q, link=2, point=[0.1, -0.2, 0.3]),
        "gravity": armkit.gravity_torques(robot, Q),
        "D": armkit.mass_matrix(robot, Q),
        "C": armkit.coriolis_matrix(robot, Q, QD),
        "c_ijk": armkit.christoffel(robot, Q[:3]),
        "tau": armkit.inverse_dynamics(robot, Q, QD, QDD),
        "qdd": armkit.forward_dynamics(robot, Q, QD, QDD),
        "K": armkit.kinetic_energy(robot, Q, QD),
        "P": armkit.potential_energy(robot, Q),
    }


def test_dh_robots_take_the_fused_step():
    assert all(armkit.load("puma560")._flags & DH_STANDARD)
    assert all(armkit.load("panda")._flags & DH_MODIFIED)
    assert not any(general_path(armkit.load("panda"))._flags & (DH_STANDARD | DH_MODIFIED))


def test_fused_step_equals_the_general_step(robot):
    """Standard and modified DH, revolute and prismatic joints, offsets, base and tool: every
    kernel gives the same numbers either way."""
    rng = np.random.default_rng(4)
    Q = robot.random_q(6, seed=4)
    QD, QDD = rng.normal(size=(2, 6, robot.n))
    fused = all_quantities(robot, Q, QD, QDD)
    general = all_quantities(general_path(robot), Q, QD, QDD)
    for key, value in fused.items():
        scale = max(1.0, float(np.abs(value).max()))
        np.testing.assert_allclose(value, general[key], rtol=0, atol=1e-12 * scale, err_msg=key)
    # one configuration: the single-call fast paths
    q, qd, qdd = Q[0], QD[0], QDD[0]
    g = general_path(robot)
    for f, args in [
        (armkit.fk, (q,)),
        (armkit.jacobian, (q,)),
        (armkit.mass_matrix, (q,)),
        (armkit.inverse_dynamics, (q, qd, qdd)),
        (armkit.forward_dynamics, (q, qd, qdd)),
        (armkit.coriolis_matrix, (q, qd)),
    ]:
        np.testing.assert_allclose(f(robot, *args), f(g, *args), rtol=0, atol=1e-11)


# ------------------------------------------------------------------- a chain that is not DH
def general_chain(seed: int, n: int = 6) -> armkit.Robot:
    """A chain whose joints are placed by arbitrary rigid transforms ``pre_i``, ``post_i``
    (as a URDF would place them), made by hand from a DH robot's packed arrays."""
    rng = np.random.default_rng(seed)
    links = [
        armkit.Link(
            joint="prismatic" if i % 3 == 1 else "revolute",
            mass=rng.uniform(0.2, 3.0),
            com=rng.uniform(-0.2, 0.2, 3),
            inertia=random_inertia(rng),
            qlim=(-0.4, 0.6) if i % 3 == 1 else (-2.5, 2.5),
        )
        for i in range(n)
    ]
    robot = armkit.Robot(
        links=tuple(links),
        convention="standard",
        name=f"general-{seed}",
        base=random_transform(rng),
        tool=random_transform(rng),
        gravity=rng.normal(size=3) * 5,
    )
    geom, flags = robot._geom, robot._flags
    for i in range(n):
        geom[1 + 2 * i] = random_transform(rng)
        geom[2 + 2 * i] = random_transform(rng)
        flags[i] = HAS_PRE | HAS_POST | (PRISMATIC if i % 3 == 1 else 0)
    return robot


def test_a_chain_that_is_not_dh_agrees_with_pinocchio():
    robot = general_chain(21)
    assert not any(robot._flags & (DH_STANDARD | DH_MODIFIED))
    pm = to_pinocchio(robot)  # built from robot.joint_placements, the packed factors
    model, data = pm.model, pm.data
    rng = np.random.default_rng(5)
    Q = robot.random_q(5, seed=5)
    QD, QDD = rng.normal(size=(2, 5, robot.n))
    T = armkit.fk(robot, Q)
    J = armkit.jacobian(robot, Q)
    D = armkit.mass_matrix(robot, Q)
    C = armkit.coriolis_matrix(robot, Q, QD)
    TAU = armkit.inverse_dynamics(robot, Q, QD, QDD)
    ACC = armkit.forward_dynamics(robot, Q, QD, QDD)
    for b in range(5):
        q, qd, qdd = Q[b], QD[b], QDD[b]
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(T[b], data.oMf[pm.ee].homogeneous, atol=1e-12)
        J_pin = pin.computeFrameJacobian(model, data, q, pm.ee, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(J[b], J_pin, atol=1e-12)
        M = pin.crba(model, data, q)
        np.testing.assert_allclose(D[b], np.triu(M) + np.triu(M, 1).T, atol=1e-11)
        np.testing.assert_allclose(C[b], pin.computeCoriolisMatrix(model, data, q, qd), atol=1e-11)
        np.testing.assert_allclose(TAU[b], pin.rnea(model, data, q, qd, qdd), atol=1e-10)
        np.testing.assert_allclose(ACC[b], pin.aba(model, data, q, qd, qdd), atol=1e-9)


def test_dh_numbers_are_read_off_the_factors():
    """The fused step reads theta, d, a and alpha off pre/post: for a DH row with every
    number nonzero, one step equals the row's matrix."""
    for convention in ("standard", "modified"):
        for joint in ("revolute", "prismatic"):
            row = dict(joint=joint, a=0.3, alpha=-1.1, d=0.25, theta=0.7)
            robot = armkit.Robot.from_dh([row], convention=convention)
            q = np.array([0.4])
            theta = 0.7 + (0.4 if joint == "revolute" else 0.0)
            d = 0.25 + (0.4 if joint == "prismatic" else 0.0)
            ct, st = math.cos(theta), math.sin(theta)
            ca, sa = math.cos(-1.1), math.sin(-1.1)
            Rz = np.array([[ct, -st, 0, 0], [st, ct, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
            Tz = np.eye(4)
            Tz[2, 3] = d
            Tx = np.eye(4)
            Tx[0, 3] = 0.3
            Rx = np.array([[1, 0, 0, 0], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1]])
            A = Rz @ Tz @ Tx @ Rx if convention == "standard" else Rx @ Tx @ Rz @ Tz
            np.testing.assert_allclose(armkit.fk(robot, q), A, atol=1e-15)
