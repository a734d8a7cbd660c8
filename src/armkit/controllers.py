"""Controllers for :func:`armkit.simulate`: objects with gains that choose the joint torques
from the state, usable as ``tau=``: :class:`PD`, :class:`PDGravity` (PD with gravity
compensation) and :class:`ComputedTorque`, each tracking a set point or a trajectory, with
optional saturation (``tau_max``). A simulation runs them in compiled code
(armkit._kernels.integrate)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._inputs import check_robot, joint_array
from .model import Robot

__all__ = ["PD", "ComputedTorque", "Controller", "PDGravity"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Controller:
    kp: Any
    kd: Any
    target: Any
    tau_max: Any = None
    robot: Robot | None = None

    kind = 0  # the compiled source's kind (armkit._kernels.integrate)
    law = ""

    def torque(self, robot: Robot, t: float, q: ArrayLike, qd: ArrayLike) -> Array:
        """The torque the controller gives at (t, q, qd) for ``robot`` (``(n,)``), computed
        by the same compiled code a simulation runs."""
        from ._simrun import Simulation

        check_robot(robot)
        sim = Simulation.build(robot, np.zeros(robot.n), None, 1.0, self, "rk4", 1.0)
        Q = joint_array(robot, q, "q")[0][:1]
        QD = joint_array(robot, qd, "qd")[0][:1]
        y = np.concatenate([Q[0], QD[0], [0.0, 0.0]])
        return sim.sample(np.array([float(t)]), y[None], np.zeros((1, robot.n)))[1][0]

    def __str__(self) -> str:
        return f"{type(self).__name__}: tau = {self.law}"


class PD(Controller):
    """A PD controller ``tau = Kp e + Kd ed``, ``e = q_d - q``, ``ed = qd_d - qd``.

    Args:
        kp, kd: gains, a number or one per joint ``(n,)`` (N m/rad, N m s/rad).
        target: the set point ``q_d (n,)``, or a trajectory: samples ``(t_i, q_i)``
            (``(m,)``, ``(m, n)``; a cubic spline through them, held at rest outside), or
            a callable ``target(t) -> q_d`` or ``(q_d, qd_d, qdd_d)`` (run in Python).
        tau_max: saturate each torque at ``+-tau_max`` (a number, ``(n,)``, or
            ``"robot"``: the links' own ``tau_max``).
        robot: the model the controller believes in (PDGravity, ComputedTorque; default
            the robot simulated).
    """

    kind = 1
    law = "Kp e + Kd ed"


class PDGravity(Controller):
    """PD with gravity compensation: ``tau = Kp e + Kd ed + g(q)`` (arguments as
    :class:`PD`; g from ``robot``, default the one simulated)."""

    kind = 2
    law = "Kp e + Kd ed + g(q)"


class ComputedTorque(Controller):
    """Computed torque: ``tau = D(q) (qdd_d + Kd ed + Kp e) + C(q, qd) qd + g(q) +
    tau_f(qd)`` (Newton-Euler at ``qdd = qdd_d + Kd ed + Kp e`` on ``robot``'s model, with
    its friction): with a perfect model the error obeys ``e'' + Kd e' + Kp e = 0``
    (arguments as :class:`PD`)."""

    kind = 3
    law = "D(q)(qdd_d + Kd ed + Kp e) + C qd + g + tau_f"
