"""Estimating the base parameters from measured data, and a physically consistent full set.

With k samples the equations ``tau = Y_b(q, qd, qdd) beta`` stack into ``k n`` equations
``W beta = t`` (``W``: the base regressor of every sample, rows joint by joint):

- ``"ols"``: least squares, by QR (``W = QR``, ``beta = R^-1 Q^T t``), accumulated over
  blocks of samples so that memory stays bounded (a block's rows and the R so far are
  factored again: the R of the whole, exactly). The residual variance ``s^2 = |t - W
  beta|^2 / (k n - r)`` gives the covariance ``s^2 (R^T R)^-1`` and the standard deviations.
- ``"wls"``: each joint's rows weighted by ``1 / s_j``, ``s_j`` its residual RMS after OLS
  (Gautier's weighted least squares: joints measured with different noise count alike);
  the covariance is ``(R_w^T R_w)^-1``.
- ``physical=True``: a full parameter set ``pi`` whose every link is a real body: mass > 0,
  inertia about the centre of mass positive definite and within the triangle inequality,
  friction and armature >= 0. Each link's pseudo-inertia ``J = [[1/2 tr(I) 1 - I, h], [h^T,
  m]]`` (positive definite exactly for such bodies) is parametrised as ``J = U U^T``, U
  upper triangular with positive diagonal ``exp(d)`` (log-Cholesky, Rucker and Wensing
  2022), and ``scipy.optimize.least_squares`` minimises ``|R (B pi - beta)|`` (the same
  as ``|W B pi - t|`` up to a constant) plus a small pull ``1e-4`` towards the robot's own
  parameters (or the OLS set) in the directions the data do not see.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._inputs import check_robot, flag
from ..errors import InputError, ModelError, brief
from ..model import Robot
from .base import BaseParameters, base_parameters, one_blas_thread
from .data import Measured, measured
from .parameters import Parameters, inertial_parameters, parameter_names, per_link, tensor
from .regressor import regressor

__all__ = ["Identification", "identify"]

Array = NDArray[np.float64]
BLOCK = 8192  # samples per block of the stacked regressor
PULL = 1e-4  # the physical fit's pull towards the prior, relative to the data's scale
MAX_STEPS = 500  # the physical fit's evaluations at most (least_squares' max_nfev)


@dataclass(frozen=True, eq=False)
class Identification:
    """What :func:`identify` found.

    Attributes:
        base: the base parameters (:class:`BaseParameters`): names, how each combines pi.
        beta: their estimates ``(r,)``; ``std``: standard deviations ``(r,)``;
            ``relative_std``: ``std / |beta|`` (inf where beta is 0).
        condition: the condition number of the stacked base regressor (weighted, for WLS).
        residual_rms: ``(n,)`` the RMS of measured minus predicted torque, joint by joint.
        parameters: the full set (:class:`Parameters`): physically consistent with
            ``physical=True``; otherwise the least change to the robot's own parameters
            (or zeros) that has the estimated beta.
        method: ``"ols"`` or ``"wls"``; ``samples``: the samples used; ``cutoff``: the
            low-pass cut-off (Hz) that derived qd and qdd, None when they were given;
        physical_rms: ``(n,)`` with ``physical=True``, the RMS of the physical set's torques
            minus the least-squares ones over the data (what consistency cost).
    """

    base: BaseParameters
    beta: Array
    std: Array
    condition: float
    residual_rms: Array
    parameters: Parameters
    method: str
    samples: int
    cutoff: float | None
    physical: bool
    physical_rms: Array | None = None
    data: Measured | None = field(default=None, repr=False)

    @property
    def relative_std(self) -> Array:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.beta != 0, self.std / np.abs(self.beta), np.inf)

    @property
    def robot(self) -> Robot:
        """The identified robot: the prior's geometry with the full parameter set (every
        armkit function takes it)."""
        try:
            return self.parameters.to_robot()
        except ModelError as e:
            raise ModelError(
                f"identify: the least-squares parameters are no real body's ({e}); "
                "identify(..., physical=True) fits a set that is"
            ) from None

    def predict(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """The torques the identified parameters give, ``(..., n)``: ``Y(q, qd, qdd) pi``."""
        p = self.parameters
        Y = regressor(p.robot, q, qd, qdd, friction=p.friction, armature=p.armature)
        return Y @ p.values

    def table(self) -> str:
        """The base parameters with their standard deviations, and the residuals."""
        width = max(len(x) for x in self.base.names)
        lines = [f"{'parameter':<{width}}  {'estimate':>12}  {'std':>10}  {'std %':>7}"]
        for nm, b, s, rel in zip(self.base.names, self.beta, self.std, self.relative_std,
                                 strict=True):  # fmt: skip
            shown = f"{100 * rel:7.2f}" if np.isfinite(rel) else "      -"
            lines.append(f"{nm:<{width}}  {b:12.6g}  {s:10.3g}  {shown}")
        lines.append("")
        lines.append(f"{self.method.upper()} on {self.samples} samples; condition number "
                     f"{self.condition:.3g}")  # fmt: skip
        if self.cutoff is not None:
            lines.append(f"qd and qdd derived from q: zero-phase low-pass at {self.cutoff:.4g} Hz")
        rms = ", ".join(f"{x:.3g}" for x in self.residual_rms)
        lines.append(f"residual RMS per joint: {rms}")
        if self.physical_rms is not None:
            lines.append("physically consistent set: torques within RMS "
                         + ", ".join(f"{x:.3g}" for x in self.physical_rms)
                         + " of the least-squares ones")  # fmt: skip
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()


def identify(
    robot: Robot,
    data: Any,
    *,
    method: str = "ols",
    friction: bool = True,
    armature: bool = False,
    physical: bool = True,
    cutoff: float | None = None,
) -> Identification:
    """Identify ``robot``'s base parameters (and a full set) from measured joint data.

    Args:
        robot: the arm's model: its geometry is taken as known; its inertial parameters,
            when it has them, are the prior the full set is pulled towards where the data
            say nothing.
        data: a mapping of arrays ``t (k,)``, ``q (k, n)``, ``tau (k, n)`` and optionally
            ``qd``, ``qdd``; an :class:`armkit.Trajectory`; or a CSV file's path (header
            ``t, q1..qn, tau1..taun``, optional ``qd*``, ``qdd*``): see
            :mod:`armkit.identification.data`.
        method: ``"ols"`` or ``"wls"`` (see :mod:`armkit.identification.estimate`).
        friction, armature: identify each joint's viscous and Coulomb friction / armature.
        physical: also fit a physically consistent full set (log-Cholesky, least_squares).
        cutoff: the low-pass cut-off (Hz) for deriving qd and qdd from q.

    Raises:
        InputError: bad data (the message names the row or column), too few samples for
            the base parameters, or data that do not excite them all (rank deficient).
    """
    with one_blas_thread():
        return _identify(robot, data, method, friction, armature, physical, cutoff)


def _identify(robot: Robot, data: Any, method: Any, friction: Any, armature: Any,
              physical: Any, cutoff: Any) -> Identification:  # fmt: skip
    check_robot(robot)
    if method not in ("ols", "wls"):
        raise InputError(f"identify: method must be 'ols' or 'wls'; got {brief(method)}")
    friction, armature = flag(friction, "friction"), flag(armature, "armature")
    physical = flag(physical, "physical")
    m = measured(robot, data, cutoff=cutoff)
    base = base_parameters(robot, friction=friction, armature=armature)
    k, n, r = m.t.size, robot.n, base.count
    if k * n <= r:
        raise InputError(
            f"identify: {k} samples of {n} joints give {k * n} equations for {r} base "
            f"parameters; give at least {r // n + 1} samples (many more, for noise)"
        )
    weights = np.ones(n)
    beta, R, sq = solve(robot, m, base, weights)
    rms = residual_rms(robot, m, base, beta)
    if method == "wls":
        weights = 1.0 / np.maximum(rms, 1e-12 * max(float(rms.max()), 1e-300))
        beta, R, sq = solve(robot, m, base, weights)
        rms = residual_rms(robot, m, base, beta)
    singular = np.linalg.svd(R, compute_uv=False)
    condition = float(singular[0] / singular[-1]) if singular[-1] > 0 else math.inf
    if not condition < 1e12:
        raise InputError(
            f"identify: the data do not excite every base parameter (condition number "
            f"{condition:.3g} of the stacked regressor): move every joint, at several "
            "speeds and accelerations (armkit.excitation_trajectory designs such a motion)"
        )
    dof = k * n - r
    Rinv = np.linalg.inv(R)
    variance = sq / dof  # (weighted: about 1, each joint's rows scaled to unit variance)
    std = np.sqrt(variance * np.einsum("ij,ij->i", Rinv, Rinv))
    prior = _prior(robot, friction, armature, base, beta)
    full = prior
    physical_rms = None
    if physical:
        full = physical_fit(robot, base, beta, R, prior, friction, armature)
        physical_rms = difference_rms(robot, m, base, beta, full.values, friction, armature)
    return Identification(base, beta, std, condition, rms, full, method, k, m.cutoff, physical,
                          physical_rms, m)  # fmt: skip


def blocks(k: int) -> range:
    return range(0, k, BLOCK)


def base_rows(robot: Robot, m: Measured, base: BaseParameters, lo: int) -> Array:
    """The base regressor of samples lo..lo + BLOCK, ``(samples, n, r)``."""
    hi = min(lo + BLOCK, m.t.size)
    Y = regressor(robot, m.q[lo:hi], m.qd[lo:hi], m.qdd[lo:hi], friction=base.friction,
                  armature=base.armature)  # fmt: skip
    return base.regressor(Y)


def solve(
    robot: Robot, m: Measured, base: BaseParameters, weights: Array
) -> tuple[Array, Array, float]:
    """``(beta, R, |residual|^2)`` of the (weighted) least squares, by a QR accumulated
    block by block: ``[R, Q^T t]`` of the rows so far and a block's ``[W, t]`` factor to
    the ``[R, Q^T t]`` of both."""
    import scipy.linalg

    r = base.count
    Rt = np.zeros((0, r + 1))
    for lo in blocks(m.t.size):
        Wb = base_rows(robot, m, base, lo) * weights[None, :, None]
        tb = m.tau[lo : lo + BLOCK] * weights
        rows = np.hstack([Wb.reshape(-1, r), tb.reshape(-1, 1)])
        Rt = scipy.linalg.qr(np.vstack([Rt, rows]), mode="r")[0][: r + 1]
    R, Qt = Rt[:r, :r], Rt[:r, r]
    if Rt.shape[0] < r + 1 or np.any(np.diag(R) == 0):
        raise InputError("identify: the data do not excite every base parameter (the stacked "
                         "regressor is rank deficient); armkit.excitation_trajectory designs "
                         "a motion that does")  # fmt: skip
    beta = scipy.linalg.solve_triangular(R, Qt)
    # the sign of a row of R is arbitrary: make the diagonal positive
    R = R * np.sign(np.diag(R))[:, None]
    return beta, R, float(Rt[r, r] ** 2)


def residual_rms(robot: Robot, m: Measured, base: BaseParameters, beta: Array) -> Array:
    """``(n,)``: the RMS of ``tau - Y_b beta`` for each joint over the samples."""
    total = np.zeros(robot.n)
    for lo in blocks(m.t.size):
        e = m.tau[lo : lo + BLOCK] - base_rows(robot, m, base, lo) @ beta
        total += (e * e).sum(axis=0)
    return np.sqrt(total / m.t.size)


def difference_rms(robot: Robot, m: Measured, base: BaseParameters, beta: Array, pi: Array,
                   friction: bool, armature: bool) -> Array:  # fmt: skip
    """``(n,)``: the RMS over the data of the torques of ``pi`` minus those of ``beta``."""
    return np.sqrt(np.mean(np.square(_torque_gap(robot, m, base, beta, pi)), axis=0))


def _torque_gap(robot: Robot, m: Measured, base: BaseParameters, beta: Array, pi: Array) -> Array:
    d = base.values(pi) - beta  # Y pi - Y_b beta = Y_b (B pi - beta)
    out = np.empty_like(m.tau)
    for lo in blocks(m.t.size):
        out[lo : lo + BLOCK] = base_rows(robot, m, base, lo) @ d
    return out


def _prior(robot: Robot, friction: bool, armature: bool, base: BaseParameters,
           beta: Array) -> Parameters:  # fmt: skip
    """The least change to the robot's own parameters (zeros when it has none) that has the
    base parameters beta: ``pi0 + B^+ (beta - B pi0)``."""
    if robot.has_inertia:
        pi0 = inertial_parameters(robot, friction=friction, armature=armature).values
    else:
        pi0 = np.zeros(robot.n * per_link(friction, armature))
    pi = pi0 + np.linalg.lstsq(base.matrix, beta - base.matrix @ pi0, rcond=None)[0]
    massless = robot if robot.has_inertia else robot.with_massless_links()
    return Parameters(pi, parameter_names(robot.n, friction, armature), massless, friction,
                      armature)  # fmt: skip


# ------------------------------------------------------------ physically consistent set
def pseudo_inertia(block: Array) -> Array:
    """``J = [[1/2 tr(I) 1 - I, h], [h^T, m]]`` of a link's ten parameters."""
    m, h, I = block[0], block[1:4], tensor(block[4:10])
    J = np.empty((4, 4))
    J[:3, :3] = 0.5 * np.trace(I) * np.eye(3) - I
    J[:3, 3] = J[3, :3] = h
    J[3, 3] = m
    return J


