"""The linear model a controller is designed on: ``xdot = A x + B u`` about a state of the arm.

With the state ``x = [q; qd]`` and the input ``u = tau``, the equations of motion are
``xdot = f(x, u) = [qd; FD(q, qd, tau)]``. About ``(x0, u0)``, with ``dx = x - x0`` and
``du = u - u0``,

    d(dx)/dt = A dx + B du + f(x0, u0),
    A = [[0, I], [dqdd/dq, dqdd/dqd]],   B = [[0], [D(q0)^-1]]

(:func:`armkit.forward_dynamics_derivatives`: exact, not finite differences). ``u0``
defaults to the torque that holds the state (``inverse_dynamics(q0, qd0, 0)``), so at rest
``f(x0, u0) = 0`` and the state is an equilibrium.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._dispatch import call, fast, kernels
from ._inputs import as_float_array, check_robot, flag, joint_array
from .derivatives import forward_dynamics_derivatives
from .dynamics import forward_dynamics, model_for_call, singular_error
from .errors import InputError, brief
from .model import Robot

__all__ = ["LinearModel", "linearize"]

Array = NDArray[np.float64]

_LINEAR = fast["linear_model"]


@dataclass(frozen=True, eq=False)
class LinearModel:
    """``d(dx)/dt = A dx + B du + xdot0`` about ``x0 = [q0; qd0]``, ``u0 = tau0``
    (:func:`linearize`).

    Attributes:
        A: ``(2n, 2n)``, ``[[0, I], [dqdd/dq, dqdd/dqd]]``.
        B: ``(2n, n)``, ``[[0], [D(q0)^-1]]``.
        q0, qd0, tau0: the state and the torque it was taken about, ``(n,)`` each.
        robot: the arm.
    """

    A: Array
    B: Array
    q0: Array
    qd0: Array
    tau0: Array
    robot: Robot
    friction: bool = True
    armature: bool = True

    @property
    def n(self) -> int:
        return int(self.q0.shape[0])

    @property
    def x0(self) -> Array:
        """``[q0; qd0]``, ``(2n,)``."""
        return np.concatenate([self.q0, self.qd0])

    @cached_property
    def qdd0(self) -> Array:
        """The accelerations at the state under ``tau0``: ``FD(q0, qd0, tau0)``."""
        return forward_dynamics(self.robot, self.q0, self.qd0, self.tau0,
                                friction=self.friction, armature=self.armature)  # fmt: skip

    @property
    def xdot0(self) -> Array:
        """``f(x0, u0) = [qd0; qdd0]``: zero at an equilibrium."""
        return np.concatenate([self.qd0, self.qdd0])

    @property
    def is_equilibrium(self) -> bool:
        """At rest (``qd0 = 0``) and held there by ``tau0`` (``|qdd0|`` within 1e-9 of the
        accelerations ``D^-1 tau0`` that ``tau0`` alone would give, or of 1)."""
        if np.any(self.qd0 != 0.0):
            return False
        scale = max(1.0, float(np.abs(self.B[self.n :] @ self.tau0).max()))
        return bool(np.abs(self.qdd0).max() <= 1e-9 * scale)

    @cached_property
    def eigenvalues(self) -> NDArray[np.complex128]:
        """The eigenvalues of A (its poles, unforced), sorted by real part, largest first:
        one with a positive real part is a mode that grows."""
        lam = np.linalg.eigvals(self.A)
        return lam[np.argsort(-lam.real, kind="stable")]

    @property
    def stable(self) -> bool:
        """Every eigenvalue of A has a negative real part."""
        return bool(np.all(self.eigenvalues.real < 0))

    @cached_property
    def controllability_rank(self) -> int:
        """The rank of the controllability matrix ``[B, AB, ..., A^(2n-1) B]`` (each block
        scaled to norm 1, which leaves its rank as it is and keeps its numbers in range)."""
        blocks, K = [], self.B
        for _ in range(2 * self.n):
            norm = np.abs(K).max()
            K = K / norm if norm > 0 else K
            blocks.append(K)
            K = self.A @ K
        return int(np.linalg.matrix_rank(np.hstack(blocks)))

    @property
    def controllable(self) -> bool:
        """The controllability matrix has full rank 2n: some torque history takes the
        (linear) arm from any state to any other."""
        return self.controllability_rank == 2 * self.n

    def lqr(self, Q: ArrayLike, R: ArrayLike) -> Array:
        """The LQR gain ``K (n, 2n)``: ``du = -K dx`` minimises ``integral dx^T Q dx + du^T R
        du``, from the continuous algebraic Riccati equation ``A^T P + P A - P B R^-1 B^T P
        + Q = 0`` (``scipy.linalg.solve_continuous_are``), ``K = R^-1 B^T P``.

        Args:
            Q: ``(2n, 2n)`` symmetric positive semi-definite (or its diagonal, ``(2n,)``).
            R: ``(n, n)`` symmetric positive definite (or its diagonal, ``(n,)``).

        Raises:
            InputError: Q or R not of that shape or kind, or ``(A, B)`` not controllable.
        """
        n = self.n
        Qm = _weights(Q, 2 * n, "Q", definite=False)
        Rm = _weights(R, n, "R", definite=True)
        if not self.controllable:
            raise InputError(
                f"lqr: the pair (A, B) is not controllable (its controllability matrix has "
                f"rank {self.controllability_rank} of {2 * n}): some motion of the arm about "
                "this state cannot be reached by any torque, so no gain places every pole"
            )
        from scipy.linalg import solve_continuous_are

        try:
            P = solve_continuous_are(self.A, self.B, Qm, Rm)
        except (np.linalg.LinAlgError, ValueError) as e:
            raise InputError(
                f"lqr: the Riccati equation has no stabilising solution for this Q ({e}); a "
                "mode of A on the imaginary axis that Q does not weigh cannot be made stable"
            ) from None
        K = np.linalg.solve(Rm, self.B.T @ P)
        if not np.all(np.isfinite(K)):
            raise InputError("lqr: the gain is beyond float64's range; scale Q and R")
        return K

    def closed_loop_eigenvalues(self, K: ArrayLike) -> NDArray[np.complex128]:
        """The eigenvalues of ``A - B K`` (``K (n, 2n)``), largest real part first."""
        Km = as_float_array(K, "K")
        if Km.shape != (self.n, 2 * self.n):
            raise InputError(f"K must have shape ({self.n}, {2 * self.n}); got {Km.shape}")
        lam = np.linalg.eigvals(self.A - self.B @ Km)
        return lam[np.argsort(-lam.real, kind="stable")]

    def __repr__(self) -> str:
        kind = "an equilibrium" if self.is_equilibrium else "not an equilibrium"
        return (f"LinearModel({brief(self.robot.name, 30)}, n={self.n}, {kind}, "
                f"max Re(eig) = {self.eigenvalues.real.max():.4g})")  # fmt: skip


def _weights(W: Any, size: int, name: str, *, definite: bool) -> Array:
    """A weight matrix ``(size, size)``: given whole, or its diagonal; symmetric, positive
    semi-definite (``definite=False``) or positive definite."""
    M = as_float_array(W, name)
    if M.shape == (size,):
        M = np.diag(M)
    if M.shape != (size, size):
        raise InputError(f"{name} must have shape ({size}, {size}) (or its diagonal ({size},)); "
                         f"got shape {M.shape}")  # fmt: skip
    if not np.all(np.isfinite(M)):
        raise InputError(f"{name} must be finite")
    scale = max(float(np.abs(M).max()), 1e-300)
    if np.abs(M - M.T).max() > 1e-12 * scale:
        raise InputError(f"{name} must be symmetric; |{name} - {name}^T| is up to "
                         f"{np.abs(M - M.T).max():.3g}")  # fmt: skip
    lowest = float(np.linalg.eigvalsh(M)[0])
    if definite and not lowest > 1e-12 * scale:
        raise InputError(f"{name} must be positive definite (every torque costs); its smallest "
                         f"eigenvalue is {lowest:.3g}")  # fmt: skip
    if not definite and lowest < -1e-12 * scale:
        raise InputError(f"{name} must be positive semi-definite; its smallest eigenvalue is "
                         f"{lowest:.3g}")  # fmt: skip
    return M


def _split(R: Array) -> tuple[Array, Array]:
    """``(A, B)`` from ``[A | B]`` ``(2n, 3n)`` (or more rows below it)."""
    n = R.shape[1] // 3
    return R[: 2 * n, : 2 * n], R[: 2 * n, 2 * n :]


def _assemble(dq: Array, dqd: Array, Dinv: Array) -> tuple[Array, Array]:
    n = dq.shape[0]
    R = np.zeros((2 * n, 3 * n))
    R.flat[n : 3 * n * n : 3 * n + 1] = 1.0  # the identity block A[:n, n:]
    R[n:, :n], R[n:, n : 2 * n], R[n:, 2 * n :] = dq, dqd, Dinv
    return _split(R)


def linearize(
    robot: Robot,
    q0: ArrayLike,
    qd0: ArrayLike | None = None,
    tau0: ArrayLike | None = None,
    *,
    friction: bool = True,
    armature: bool = True,
) -> LinearModel:
    """The linear model ``d(dx)/dt = A dx + B du + xdot0`` of the arm about the state
    ``x0 = [q0; qd0]`` under the torque ``tau0`` (see the module docstring).

    Args:
        robot: the manipulator (every link with inertial parameters).
        q0: ``(n,)``, the configuration.
        qd0: ``(n,)``, the joint velocities (default zero: at rest).
        tau0: ``(n,)``, the torque (default: the one that holds the state,
            ``inverse_dynamics(q0, qd0, 0)``, so that a state at rest is an equilibrium;
            A and B are then taken at ``qdd = 0`` exactly).
        friction, armature: as :func:`armkit.forward_dynamics` (Coulomb friction's
            derivative is taken as zero).

    Returns:
        a :class:`LinearModel` (``A``, ``B``, ``is_equilibrium``, ``eigenvalues``,
        ``controllable``, ``lqr(Q, R)``).

    Raises:
        SingularityError: ``D(q0)`` is not positive definite.
    """
    if tau0 is None and friction is armature is True and type(robot) is Robot:
        if type(q0) is np.ndarray and q0.ndim == 1:
            zero = np.zeros(q0.shape[0])
            qd = zero if qd0 is None else qd0
            R = _LINEAR(robot.packed, q0, qd)
            if R is not None:  # (2, n + 1, 3, n): [A | B], then tau0 (linear_model)
                n = q0.shape[0]
                R = R.reshape(2 * n + 2, 3 * n)
                A, B = _split(R)
                return LinearModel(A, B, q0.copy(), zero if qd0 is None else qd.copy(),
                                   R[2 * n, :n], robot)  # fmt: skip
    check_robot(robot)
    friction = flag(friction, "linearize: friction")
    armature = flag(armature, "linearize: armature")
    opts = {"friction": friction, "armature": armature}
    q, _ = _one(robot, q0, "q0")
    qd = np.zeros(robot.n) if qd0 is None else _one(robot, qd0, "qd0")[0]
    if tau0 is not None:
        tau = _one(robot, tau0, "tau0")[0]
        dq, dqd, Dinv = forward_dynamics_derivatives(robot, q, qd, tau, **opts)
        A, B = _assemble(dq, dqd, Dinv)
        return LinearModel(A, B, q, qd, tau, robot, friction, armature)
    model = model_for_call(robot, "linearize", None, friction, armature)
    n = robot.n
    R = np.empty((1, 2 * n + 2, 3 * n))
    status, _ = call("linear_model", kernels().derivatives.linear_model, 1, model, q[None],
                     qd[None], np.zeros((1, 6)), R, names=("q0", "qd0"))  # fmt: skip
    if status:
        singular_error(robot, model, q[None], 0, ())
    A, B = _split(R[0])
    return LinearModel(A, B, q, qd, R[0, 2 * n, :n], robot, friction, armature)


def _one(robot: Robot, x: Any, name: str) -> tuple[Array, tuple[int, ...]]:
    """One state's joint array ``(n,)`` (a linear model is about one state)."""
    flat, batch = joint_array(robot, x, name)
    if batch != ():
        raise InputError(f"{name} must have shape ({robot.n},): a linear model is about one "
                         f"state; got shape {(*batch, robot.n)}")  # fmt: skip
    return flat[0].copy(), batch
