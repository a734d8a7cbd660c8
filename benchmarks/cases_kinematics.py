"""Forward kinematics and the end-effector Jacobian (world axes), library by library.

Every ``bind_*`` takes the per-robot :class:`_adapters.Models` and returns the callables
that are timed: where it can, the library's own function with the arguments around the
configuration (``Bound.lead``, ``Bound.trail``), so that a call costs what a user's call
would and no more.
"""

from __future__ import annotations

import armkit
from _adapters import Models, mr_jacobian_to_armkit
from _cases import Bound, Impl, Operation, armkit_into

ROBOTS = ("puma560", "panda")


# ----------------------------------------------------------------------------- FK
def fk_armkit(m: Models) -> Bound:
    fk, robot = armkit.fk, m.robot
    return Bound(one=fk, lead=(robot,), many=lambda Q: fk(robot, Q))


def fk_pinocchio(m: Models) -> Bound:
    import pinocchio as pin

    model, data, ee = m.pinocchio.model, m.pinocchio.data, m.pinocchio.ee
    frames_fk, oMf = pin.framesForwardKinematics, m.pinocchio.data.oMf

    def one(q):
        frames_fk(model, data, q)
        return oMf[ee].homogeneous  # a new (4, 4) array, as armkit returns

    return Bound(one=one)


def fk_pinocchio_one_frame(m: Models) -> Bound:
    import pinocchio as pin

    model, data, ee = m.pinocchio.model, m.pinocchio.data, m.pinocchio.ee
    joints_fk, frame_fk = pin.forwardKinematics, pin.updateFramePlacement

    def one(q):
        joints_fk(model, data, q)
        return frame_fk(model, data, ee).homogeneous

    return Bound(one=one)


def fk_rtb(m: Models) -> Bound:
    return Bound(one=m.rtb.fkine, to_armkit=lambda T, row: T.A)


def fk_rtb_ets(m: Models) -> Bound:
    ev = m.rtb_ets.eval
    return Bound(one=ev, many=ev)  # eval takes an (N, n) trajectory too, looped in C


def fk_mr(m: Models) -> Bound:
    import modern_robotics as mr

    return Bound(one=mr.FKinSpace, lead=(m.mr.M, m.mr.Slist))


# ----------------------------------------------------------------------- Jacobian
def jacobian_armkit(m: Models) -> Bound:
    jac, robot = armkit.jacobian, m.robot
    return Bound(one=jac, lead=(robot,), many=lambda Q: jac(robot, Q))


def jacobian_pinocchio(m: Models) -> Bound:
    import pinocchio as pin

    model, data, ee = m.pinocchio.model, m.pinocchio.data, m.pinocchio.ee
    axes = pin.LOCAL_WORLD_ALIGNED
    return Bound(one=pin.computeFrameJacobian, lead=(model, data), trail=(ee, axes))


def jacobian_rtb(m: Models) -> Bound:
    return Bound(one=m.rtb.jacob0)


def jacobian_rtb_ets(m: Models) -> Bound:
    return Bound(one=m.rtb_ets.jacob0)


def jacobian_mr(m: Models) -> Bound:
    import modern_robotics as mr

    jac, M, S = mr.JacobianSpace, m.mr.M, m.mr.Slist

    def to_armkit(Js, row):  # [omega; v_s] about the world origin -> [v; omega] of the ee
        return mr_jacobian_to_armkit(Js, mr.FKinSpace(M, S, row[0])[:3, 3])

    return Bound(one=jac, lead=(S,), to_armkit=to_armkit)


OPERATIONS = [
    Operation(
        "fk",
        "T_world_ee, (4, 4)",
        ("q",),
        (
            Impl("armkit", fk_armkit, "armkit.fk(robot, q); batch: armkit.fk(robot, Q)"),
            armkit_into(armkit.fk, "armkit.fk(robot, Q, out=T)"),
            Impl(
                "pinocchio",
                fk_pinocchio,
                "pin.framesForwardKinematics(model, data, q); data.oMf[ee].homogeneous",
            ),
            Impl(
                "pinocchio (one frame)",
                fk_pinocchio_one_frame,
                "pin.forwardKinematics(model, data, q); pin.updateFramePlacement(model, data, "
                "ee).homogeneous: only the frame asked for",
            ),
            Impl("rtb DHRobot", fk_rtb, "DHRobot.fkine(q) (Python, returns an SE3)"),
            Impl(
                "rtb ETS (C)",
                fk_rtb_ets,
                "robot.ets().eval(q) (C extension, returns the 4x4 array); batch: eval(Q)",
            ),
            Impl("modern_robotics", fk_mr, "mr.FKinSpace(M, Slist, q)"),
        ),
    ),
    Operation(
        "jacobian",
        "J = [J_v; J_omega] of the end effector, world axes, (6, n)",
        ("q",),
        (
            Impl("armkit", jacobian_armkit, "armkit.jacobian(robot, q); batch: (robot, Q)"),
            armkit_into(armkit.jacobian, "armkit.jacobian(robot, Q, out=J)"),
            Impl(
                "pinocchio",
                jacobian_pinocchio,
                "pin.computeFrameJacobian(model, data, q, ee, LOCAL_WORLD_ALIGNED)",
            ),
            Impl("rtb DHRobot", jacobian_rtb, "DHRobot.jacob0(q) (Python)"),
            Impl("rtb ETS (C)", jacobian_rtb_ets, "robot.ets().jacob0(q) (C extension)"),
            Impl(
                "modern_robotics",
                jacobian_mr,
                "mr.JacobianSpace(Slist, q): [omega; v] about the world origin, converted "
                "(untimed) to [v; omega] of the end effector for the check",
            ),
        ),
    ),
]