def from_pseudo_inertia(J: Array) -> list[float]:
    """The ten parameters of a pseudo-inertia: ``I = tr(S) 1 - S`` with S its 3x3 block."""
    S = J[:3, :3]
    I = np.trace(S) * np.eye(3) - S
    return [J[3, 3], *J[:3, 3], I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2]]


UPPER = [(0, 1), (0, 2), (1, 2), (0, 3), (1, 3), (2, 3)]


def log_cholesky(J: Array) -> Array:
    """The ten numbers ``(log U_00 .. log U_33, U_01, U_02, U_12, U_03, U_13, U_23)`` of the
    upper-triangular U with ``U U^T = J`` (J made positive definite first)."""
    w, V = np.linalg.eigh(0.5 * (J + J.T))
    floor = 1e-6 * max(float(w.max()), 1e-9)
    J = (V * np.maximum(w, floor)) @ V.T
    flip = np.eye(4)[::-1]
    U = flip @ np.linalg.cholesky(flip @ J @ flip) @ flip
    return np.array([*np.log(np.diag(U)), *(U[i, j] for i, j in UPPER)])


def upper_factor(theta: Array) -> Array:
    """U of the ten log-Cholesky numbers (the diagonal's logarithms clipped to +-40: no
    overflow while searching)."""
    U = np.diag(np.exp(np.clip(theta[:4], -40.0, 40.0)))
    for (i, j), v in zip(UPPER, theta[4:], strict=True):
        U[i, j] = v
    return U


