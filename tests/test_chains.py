"""Every kind of chain through every kernel: standard DH, modified DH and general chains
(``Robot.from_placements``), with base and tool, revolute and prismatic joints.

- A DH robot and the same robot written as a general chain (joint placements and axes)
  give the same numbers: the DH step of the kernels equals the general step.
- A general chain agrees with Pinocchio.
- For hypothesis-drawn chains and configurations, a batched call equals a loop of single
  calls, bit for bit, whatever the batch shape.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st

import armkit
from armkit.interop import to_pinocchio
from armkit.transforms import transform
from conftest import random_chain, random_inertia, random_transform


def as_general_chain(robot: armkit.Robot) -> armkit.Robot:
    """The same robot as a general chain whose link i frame is joint i's frame moved by the
    joint: for standard DH (``T_{i-1,i} = Rz(q) post_i``) that frame is ``{i-1} @ Rz(q)``,
    so each placement is the previous ``post`` and link inertias move by ``post_i``; for
    modified DH (``pre_i @ Rz(q)``) the frames are the DH frames themselves."""
    pre, post = robot.joint_placements
    placements, links = [], []
    carry = np.eye(4)  # what is left of the previous step
    for i, lk in enumerate(robot.links):
        placements.append(carry @ pre[i])
        P = post[i]  # frame {i} in the moved joint frame
        extra = dict(
            name=lk.name, qlim=lk.qlim, armature=lk.armature, viscous=lk.viscous,
            coulomb=lk.coulomb, qd_max=lk.qd_max, tau_max=lk.tau_max,
        )  # fmt: skip
        if lk.mass is not None:
            R = P[:3, :3]
            extra.update(mass=lk.mass, com=P[:3, :3] @ lk.com + P[:3, 3],
                         inertia=R @ lk.inertia @ R.T)  # fmt: skip
        links.append(extra)
        carry = P
    return armkit.Robot.from_placements(
        placements,
        joints=robot.structure,
        links=links,
        name=robot.name + "-general",
        base=robot.base,
        tool=carry @ robot.tool,
        gravity=robot.gravity,
    )


def quantities(robot, Q, QD, QDD, frames=True):
    out = {
        "fk": armkit.fk(robot, Q),
        "jacobian": armkit.jacobian(robot, Q),
        "jacobian ee": armkit.jacobian(robot, Q, frame="ee"),
        "gravity": armkit.gravity_torques(robot, Q),
        "D": armkit.mass_matrix(robot, Q),
        "C": armkit.coriolis_matrix(robot, Q, QD),
        "c_ijk": armkit.christoffel(robot, Q),
        "tau": armkit.inverse_dynamics(robot, Q, QD, QDD),
        "qdd": armkit.forward_dynamics(robot, Q, QD, QDD),
        "K": armkit.kinetic_energy(robot, Q, QD),
        "P": armkit.potential_energy(robot, Q),
        "J^T F": armkit.joint_torques(robot, Q, np.arange(1.0, 7.0)),
    }
    if frames:  # frames {i} of a DH robot differ from its general chain's
        out["fk_all"] = armkit.fk_all(robot, Q)
        out["jacobian link 2"] = armkit.jacobian(robot, Q, link=2, point=[0.1, -0.2, 0.3])
    return out


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_a_dh_robot_equals_itself_as_a_general_chain(convention):
    robot = random_chain(31, convention=convention)
    general = as_general_chain(robot)
    assert general.convention == "general"
    rng = np.random.default_rng(4)
    Q = robot.random_q(5, seed=4)
    QD, QDD = rng.normal(size=(2, 5, robot.n))
    a = quantities(robot, Q, QD, QDD, frames=convention == "modified")
    b = quantities(general, Q, QD, QDD, frames=convention == "modified")
    for key, value in a.items():
        scale = max(1.0, float(np.abs(value).max()))
        np.testing.assert_allclose(b[key], value, rtol=0, atol=1e-12 * scale, err_msg=key)
    for k in range(5):  # one configuration at a time: the single-call fast path
        single = quantities(general, Q[k], QD[k], QDD[k], frames=False)
        for key, value in single.items():
            scale = max(1.0, float(np.abs(value).max()))
            np.testing.assert_allclose(value, a[key][k], rtol=0, atol=1e-12 * scale)


def general_chain(seed: int, n: int = 6) -> armkit.Robot:
    """A chain of arbitrary placements and axes (as a URDF would give them)."""
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(n, 3))
    kinds = "".join("P" if i % 3 == 1 else "R" for i in range(n))
    links = [
        dict(
            mass=rng.uniform(0.2, 3.0),
            com=rng.uniform(-0.2, 0.2, 3),
            inertia=random_inertia(rng),
            qlim=(-0.4, 0.6) if k == "P" else (-2.5, 2.5),
            armature=0.01 * i,
        )
        for i, k in enumerate(kinds)
    ]
    return armkit.Robot.from_placements(
        [random_transform(rng) for _ in range(n)],
        axes=axes,
        joints=kinds,
        links=links,
        name=f"general-{seed}",
        base=random_transform(rng),
        tool=random_transform(rng),
        gravity=rng.normal(size=3) * 5,
    )


def test_a_general_chain_agrees_with_pinocchio():
    robot = general_chain(21)
    pm = to_pinocchio(robot)
    model, data = pm.model, pm.data
    rng = np.random.default_rng(5)
    Q = robot.random_q(5, seed=5)
    QD, QDD = rng.normal(size=(2, 5, robot.n))
    T = armkit.fk(robot, Q)
    J = armkit.jacobian(robot, Q)
    D = armkit.mass_matrix(robot, Q)
    C = armkit.coriolis_matrix(robot, Q, QD)
    G = armkit.gravity_torques(robot, Q)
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
        np.testing.assert_allclose(G[b], pin.computeGeneralizedGravity(model, data, q), atol=1e-11)
        np.testing.assert_allclose(TAU[b], pin.rnea(model, data, q, qd, qdd), atol=1e-10)
        np.testing.assert_allclose(ACC[b], pin.aba(model, data, q, qd, qdd), atol=1e-9)


def test_one_dh_step_is_the_rows_matrix():
    """For a DH row with every number nonzero, one step equals the row's matrix
    (standard ``Rz Tz Tx Rx``, modified ``Rx Tx Rz Tz``), revolute and prismatic."""
    for convention in ("standard", "modified"):
        for joint in ("revolute", "prismatic"):
            row = dict(joint=joint, a=0.3, alpha=-1.1, d=0.25, theta=0.7)
            robot = armkit.Robot.from_dh([row], convention=convention)
            q = np.array([0.4])
            theta = 0.7 + (0.4 if joint == "revolute" else 0.0)
            d = 0.25 + (0.4 if joint == "prismatic" else 0.0)
            ct, st_ = math.cos(theta), math.sin(theta)
            ca, sa = math.cos(-1.1), math.sin(-1.1)
            Rz = np.array([[ct, -st_, 0, 0], [st_, ct, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
            Tz, Tx = transform(p=[0, 0, d]), transform(p=[0.3, 0, 0])
            Rx = np.array([[1, 0, 0, 0], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1]])
            A = Rz @ Tz @ Tx @ Rx if convention == "standard" else Rx @ Tx @ Rz @ Tz
            np.testing.assert_allclose(armkit.fk(robot, q), A, atol=1e-15)
            np.testing.assert_allclose(armkit.fk(robot, q[None])[0], A, atol=1e-15)


# ------------------------------------------------------------------ batched == looped
def drawn_robot(kind: str, seed: int, n: int) -> armkit.Robot:
    if kind == "general":
        return general_chain(seed, n)
    return random_chain(seed, n=n, convention=kind)


BATCH_SHAPES = [(1,), (5,), (3, 1, 2), (2, 3), (11,), (3, 4)]  # 8 and more: in lanes


@given(
    kind=st.sampled_from(["standard", "modified", "general"]),
    seed=st.integers(0, 10_000),
    n=st.integers(1, 7),
    shape=st.sampled_from(BATCH_SHAPES),
)
def test_batched_equals_looped_for_drawn_chains(kind, seed, n, shape):
    robot = drawn_robot(kind, seed, n)
    rng = np.random.default_rng(seed)
    Q = robot.random_q(shape, seed=seed)
    QD, QDD = rng.normal(size=(2, *shape, n))
    F = rng.normal(size=(*shape, 6))
    batched = {
        "fk": armkit.fk(robot, Q),
        "fk_all": armkit.fk_all(robot, Q),
        "J": armkit.jacobian(robot, Q),
        "J local": armkit.jacobian(robot, Q, link=n, point=[0.1, 0, 0], frame="local"),
        "J ee": armkit.jacobian(robot, Q, frame="ee"),
        "g": armkit.gravity_torques(robot, Q),
        "D": armkit.mass_matrix(robot, Q),
        "C": armkit.coriolis_matrix(robot, Q, QD),
        "c": armkit.christoffel(robot, Q),
        "tau": armkit.inverse_dynamics(robot, Q, QD, QDD),
        "tau F": armkit.inverse_dynamics(robot, Q, QD, QDD, wrench=F),
        "qdd": armkit.forward_dynamics(robot, Q, QD, QDD),
        "K": armkit.kinetic_energy(robot, Q, QD),
        "P": armkit.potential_energy(robot, Q),
        "J^T F": armkit.joint_torques(robot, Q, F),
    }
    for idx in np.ndindex(*shape):
        q, qd, qdd, f = Q[idx], QD[idx], QDD[idx], F[idx]
        looped = {
            "fk": armkit.fk(robot, q),
            "fk_all": armkit.fk_all(robot, q),
            "J": armkit.jacobian(robot, q),
            "J local": armkit.jacobian(robot, q, link=n, point=[0.1, 0, 0], frame="local"),
            "J ee": armkit.jacobian(robot, q, frame="ee"),
            "g": armkit.gravity_torques(robot, q),
            "D": armkit.mass_matrix(robot, q),
            "C": armkit.coriolis_matrix(robot, q, qd),
            "c": armkit.christoffel(robot, q),
            "tau": armkit.inverse_dynamics(robot, q, qd, qdd),
            "tau F": armkit.inverse_dynamics(robot, q, qd, qdd, wrench=f),
            "qdd": armkit.forward_dynamics(robot, q, qd, qdd),
            "K": armkit.kinetic_energy(robot, q, qd),
            "P": armkit.potential_energy(robot, q),
            "J^T F": armkit.joint_torques(robot, q, f),
        }
        for key, value in looped.items():
            np.testing.assert_array_equal(batched[key][idx], value, err_msg=key)


@pytest.mark.parametrize("n", [46, 120])
def test_long_chains_agree_with_pinocchio(n):
    """Chains of 46 and 120 joints (scratch of thousands of numbers, matrices far larger
    than an arm's): single calls agree with Pinocchio and equal the batch."""
    robot = random_chain(3, n=n, convention="standard")
    pm = to_pinocchio(robot)
    Q = robot.random_q(2, seed=1)
    qd, tau = np.linspace(-0.5, 0.5, n), np.linspace(-1.0, 1.0, n)
    for q in Q:
        D = armkit.mass_matrix(robot, q)
        Dp = pin.crba(pm.model, pm.data, q)
        Dp = np.triu(Dp) + np.triu(Dp, 1).T
        np.testing.assert_allclose(D, Dp, rtol=0, atol=1e-9 * np.abs(Dp).max())
        tau_p = pin.rnea(pm.model, pm.data, q, qd, tau)
        tau_a = armkit.inverse_dynamics(robot, q, qd, tau, friction=False)
        np.testing.assert_allclose(tau_a, tau_p, rtol=0, atol=1e-9 * np.abs(tau_p).max())
        qdd_p = pin.aba(pm.model, pm.data, q, qd, tau)
        qdd = armkit.forward_dynamics(robot, q, qd, tau, friction=False)
        np.testing.assert_allclose(qdd, qdd_p, rtol=0, atol=1e-7 * np.abs(qdd_p).max())
        C = armkit.coriolis_matrix(robot, q, qd)
        np.testing.assert_allclose(
            C @ qd,
            tau_p - armkit.inverse_dynamics(robot, q, np.zeros(n), tau, friction=False),
            rtol=0,
            atol=1e-8 * np.abs(tau_p).max(),
        )
    np.testing.assert_array_equal(armkit.mass_matrix(robot, Q)[1], armkit.mass_matrix(robot, Q[1]))
    np.testing.assert_array_equal(
        armkit.forward_dynamics(robot, Q, qd, tau)[0], armkit.forward_dynamics(robot, Q[0], qd, tau)
    )
