"""armkit's URDF reading against Pinocchio's own parser (``pinocchio.buildModelFromUrdf``)
on real files written by others, and on the files armkit writes.

Pinocchio's conventions, as used here: its world is the URDF root link's frame (armkit's,
with ``base=None``); a ``continuous`` joint has two configuration numbers ``(cos q, sin q)``
and one velocity; ``computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` is ``[v; w]`` of the
frame's origin in world axes (armkit's ``jacobian`` at the end effector); ``crba`` fills
the upper triangle; ``rnea`` has no friction and, from URDF, no armature. The fingers of a
branching hand are locked at zero with ``buildReducedModel``, as armkit lumps them.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import armkit
from armkit.urdf import read_urdf, read_urdf_file
from conftest import random_chain
from urdf_cases import DATA, HAND, REAL

TOL = 1e-10


def _pin_model(path: Path | None, text: str | None, lock: tuple[str, ...]) -> pin.Model:
    model = pin.buildModelFromUrdf(str(path)) if path else pin.buildModelFromXML(text)
    if lock:
        ids = [model.getJointId(n) for n in lock]
        assert all(i < model.njoints for i in ids), lock
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    return model


def _compare(chain: armkit.UrdfChain, model: pin.Model, samples: int = 8, seed: int = 0) -> None:
    """Tip FK, tip Jacobian (world axes), D, g and inverse dynamics at random q."""
    r = chain.robot
    data = model.createData()
    assert model.nv == r.n
    fid = model.getFrameId(chain.tip)
    assert fid < model.nframes
    joints = [model.joints[model.getJointId(n)] for n in chain.joints]
    iv = [j.idx_v for j in joints]
    rng = np.random.default_rng(seed)
    for _ in range(samples):
        q, qd, qdd = r.random_q(seed=rng), rng.normal(size=r.n), rng.normal(size=r.n)
        qp, vp, ap = np.zeros(model.nq), np.zeros(model.nv), np.zeros(model.nv)
        for i, j in enumerate(joints):
            if j.nq == 2:  # continuous: (cos q, sin q)
                qp[j.idx_q : j.idx_q + 2] = [np.cos(q[i]), np.sin(q[i])]
            else:
                qp[j.idx_q] = q[i]
            vp[j.idx_v], ap[j.idx_v] = qd[i], qdd[i]
        pin.framesForwardKinematics(model, data, qp)
        np.testing.assert_allclose(armkit.fk(r, q), data.oMf[fid].homogeneous, rtol=0, atol=TOL)
        J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)[:, iv]
        np.testing.assert_allclose(armkit.jacobian(r, q), J, rtol=0, atol=TOL)
        M = pin.crba(model, data, qp)
        M = (np.triu(M) + np.triu(M, 1).T)[np.ix_(iv, iv)]
        np.testing.assert_allclose(armkit.mass_matrix(r, q, armature=False), M, rtol=0, atol=TOL)
        g = pin.computeGeneralizedGravity(model, data, qp)[iv]
        np.testing.assert_allclose(armkit.gravity_torques(r, q), g, rtol=0, atol=TOL)
        tau = pin.rnea(model, data, qp, vp, ap)[iv]
        got = armkit.inverse_dynamics(r, q, qd, qdd, friction=False, armature=False)
        np.testing.assert_allclose(got, tau, rtol=0, atol=TOL)


@pytest.mark.parametrize(("name", "tip", "lock"), REAL, ids=[c[0] for c in REAL])
def test_real_files_agree_with_pinocchio(name, tip, lock):
    chain = read_urdf_file(DATA / name, tip=tip)
    _compare(chain, _pin_model(DATA / name, None, lock))


def test_the_other_tips_of_the_ur5_agree_with_pinocchio():
    wrist = ("wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
    for tip, lock in (("ee_link", ()), ("wrist_3_link", ()), ("forearm_link", wrist)):
        chain = read_urdf_file(DATA / "ur5_robot.urdf", tip=tip)  # a wrist locked at zero
        _compare(chain, _pin_model(DATA / "ur5_robot.urdf", None, lock), samples=3)


def test_the_hand_written_file_agrees_with_pinocchio():
    # turned inertial frames, a non-unit axis, -z prismatic, continuous about x, a finger
    _compare(read_urdf(HAND, tip="tip"), _pin_model(None, HAND, ("finger_joint",)))
    _compare(read_urdf(HAND, tip="finger"), _pin_model(None, HAND, ()))


def test_pinocchio_reads_what_armkit_writes(tmp_path):
    """armkit's URDF output, read by Pinocchio: the same robot as armkit's own model
    (so the writer is checked without armkit's reader)."""
    robots = [armkit.load(n) for n in ("puma560", "stanford", "panda", "ur5")]
    robots.append(random_chain(31, convention="modified"))
    for r in robots:
        path = armkit.save(r, tmp_path / f"{r.name}.urdf")
        model = _pin_model(path, None, ())
        model.gravity = pin.Motion(np.array(r.gravity), np.zeros(3))
        chain = read_urdf_file(path)
        assert chain.robot.n == r.n
        # compare Pinocchio's reading of the file with the robot armkit wrote (not read)
        _compare(dataclasses.replace(chain, robot=r), model, samples=4)