def from_log_cholesky(theta: Array) -> Array:
    U = upper_factor(theta)
    return U @ U.T


def log_cholesky_jacobian(theta: Array) -> Array:
    """``d pi / d theta`` (10 x 10) of a link's ten parameters: ``dJ = dU U^T + U dU^T``,
    mapped as J is (``from_pseudo_inertia`` is linear)."""
    U = upper_factor(theta)
    columns = []
    for k in range(10):
        dU = np.zeros((4, 4))
        if k < 4:
            dU[k, k] = U[k, k]
        else:
            dU[UPPER[k - 4]] = 1.0
        dJ = dU @ U.T
        columns.append(from_pseudo_inertia(dJ + dJ.T))
    return np.array(columns).T


def physical_fit(
    robot: Robot,
    base: BaseParameters,
    beta: Array,
    R: Array,
    prior: Parameters,
    friction: bool,
    armature: bool,
) -> Parameters:
    """The full set nearest the estimate (``|R (B pi - beta)|``, the data's own measure)
    whose every link is a real body (the module docstring)."""
    import scipy.optimize

    n, w = robot.n, per_link(friction, armature)
    extra = w - 10
    pi0 = prior.values
    x0 = []
    for i in range(n):
        block = pi0[i * w : (i + 1) * w]
        x0 += [*log_cholesky(pseudo_inertia(block)), *np.maximum(block[10:], 1e-9)]
    x0 = np.array(x0)
    lower = np.tile(np.r_[np.full(10, -np.inf), np.zeros(extra)], n)
    scale = max(1.0, float(np.abs(pi0).max()))
    pull = PULL * float(np.linalg.norm(R, 2)) / scale

    def full(x: Array) -> Array:
        pi = np.empty(n * w)
        for i in range(n):
            xi = x[i * w : (i + 1) * w]
            pi[i * w : i * w + 10] = from_pseudo_inertia(from_log_cholesky(xi[:10]))
            pi[i * w + 10 : (i + 1) * w] = xi[10:]
        return pi

    def residuals(x: Array) -> Array:
        pi = full(x)
        return np.concatenate([R @ (base.matrix @ pi - beta), pull * (pi - pi0)])

    A = np.vstack([R @ base.matrix, pull * np.eye(n * w)])  # the residuals' d / d pi

    def jacobian(x: Array) -> Array:
        dpi = np.zeros((n * w, n * w))
        for i in range(n):
            lo = i * w
            dpi[lo : lo + 10, lo : lo + 10] = log_cholesky_jacobian(x[lo : lo + 10])
            dpi[lo + 10 : lo + w, lo + 10 : lo + w] = np.eye(w - 10)
        return A @ dpi

    fit = scipy.optimize.least_squares(residuals, x0, jac=jacobian, bounds=(lower, np.inf),
                                       method="trf", x_scale="jac", max_nfev=MAX_STEPS)  # fmt: skip
    return Parameters(full(fit.x), prior.names, prior.robot, friction, armature)
