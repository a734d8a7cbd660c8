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
from .errors import InputError, brief
from .model import Robot

__all__ = ["LQR", "PD", "ComputedTorque", "Controller", "PDGravity", "ResolvedAcceleration"]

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


# ------------------------------------------------- controllers designed on the derivatives
class LQR:
    """The linear-quadratic regulator of a linear model (:func:`armkit.linearize`):
    ``tau = tau0 - K (x - x0)``, ``x = [q; qd]``, with ``K = model.lqr(Q, R)``, the gain
    that minimises ``integral dx^T Q dx + du^T R du`` for the linear arm.

    Args:
        model: the :class:`armkit.LinearModel` it is designed on (``x0``, ``tau0``, A, B).
        Q: ``(2n, 2n)`` (or its diagonal): the weight of the state's error.
        R: ``(n, n)`` (or its diagonal): the weight of the torque.
        tau_max: saturate each torque at ``+-tau_max`` (a number or ``(n,)``), or None.

    It is a Python torque ``tau(t, q, qd)`` for :func:`armkit.simulate` (called at every
    stage): the compiled laws take one gain per joint, an LQR gain couples every joint to
    every state. ``K``, ``closed_loop_eigenvalues`` (of ``A - B K``) say what it does to the
    linear arm.
    """

    def __init__(self, model: Any, Q: ArrayLike, R: ArrayLike, *, tau_max: Any = None) -> None:
        from .linear import LinearModel

        if not isinstance(model, LinearModel):
            raise InputError(f"LQR needs an armkit.LinearModel (armkit.linearize); got "
                             f"{brief(model)}")  # fmt: skip
        self.model = model
        self.K = model.lqr(Q, R)
        n = model.n
        self._x0, self._tau0 = model.x0, model.tau0.copy()
        self._limit = None if tau_max is None else _limits(tau_max, n)

    @property
    def closed_loop_eigenvalues(self) -> NDArray[np.complex128]:
        """The eigenvalues of ``A - B K``: every real part negative for a gain that
        stabilises the linear arm."""
        return self.model.closed_loop_eigenvalues(self.K)

    def __call__(self, t: float, q: Array, qd: Array) -> Array:
        dx = np.concatenate([q, qd]) - self._x0
        tau = self._tau0 - self.K @ dx
        return tau if self._limit is None else np.clip(tau, -self._limit, self._limit)

    def __str__(self) -> str:
        return "LQR: tau = tau0 - K (x - x0)"


class ResolvedAcceleration:
    """Resolved-acceleration control of the end effector's pose (operational-space
    tracking with the model's inverse dynamics):

        a = xdd_d + Kd (xd_d - J qd) + Kp e,    e = [p_d - p; log(R_d R^T)]
        qdd = J^+ (a - dJ/dt qd) - kn (I - J^+ J) qd
        tau = D qdd + C qd + g + tau_f     (inverse dynamics on ``robot``)

    so that with a perfect model the pose error obeys ``e'' + Kd e' + Kp e = 0``.

    Args:
        robot: the model the controller believes in.
        path: ``path(t) -> (T_d, xd_d, xdd_d)``: the end-effector pose ``(4, 4)``, its twist
            ``[v; omega]`` and its rate ``(6,)`` each, world axes.
        kp, kd: gains (1/s^2, 1/s), a number or one per task row ``(6,)``.
        rows: the task rows tracked (``"position"`` for the position alone; default all six).
        kn: damping of the null-space motion (a redundant arm, or a task of fewer rows).
        damping: of the pseudo-inverse ``J^T (J J^T + damping^2 I)^-1`` near singularities.

    A Python torque ``tau(t, q, qd)`` for :func:`armkit.simulate` (it calls
    :func:`armkit.jacobian`, :func:`armkit.bias_acceleration` and
    :func:`armkit.inverse_dynamics` at every stage); :meth:`error` is the pose error.
    """

    def __init__(self, robot: Robot, path: Any, kp: Any = 100.0, kd: Any = 20.0, *,
                 rows: Any = None, kn: float = 1.0,
                 damping: float = 1e-6) -> None:  # fmt: skip
        from ._inputs import number, task_rows

        check_robot(robot)
        if not callable(path):
            raise InputError(f"ResolvedAcceleration: path must be a callable path(t) -> "
                             f"(T_d, xd_d, xdd_d); got {brief(path)}")  # fmt: skip
        self.robot, self.path = robot, path
        self.rows = list(task_rows(rows))
        m = len(self.rows)
        self.kp = _gains(kp, m, "kp")
        self.kd = _gains(kd, m, "kd")
        self.kn = number(kn, "kn", minimum=0.0)
        self.damping = number(damping, "damping", minimum=0.0)

    def _desired(self, t: float) -> tuple[Array, Array, Array]:
        out = self.path(t)
        if not (isinstance(out, tuple) and len(out) == 3):
            raise InputError("ResolvedAcceleration: path(t) must return (T_d, xd_d, xdd_d)")
        T_d = np.asarray(out[0], dtype=float)
        xd, xdd = (np.asarray(x, dtype=float) for x in out[1:])
        if T_d.shape != (4, 4) or xd.shape != (6,) or xdd.shape != (6,):
            raise InputError(f"ResolvedAcceleration: path(t) must return shapes (4, 4), (6,), "
                             f"(6,); got {T_d.shape}, {xd.shape}, {xdd.shape}")  # fmt: skip
        return T_d, xd, xdd

    def error(self, t: float, q: ArrayLike) -> Array:
        """The pose error ``e = [p_d - p; log(R_d R^T)]`` ``(6,)`` at time t."""
        from .ik import pose_error
        from .kinematics import fk

        return pose_error(self._desired(t)[0], fk(self.robot, np.asarray(q, dtype=float)))

    def __call__(self, t: float, q: Array, qd: Array) -> Array:
        from .derivatives import bias_acceleration
        from .dynamics import inverse_dynamics
        from .ik import pose_error
        from .kinematics import fk, jacobian

        r = self.rows
        T_d, xd_d, xdd_d = self._desired(t)
        J = jacobian(self.robot, q)[r]
        e = pose_error(T_d, fk(self.robot, q))[r]
        a = xdd_d[r] + self.kd * (xd_d[r] - J @ qd) + self.kp * e
        a = a - bias_acceleration(self.robot, q, qd)[r]
        JJt = J @ J.T + self.damping**2 * np.eye(len(r))
        J_pinv = J.T @ np.linalg.solve(JJt, np.eye(len(r)))
        qdd = J_pinv @ a - self.kn * (qd - J_pinv @ (J @ qd))
        return inverse_dynamics(self.robot, q, qd, qdd)

    def __str__(self) -> str:
        return "ResolvedAcceleration: tau = ID(q, qd, J^+ (xdd_d + Kd ed + Kp e - dJ/dt qd))"


def _gains(x: Any, m: int, name: str) -> Array:
    from .simulation.sources import per_joint

    return per_joint(x, m, f"ResolvedAcceleration {name}")


def _limits(x: Any, n: int) -> Array:
    from .simulation.sources import per_joint

    arr = per_joint(x, n, "LQR tau_max")
    if (arr <= 0).any():
        raise InputError(f"tau_max must be > 0; got {arr.tolist()}")
    return arr
