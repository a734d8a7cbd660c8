"""armkit.interop.to_pinocchio: the same robot as a Pinocchio model."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import armkit
from armkit.interop import to_pinocchio


def test_to_pinocchio_reproduces_kinematics_and_dynamics(robot):
    P = to_pinocchio(robot)
    assert P.model.nq == robot.n and len(P.frames) == robot.n + 1
    for q in robot.random_q(5, seed=1):
        qd = np.linspace(-1.0, 1.0, robot.n)
        qdd = np.linspace(0.5, -0.5, robot.n)
        pin.framesForwardKinematics(P.model, P.data, q)
        np.testing.assert_allclose(P.data.oMf[P.ee].homogeneous, armkit.fk(robot, q), atol=1e-12)
        frames = armkit.fk_all(robot, q)
        for k, fid in enumerate(P.frames):
            np.testing.assert_allclose(P.data.oMf[fid].homogeneous, frames[k], atol=1e-12)
        J = pin.computeFrameJacobian(P.model, P.data, q, P.ee, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(J, armkit.jacobian(robot, q), atol=1e-12)
        np.testing.assert_allclose(
            pin.computeGeneralizedGravity(P.model, P.data, q), armkit.gravity_torques(robot, q),
            rtol=1e-10, atol=1e-10,
        )  # fmt: skip
        D = pin.crba(P.model, P.data, q)
        D = np.triu(D) + np.triu(D, 1).T
        np.testing.assert_allclose(D, armkit.mass_matrix(robot, q), rtol=1e-10, atol=1e-10)
        tau = pin.rnea(P.model, P.data, q, qd, qdd)
        np.testing.assert_allclose(
            tau, armkit.inverse_dynamics(robot, q, qd, qdd, friction=False), rtol=1e-9, atol=1e-9
        )


def test_to_pinocchio_carries_armature_gravity_and_limits():
    robot = armkit.load("puma560")
    P = to_pinocchio(robot)
    np.testing.assert_allclose(P.model.armature, [lk.armature for lk in robot.links])
    np.testing.assert_allclose(P.model.gravity.linear, robot.gravity)
    np.testing.assert_allclose(P.model.lowerPositionLimit, robot.qlim[:, 0])
    no_limits = armkit.Robot.from_dh([{"joint": "revolute"}], convention="standard")
    assert to_pinocchio(no_limits).model.upperPositionLimit[0] >= 1e10
