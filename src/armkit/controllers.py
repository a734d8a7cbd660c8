"""Controllers for :func:`armkit.simulate`: objects with gains that choose the joint torques
from the state, usable as ``tau=``: :class:`PD`, :class:`PDGravity` (PD with gravity
compensation) and :class:`ComputedTorque`, each tracking a set point or a trajectory, with
optional saturation (``tau_max``). A simulation runs them in compiled code: each class
names its law (``kind``, a :class:`~armkit._simlayout.TorqueLaw`), whose torque step
is in ``armkit._kernels.integrate.source_torque``, and gives the gains that law reads
(:meth:`Controller.source_gains`). A new controller is a TorqueLaw value, its step there
and its class here."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._inputs import check_robot, joint_array
from ._simlayout import TorqueLaw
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

    kind = TorqueLaw.TABLE  # its compiled torque step (armkit._kernels.integrate.source_torque)
    law = ""

    def source_gains(self, n: int) -> Array:
        """The gains the compiled law reads (``Source.gains``): ``[Kp; Kd]`` ``(2, n)``."""
        from .simulation.sources import per_joint

        name = type(self).__name__
        return np.array([per_joint(self.kp, n, f"{name} kp"), per_joint(self.kd, n, f"{name} kd")])

    def torque(self, robot: Robot, t: float, q: ArrayLike, qd: ArrayLike) -> Array:
        """The torque the controller gives at (t, q, qd) for ``robot`` (``(n,)``), computed
        by the same compiled code a simulation runs."""
        from ._simlayout import columns
        from .simulation.sources import System

        check_robot(robot)
        n, c = robot.n, columns(robot.n)
        y = np.zeros((1, c.state))
        y[0, c.q : c.q + n] = joint_array(robot, q, "q")[0][0]
        y[0, c.qd : c.qd + n] = joint_array(robot, qd, "qd")[0][0]
        with System(robot, self) as system:
            return system.sample(np.array([float(t)]), y, np.zeros((1, n)))[1][0]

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

    kind = TorqueLaw.PD
    law = "Kp e + Kd ed"


class PDGravity(Controller):
    """PD with gravity compensation: ``tau = Kp e + Kd ed + g(q)`` (arguments as
    :class:`PD`; g from ``robot``, default the one simulated)."""

    kind = TorqueLaw.PD_GRAVITY
    law = "Kp e + Kd ed + g(q)"


class ComputedTorque(Controller):
    """Computed torque: ``tau = D(q) (qdd_d + Kd ed + Kp e) + C(q, qd) qd + g(q) +
    tau_f(qd)`` (Newton-Euler at ``qdd = qdd_d + Kd ed + Kp e`` on ``robot``'s model, with
    its friction): with a perfect model the error obeys ``e'' + Kd e' + Kp e = 0``
    (arguments as :class:`PD`)."""

    kind = TorqueLaw.COMPUTED_TORQUE
    law = "D(q)(qdd_d + Kd ed + Kp e) + C qd + g + tau_f"
