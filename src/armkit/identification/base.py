"""Base parameters: the combinations of ``pi`` that the torques determine.

A fixed-base arm's torques never show some parameters (link 1's mass, when joint 1 turns
about a fixed axis) and show others only in sums (a link's mass moves its frame's origin
as the next link's first moment does). Stacked over many states, the regressor's columns
then span a space of dimension ``r < p``: ``r`` is the number of **base parameters**, and
``tau = Y pi = Y_b beta`` with ``beta = B pi`` (``B``, ``r x p``) and ``Y_b`` the ``r``
columns of Y that are kept.

Found numerically (Gautier's method) from ``W``, the regressor stacked over random
states, each column scaled to unit length (a column whose length is rounding, below
``max(W.shape) * eps`` of the longest, is zero):

- ``r``: QR with column pivoting of W (``scipy.linalg.qr(pivoting=True)``); a diagonal entry
  ``|R_kk|`` counts when it exceeds ``tolerance = TOLERANCE * |R_00|`` (1e-9: the rounding
  of the dependent columns' combinations reaches 1e-12, the weakest column a real arm
  shows is many orders above). ``gap`` is the smallest counted ``|R_kk|`` over the
  largest not counted: a wide gap (1e8 and more) says the count is not a matter of the
  tolerance.
- which columns: each in the order of ``PREFERENCE`` is kept when it is not a combination
  of the columns kept before it (its ``|R_kk|`` in a QR without pivoting, over the
  tolerance): link by link from the base, a link's inertia entries before its first
  moments before its mass, so that a base parameter is led by an inertia of the earliest
  link that carries it and the masses and later links' parameters are regrouped into it
  (as Khalil's rules regroup them: planar 2R, ``I1_zzR = I1_zz - a1^2 (m1 + m2)``).
- ``B``: the dependent columns ``W_d = W_b K`` (least squares, exact to rounding), so
  ``beta = pi_b + K pi_d``; entries below ``1e-10`` of the largest are rounding and set 0.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._inputs import as_float_array, check_robot, flag, integer
from ..errors import InputError, brief
from ..model import Robot
from .parameters import Parameters, parameter_names
from .regressor import regressor

__all__ = ["BaseParameters", "base_parameters", "one_blas_thread", "random_states"]

Array = NDArray[np.float64]
TOLERANCE = 1e-9  # the rank tolerance, relative to the largest |R_kk| of the scaled columns
ROUNDING = 1e-10  # entries of B below this (relative to its largest) are rounding
#: The order in which a link's columns are offered to lead a base parameter (indices into
#: its block: I_xx, I_xy, I_xz, I_yz, I_zz, I_yy, mc_x, mc_y, mc_z, m, then the joint's).
PREFERENCE = (4, 5, 6, 8, 9, 7, 1, 2, 3, 0)


def preference(p: int, width: int) -> list[int]:
    """Every column of a p-column regressor (``width`` per link) in the order of
    ``PREFERENCE``."""
    own = [*PREFERENCE, *range(10, width)]
    return [i * width + k for i in range(p // width) for k in own]


@dataclass(frozen=True, eq=False)
class BaseParameters:
    """The identifiable combinations ``beta = matrix @ pi`` of a robot's parameters.

    Attributes:
        count: r, the number of base parameters (the rank of the stacked regressor).
        matrix: B, shape ``(r, p)``: ``beta = B pi``, and ``Y @ pi == Y[..., kept] @ beta``.
        kept: the r columns of Y (entries of ``pi``) that lead the base parameters.
        names: the base parameters' names: the leading parameter's, with ``"R"`` when
            others are regrouped into it (``"I1_zzR"``).
        parameter_names: the p names of ``pi``.
        tolerance, gap: the rank tolerance on the scaled columns' ``|R_kk|`` and the ratio
            of the smallest counted to the largest not counted (the module docstring).
        samples: the random states stacked; ``friction``, ``armature``: the columns in.
    """

    count: int
    matrix: Array
    kept: tuple[int, ...]
    names: tuple[str, ...]
    parameter_names: tuple[str, ...]
    tolerance: float
    gap: float
    samples: int
    friction: bool
    armature: bool

    def values(self, parameters: Parameters | ArrayLike) -> Array:
        """``beta = B pi`` for a :class:`Parameters` or a ``(p,)`` vector."""
        pi = parameters.values if isinstance(parameters, Parameters) else parameters
        pi = as_float_array(pi, "parameters")
        if pi.shape != (self.matrix.shape[1],):
            raise InputError(
                f"base parameters: pi must have shape ({self.matrix.shape[1]},); got {pi.shape}"
            )
        return self.matrix @ pi

    def regressor(self, Y: ArrayLike) -> Array:
        """``Y_b``, the kept columns of a regressor ``(..., n, p)``: ``Y_b @ beta == Y @ pi``."""
        return np.asarray(Y)[..., list(self.kept)]

    def expressions(self, digits: int = 4) -> list[str]:
        """Each base parameter in words: ``"I1_zz + I2_yy + 0.1806 m2 + 0.85 mc2_x"``
        (coefficients to ``digits`` significant digits; the exact ones are in ``matrix``)."""
        out = []
        for k, row in enumerate(self.matrix):
            terms = [self.parameter_names[self.kept[k]]]
            for j in np.flatnonzero(row):
                if j == self.kept[k]:
                    continue
                c = float(row[j])
                size = f"{abs(c):.{digits}g}"
                sign = "-" if c < 0 else "+"
                terms.append(f"{sign} {'' if size == '1' else size + ' '}{self.parameter_names[j]}")
            out.append(" ".join(terms))
        return out

    def __str__(self) -> str:
        width = max((len(x) for x in self.names), default=0)
        rows = [f"  {nm:<{width}} = {ex}"
                for nm, ex in zip(self.names, self.expressions(), strict=True)]  # fmt: skip
        return (
            f"{self.count} base parameters of {len(self.parameter_names)} (rank of the "
            f"regressor over {self.samples} random states; tolerance {self.tolerance:.2g}, "
            f"gap {self.gap:.2g}):\n" + "\n".join(rows)
        )


@contextlib.contextmanager
def one_blas_thread() -> Iterator[None]:
    """Within the block, BLAS and LAPACK run on one thread (``threadpoolctl``), as they are
    restored after. Identification factors tall, thin matrices (thousands of rows, tens of
    columns): on a busy machine OpenBLAS's threads wait for cores longer than such a
    product takes (a QR of 600 x 78: 23x slower on two threads than on one, measured on
    the project's 2-core machine under load), and on an idle one a second thread gains
    nothing at these sizes. BLAS calls of other threads meanwhile run on one thread too."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


def random_states(robot: Robot, samples: int, seed: int) -> tuple[Array, Array, Array]:
    """``(q, qd, qdd)``, each ``(samples, n)``: q uniform within the joint limits (within
    ``+-pi``, or ``+-1`` m for a prismatic joint without), qd and qdd standard normal."""
    rng = np.random.default_rng(seed)
    q = robot.random_q(samples, seed=rng)
    return q, rng.normal(size=q.shape), rng.normal(size=q.shape)


def base_parameters(
    robot: Robot,
    *,
    friction: bool = False,
    armature: bool = False,
    samples: int = 100,
    seed: int = 0,
) -> BaseParameters:
    """The base parameters of ``robot`` (see :mod:`armkit.identification.base`): how many, which
    combinations of ``pi`` (``inertial_parameters(robot, friction=..., armature=...)``),
    found from the regressor over ``samples`` random states drawn with ``seed``."""
    check_robot(robot)
    friction, armature = flag(friction, "friction"), flag(armature, "armature")
    samples = integer(samples, "samples", minimum=1, maximum=100_000)
    q, qd, qdd = random_states(robot, samples, integer(seed, "seed", minimum=0))
    W = regressor(robot, q, qd, qdd, friction=friction, armature=armature)
    names = parameter_names(robot.n, friction, armature)
    with one_blas_thread():
        return from_stacked(W.reshape(-1, W.shape[-1]), names, robot.n, samples, friction,
                            armature)  # fmt: skip


def from_stacked(
    W: Array, names: tuple[str, ...], n: int, samples: int, friction: bool, armature: bool
) -> BaseParameters:
    """The base parameters of the stacked regressor W (rows, p)."""
    import scipy.linalg

    p = W.shape[1]
    if W.shape[0] < p:
        raise InputError(
            f"base parameters: {W.shape[0]} rows of the regressor cannot show {p} parameters; "
            f"stack more states (at least {-(-p // max(1, W.shape[0] // max(samples, 1)))})"
        )
    norms = np.linalg.norm(W, axis=0)
    live = norms > max(W.shape) * np.finfo(float).eps * max(float(norms.max()), 1e-300)
    Ws = np.zeros_like(W)
    Ws[:, live] = W[:, live] / norms[live]
    R_piv = scipy.linalg.qr(Ws, mode="r", pivoting=True)[0]
    d = np.abs(np.diag(R_piv))
    tolerance = TOLERANCE * max(float(d[0]), 1e-300)
    r = int((d > tolerance).sum())
    gap = float(d[r - 1] / d[r]) if 0 < r < d.size and d[r] > 0 else np.inf
    order = preference(p, p // n)
    d_plain = np.abs(np.diag(scipy.linalg.qr(Ws[:, order], mode="r")[0]))
    kept = sorted(j for j, d in zip(order, d_plain, strict=True) if d > tolerance)
    if len(kept) != r:  # the greedy choice disagrees with the rank: take the pivoted one
        kept = sorted(scipy.linalg.qr(Ws, mode="r", pivoting=True)[1][:r].tolist())
    dependent = [j for j in range(p) if j not in kept]
    B = np.zeros((r, p))
    B[np.arange(r), kept] = 1.0
    if dependent and r:
        K = np.linalg.lstsq(W[:, kept], W[:, dependent], rcond=None)[0]
        K[np.abs(K) < ROUNDING * max(1.0, float(np.abs(K).max()))] = 0.0
        B[:, dependent] = K
    regrouped = np.count_nonzero(B, axis=1) > 1
    base_names = tuple(names[j] + ("R" if regrouped[k] else "") for k, j in enumerate(kept))
    B.setflags(write=False)
    if not r:
        raise InputError(f"base parameters: the regressor is zero over {brief(samples)} states")
    return BaseParameters(r, B, tuple(kept), base_names, names, tolerance, gap, samples,
                          friction, armature)  # fmt: skip
