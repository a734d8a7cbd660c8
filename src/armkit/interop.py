"""Hand an armkit model to other libraries (optional dependencies, imported on use).

- :func:`to_pinocchio`: a ``pinocchio.Model`` of the same chain, with a frame per DH frame
  {i} and an ``"ee"`` frame at the tool, the link inertias, the armature and gravity.

armkit's general chain maps one to one onto Pinocchio's: pinocchio joint i is the moved
joint frame ``frame{i-1} @ pre_i @ M(q_i)``, placed in its parent at ``post_{i-1} @ pre_i``;
link i's inertia sits at ``post_i`` in it (frame {i} = joint frame @ post_i).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .model import Robot

__all__ = ["PinocchioModel", "to_pinocchio"]


@dataclass(frozen=True)
class PinocchioModel:
    """A Pinocchio model of an armkit robot.

    Attributes:
        model, data: ``pinocchio.Model`` and a ``pinocchio.Data`` for it.
        ee: frame id of the end effector (frame {n} @ tool).
        frames: frame ids of the DH frames {0} ... {n}.
    """

    model: Any
    data: Any
    ee: int
    frames: tuple[int, ...]


def to_pinocchio(robot: Robot) -> PinocchioModel:
    """The same robot as a Pinocchio model (needs the ``pin`` package).

    Links without inertial parameters get zero inertia; ``armature`` goes to
    ``model.armature``. Friction is not part of Pinocchio's algorithms and is left out.
    """
    if not isinstance(robot, Robot):
        from .errors import InputError

        raise InputError(f"to_pinocchio needs an armkit.Robot; got {type(robot).__name__}")
    try:
        import pinocchio as pin
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("to_pinocchio needs Pinocchio: pip install pin (or armkit[dev])") from e
    pre, post = robot.joint_placements
    model = pin.Model()
    model.name = robot.name
    frames = [
        model.addFrame(
            pin.Frame("frame0", 0, 0, pin.SE3(np.array(robot.base)), pin.FrameType.OP_FRAME)
        )
    ]
    parent, placement = 0, np.array(robot.base)
    for i, link in enumerate(robot.links):
        jmodel = pin.JointModelRZ() if link.is_revolute else pin.JointModelPZ()
        jid = model.addJoint(parent, jmodel, pin.SE3(placement @ pre[i]), f"joint{i + 1}")
        if link.has_inertia:
            inertia = pin.Inertia(float(link.mass), np.array(link.com), np.array(link.inertia))
        else:
            inertia = pin.Inertia.Zero()
        model.appendBodyToJoint(jid, inertia, pin.SE3(np.array(post[i])))
        frames.append(
            model.addFrame(
                pin.Frame(
                    f"frame{i + 1}", jid, 0, pin.SE3(np.array(post[i])), pin.FrameType.OP_FRAME
                )
            )
        )
        parent, placement = jid, np.array(post[i])
    ee = model.addFrame(
        pin.Frame("ee", parent, 0, pin.SE3(placement @ robot.tool), pin.FrameType.OP_FRAME)
    )
    model.armature = np.array([lk.armature for lk in robot.links])
    model.gravity = pin.Motion(np.array(robot.gravity), np.zeros(3))
    lim = robot.qlim
    model.lowerPositionLimit = np.where(np.isfinite(lim[:, 0]), lim[:, 0], -1e10)
    model.upperPositionLimit = np.where(np.isfinite(lim[:, 1]), lim[:, 1], 1e10)
    return PinocchioModel(model=model, data=model.createData(), ee=ee, frames=tuple(frames))
