"""Compiled integrators of the notes' §5 equations of motion, around the forward-dynamics
kernels' steps (``dynamics.forward_row``: Newton-Euler for the bias, the composite inertias
for D, the one Cholesky; for a long chain ``aba.articulated_row``, the articulated-body
algorithm; each in the order ``armkit.forward_dynamics`` runs it, so the same numbers to the
bit), reached through one seam, :func:`accelerations`.

The state of a run is ``y = [q; qd; W; W_f]`` (armkit._simlayout.columns): the joint
values and velocities, the work ``W = int qd . tau dt`` the joint torques have done and the
energy ``W_f = int qd . tau_f dt`` friction has taken, so that ``K + P - (W - W_f)`` stays at
its start value (the energy balance the API checks). Its rate is

    d/dt [q; qd; W; W_f] = [qd; qdd; qd . tau; qd . tau_f],
    D(q) qdd + C(q, qd) qd + g(q) = tau - tau_f,     tau_f = viscous qd + coulomb tanh(qd / v)

with ``tau`` from the run's torque source (:func:`source_torque`, a ``_simlayout.Source``) and
the Coulomb term smoothed over joint speeds of about ``v`` (the plant's ``speed``; ``v =
0`` is the bare sign). A joint held at a limit (``lock[j] = +1`` upper, ``-1`` lower) has
``qd_j = qdd_j = 0``; the others move by the dynamics with it held (:func:`held_dynamics`),
and ``lam[j]`` is the torque the stop supplies.

The pieces, each once: the torque source; :func:`rates`; one :func:`step` of RK4,
semi-implicit Euler or Dormand-Prince; the one fixed-step loop :func:`advance`, which
:func:`run` drives for each member, and for blocks of ``LANES`` members in lanes while
nothing happens in them (the same loop on lane values); the one adaptive loop
:func:`adaptive_run` (scipy's RK45, compiled). Every name passed in (the plant, the source,
the grid, the statuses, the columns) is defined in armkit._simlayout. Kernels never
raise: a step reports what stopped it by its ``Status``.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import objmode, types
from numba.extending import overload

from .._simlayout import (
    Grid,
    Guard,
    Integrator,
    LimitMode,
    Method,
    Plant,
    Source,
    Status,
    Tolerance,
    TorqueLaw,
    call,
    columns,
    joints,
)
from . import aba, dynamics, statics
from .compile import jit
from .lanes import LANES, empty_for, lane_array, sign, zeros_for
from .linalg import cholesky, cholesky_solve

# scipy's RK45 step-size control (scipy.integrate._ivp.rk)
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
columns = jit(inline="always")(columns)
joints = jit(inline="always")(joints)


@jit(inline="always")
def named(plant, src, integrator):
    """The plant, the source and the integrator by their names (armkit._simlayout): Python
    passes them as plain tuples, which numba's dispatcher types fast."""
    return Plant(*plant), Source(*src), Integrator(*integrator)


# ------------------------------------------------------------------------ the torque source
@jit
def segment(x, t):
    """The index i of the interval ``x[i] <= t < x[i + 1]`` of an increasing array (0 before
    the first, ``len(x) - 2`` from the last on)."""
    lo, hi = 0, x.shape[0] - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if x[mid] <= t:
            lo = mid
        else:
            hi = mid
    return lo


@jit
def table_torque(times, values, t, out):
    """``out[j]`` = the table interpolated linearly at t (held outside it)."""
    rows, n = values.shape
    if rows == 1 or t <= times[0]:
        for j in range(n):
            out[j] = values[0, j]
        return
    if t >= times[rows - 1]:
        for j in range(n):
            out[j] = values[rows - 1, j]
        return
    i = segment(times, t)
    w = (t - times[i]) / (times[i + 1] - times[i]) if times[i + 1] > times[i] else 1.0
    for j in range(n):
        out[j] = values[i, j] + w * (values[i + 1, j] - values[i, j])


@jit
def target_at(knots, coef, t, j):
    """``(q_d, qd_d, qdd_d)`` of joint j at t from the piecewise cubic (at rest outside)."""
    p = coef.shape[0]
    if t < knots[0]:
        return coef[0, 0, j], 0.0, 0.0
    if t >= knots[p]:
        s = knots[p] - knots[p - 1]
        c0, c1, c2, c3 = coef[p - 1, 0, j], coef[p - 1, 1, j], coef[p - 1, 2, j], coef[p - 1, 3, j]
        return c0 + s * (c1 + s * (c2 + s * c3)), 0.0, 0.0
    i = segment(knots, t)
    s = t - knots[i]
    c0, c1, c2, c3 = coef[i, 0, j], coef[i, 1, j], coef[i, 2, j], coef[i, 3, j]
    return (
        c0 + s * (c1 + s * (c2 + s * c3)),
        c1 + s * (2.0 * c2 + 3.0 * s * c3),
        2.0 * c2 + 6.0 * s * c3,
    )


@jit(inline="always")
def friction_torque(friction, j, speed, qd):
    """Joint j's ``viscous qd + coulomb tanh(qd / speed)`` (the bare sign for ``speed =
    0``) from the rows of ``friction`` (2, n)."""
    s = math.tanh(qd / speed) if speed > 0.0 else sign(qd)
    return friction[0, j] * qd + friction[1, j] * s


def has_python(token):
    """The source has a Python torque or target (a token >= 0; -1 none; None in lanes,
    where nothing of it is compiled)."""
    return token is not None and token >= 0


@overload(has_python, inline="always")
def _has_python(token):
    if isinstance(token, types.NoneType):
        return lambda token: False
    return lambda token: token >= 0


@jit
def python_source(token, t, y):
    """Run the call's Python torque or target at (t, y) (armkit._simlayout.call: it writes
    the source's table or target) and return its Status."""
    with objmode(status="int64"):
        status = call(token, t, y)
    return status


@jit
def pd_law(src, t, Q, QD, V):
    """``V = Kp e + Kd ed`` (1, n) with ``e = q_d - q``, ``ed = qd_d - qd`` from the target,
    plus ``qdd_d`` for computed torque (the acceleration asked for)."""
    knots, coef, gains = src.knots, src.coef, src.gains  # once (references)
    for j in range(Q.shape[1]):
        q_d, qd_d, qdd_d = target_at(knots, coef, t, j)
        V[0, j] = gains[0, j] * (q_d - Q[0, j]) + gains[1, j] * (qd_d - QD[0, j])
        if src.kind == TorqueLaw.COMPUTED_TORQUE:
            V[0, j] += qdd_d


@jit
def computed_torque(src, cmodel, speed, Q, QD, V, tau, A, F):
    """``tau += D(q) v + C qd + g + tau_f`` on the controller's model: Newton-Euler at
    ``qdd = v`` (``V``), with its friction; ``A`` is scratch, ``F`` zeros."""
    cfriction = src.cfriction
    for j in range(Q.shape[1]):
        tau[j] += friction_torque(cfriction, j, speed, QD[0, j])
    dynamics.inverse_dynamics(cmodel, Q, QD, V, F, A)
    for j in range(Q.shape[1]):
        tau[j] += A[0, j]


@jit
def source_torque(src, cmodel, speed, t, y, Q, QD, out, V, A, F):
    """``out[0] = tau(t, q, qd)`` of the source at the state y, ``Q``, ``QD`` (1, n): the
    table (after the Python torque or target, if any, has written it), plus the
    controller's law, clipped to ``+-tau_max``; ``V`` and ``A`` (1, n) are scratch, ``F``
    (1, 6) zeros. ``cmodel`` is ``src.cmodel``, or None for runs in lanes, whose laws need no
    model (the branches that do are then not compiled). Returns the Python's Status (OK)."""
    if has_python(src.callback):
        status = python_source(src.callback, t, y)
        if status != Status.OK:
            return status
    n = Q.shape[1]
    tau = out[0]
    table_torque(src.times, src.values, t, tau)
    if src.kind != TorqueLaw.TABLE:
        pd_law(src, t, Q, QD, V)
        if src.kind == TorqueLaw.PD:
            for j in range(n):
                tau[j] += V[0, j]
        elif cmodel is None:
            pass
        elif src.kind == TorqueLaw.PD_GRAVITY:
            for j in range(n):
                tau[j] += V[0, j]
            statics.gravity_torques(cmodel, Q, V)  # V <- g(q)
            for j in range(n):
                tau[j] += V[0, j]
        elif src.kind == TorqueLaw.COMPUTED_TORQUE:
            computed_torque(src, cmodel, speed, Q, QD, V, tau, A, F)
    tau_max = src.tau_max
    for j in range(n):
        tau[j] = min(max(tau[j], -tau_max[j]), tau_max[j])
    return Status.OK


@jit(inline="always")
def lane_source(src):
    """The source of runs in lanes: without its model (a table or PD needs none) and without
    Python (runs in lanes have none): what needs them is not compiled."""
    return Source(src.kind, src.times, src.values, src.gains, src.knots, src.coef, src.tau_max,
                  None, src.cfriction, None)  # fmt: skip


# ---------------------------------------------------------------------------- dynamics
class ForwardWork(NamedTuple):
    """Scratch of ``dynamics.forward_row`` (the articulated bodies of a long chain make their
    own: their four arrays in this tuple cost an arm's run 7% of its time, passed at every
    stage)."""

    S: Any
    M: Any
    frames: Any
    D: Any
    L: Any
    zero: Any
    bias: Any
    rhs: Any


class RatesWork(NamedTuple):
    """Scratch of ``rates`` (plain arrays, or LaneArrays for runs in lanes): the forward
    dynamics' own; rows (1, n) of joint values, velocities, torques, net torques and
    accelerations, ``V`` scratch, ``F`` (1, 6) zeros (no end-effector wrench); the stops'
    torques ``lam`` (n,) and the point the walk was about ``at`` (3,). (Only what ``rates``
    needs: numba passes a tuple's every array at every call, 4 to 6 per step.)"""

    fd: ForwardWork
    Q: Any
    QD: Any
    TAU: Any
    NET: Any
    QDD: Any
    V: Any
    F: Any
    lam: Any
    at: Any


class Start(NamedTuple):
    """What a step's first stage leaves for the sample at its start (``keep_start``)."""

    tau: Any  # (n,)
    K: Any  # (1,)
    P: Any  # (1,)


class Work(NamedTuple):
    """Scratch of one run: the rates', the stages of a step (7, state) and its Start. The
    loops take these out once and pass them on: numba counts a reference to every array of
    a tuple each time one is taken out of its tuple (4% of a step, per step)."""

    rates: RatesWork
    stages: Any
    start: Start


@jit
def work_arrays(X, n):
    """The :class:`Work` of a run on rows like X (a plain array, or a LaneArray for runs in
    lanes: ``lanes.empty_for``)."""
    S, M, frames = dynamics.scratch_apart(X, n)
    fd = ForwardWork(S, M, frames, empty_for(X, (1, n, n)), empty_for(X, (n, n)),
                     zeros_for(X, (1, n)), empty_for(X, (1, n)), empty_for(X, (n,)))  # fmt: skip
    rates = RatesWork(
        fd, empty_for(X, (1, n)), empty_for(X, (1, n)), empty_for(X, (1, n)),
        empty_for(X, (1, n)), empty_for(X, (1, n)), empty_for(X, (1, n)), zeros_for(X, (1, 6)),
        zeros_for(X, (n,)), zeros_for(X, (3,)),
    )  # fmt: skip
    stages = empty_for(X, (7, columns(n).state))
    return Work(rates, stages, Start(zeros_for(X, (n,)), zeros_for(X, (1,)), zeros_for(X, (1,))))


def accelerations(model, Q, QD, NET, F, QDD, fd, articulated):
    """``QDD[0] = D^-1 (net - h)``: the one seam through which the integrators reach forward
    dynamics, by the path ``armkit.forward_dynamics`` takes for this many joints: with
    ``articulated`` (the plant's: True for a long chain) the articulated-body algorithm,
    ``aba.articulated_row``, O(n); else, and for a pivot the former doubts,
    ``dynamics.forward_row``. ``articulated`` None compiles only the latter: the path is
    chosen by its type, so that an arm's runs do not compile the articulated bodies (the
    integrators' compile 84 -> 62 s). Returns ``(solved, P)``: False when D is not positive
    definite; P the point the walk's twists and inertias are about (``keep_start`` takes the
    energies from them)."""


@jit(inline="always")
def composite_accelerations(model, Q, QD, NET, F, QDD, fd):
    """:func:`accelerations` by ``dynamics.forward_row`` (D, its Cholesky factor)."""
    return dynamics.forward_row(model, Q, QD, NET, F, np.int64(0), QDD, fd.S, fd.M, fd.frames,
                                fd.D, fd.L, fd.zero, fd.bias, fd.rhs)  # fmt: skip


@overload(accelerations, inline="always")
def _accelerations(model, Q, QD, NET, F, QDD, fd, articulated):
    def composite(model, Q, QD, NET, F, QDD, fd, articulated):
        return composite_accelerations(model, Q, QD, NET, F, QDD, fd)

    if isinstance(articulated, types.NoneType):
        return composite

    def impl(model, Q, QD, NET, F, QDD, fd, articulated):
        first, ab = np.int64(0), aba.scratch_for(Q, Q.shape[1])
        sure, P = aba.articulated_row(model, Q, QD, NET, F, first, QDD, first, fd.S, fd.M,
                                      fd.frames, ab, None, None)  # fmt: skip
        if sure:
            return True, P
        return composite_accelerations(model, Q, QD, NET, F, QDD, fd)

    return impl


@jit
def held_dynamics(model, Q, QD, NET, F, lock, QDD, lam, articulated):
    """qdd with the joints ``lock != 0`` held (``qdd = 0`` there): ``D_ff qdd_f = (tau -
    h)_f`` over the free joints, and ``lam = D qdd + h - tau`` on the held ones, the torque
    their stops supply (for a long chain, the articulated-body algorithm with those joints
    held, ``aba.articulated_row``, when its pivots are clear; ``articulated`` as
    :func:`accelerations`). Returns False when ``D_ff`` is not positive definite."""
    n = Q.shape[1]
    if articulated is not None:  # (a type: None compiles no articulated bodies)
        S, M, frames = dynamics.scratch(Q, n)
        first = np.int64(0)
        sure, _ = aba.articulated_row(model, Q, QD, NET, F, first, QDD, first, S, M, frames,
                                      aba.scratch_for(Q, n), lock, lam)  # fmt: skip
        if sure:
            return True
    D = empty_for(Q, (1, n, n))
    h = empty_for(Q, (1, n))
    dynamics.mass_matrix(model, Q, D)
    dynamics.inverse_dynamics(model, Q, QD, zeros_for(Q, (1, n)), F, h)
    free = np.empty(n, np.int64)
    k = 0
    for j in range(n):
        if lock[j] == 0.0:
            free[k] = j
            k += 1
    for j in range(n):
        QDD[0, j] = 0.0
    if k > 0:
        A, L, b = empty_for(Q, (k, k)), empty_for(Q, (k, k)), empty_for(Q, (k,))
        for a in range(k):
            b[a] = NET[0, free[a]] - h[0, free[a]]
            for c in range(k):
                A[a, c] = D[0, free[a], free[c]]
        if not cholesky(A, k, L):
            return False
        cholesky_solve(L, k, b, b)
        for a in range(k):
            QDD[0, free[a]] = b[a]
    for j in range(n):
        lam[j] = 0.0
        if lock[j] != 0.0:
            s = h[0, j] - NET[0, j]
            for c in range(n):
                s += D[0, j, c] * QDD[0, c]
            lam[j] = s
    return True


def hold(QD, lock):
    """Zero the velocities of the held joints; True if any is held (None: runs in lanes,
    which hold none)."""


@overload(hold, inline="always")
def _hold(QD, lock):
    if isinstance(lock, types.NoneType):
        return lambda QD, lock: False

    def impl(QD, lock):
        held = False
        for j in range(lock.shape[0]):
            if lock[j] != 0.0:
                QD[0, j] = 0.0
                held = True
        return held

    return impl


@jit
def rates(plant, src, t, y, lock, dy, work):
    """``dy = d/dt [q; qd; W; W_f]`` at (t, y) (module docstring), on the scratch ``work``
    (a RatesWork). Returns OK; SINGULAR when D (with the held joints held) is not positive
    definite; CALLBACK when a Python torque raised."""
    # every array named here, once (taken out of its tuple in a branch instead, as the
    # scratch of forward dynamics is, it costs numba reference counts: 10% of a step)
    model, friction, speed, rubbing = plant.model, plant.friction, plant.speed, plant.rubbing
    Q, QD, TAU, NET, QDD, V, F = work.Q, work.QD, work.TAU, work.NET, work.QDD, work.V, work.F
    lam, at, fd = work.lam, work.at, work.fd
    n = Q.shape[1]
    c = columns(n)
    for j in range(n):
        Q[0, j] = y[c.q + j]
        QD[0, j] = y[c.qd + j]
    held = hold(QD, lock)
    values = src.values
    constant = src.kind == TorqueLaw.TABLE and values.shape[0] == 1
    if constant and not has_python(src.callback):  # a constant: no call
        for j in range(n):
            TAU[0, j] = values[0, j]
    else:  # NET: scratch until below
        status = source_torque(src, src.cmodel, speed, t, y, Q, QD, TAU, V, NET, F)
        if status != Status.OK:
            return status
    power, loss = 0.0, 0.0
    for j in range(n):
        tau_f = friction_torque(friction, j, speed, QD[0, j]) if rubbing else 0.0
        NET[0, j] = TAU[0, j] - tau_f
        power += QD[0, j] * TAU[0, j]
        loss += QD[0, j] * tau_f
    if lock is not None:  # (not compiled for runs in lanes)
        if held and not held_dynamics(model, Q, QD, NET, F, lock, QDD, lam, plant.articulated):
            return Status.SINGULAR
    if not held:
        solved, P = accelerations(model, Q, QD, NET, F, QDD, fd, plant.articulated)
        if not solved:
            return Status.SINGULAR
        at[0], at[1], at[2] = P
    for j in range(n):
        dy[c.q + j] = QD[0, j]
        dy[c.qd + j] = QDD[0, j]
    dy[c.work] = power
    dy[c.dissipated] = loss
    return Status.OK


# ----------------------------------------------------------------------------- one step
@jit(inline="always")
def keep_start(plant, rw, start):
    """What a step's first stage leaves for the sample at its start: the stage's torque and,
    from its walk, K and P (:func:`start_energies`; meaningless when a joint is held: the
    walk did not run, and the sample does not take them then)."""
    QD, TAU, at, fd = rw.QD, rw.TAU, rw.at, rw.fd
    for j in range(QD.shape[1]):
        start.tau[j] = TAU[0, j]
    start.K[0], start.P[0] = start_energies(plant.model, QD, fd, at, plant.articulated)


def start_energies(model, QD, fd, at, articulated):
    """``(K, P)`` from the walk of a step's first stage about the point ``at``:
    ``dynamics.walk_energies`` from its D, or for a long chain (``articulated``, as in
    :func:`accelerations`), whose walk made no D, ``aba.walk_energies`` from the joint
    twists."""


@overload(start_energies)
def _start_energies(model, QD, fd, at, articulated):
    def from_d(model, QD, fd, at, articulated):
        return dynamics.walk_energies(model, QD, np.int64(0), fd.D, fd.M, (at[0], at[1], at[2]))

    def from_twists(model, QD, fd, at, articulated):
        return aba.walk_energies(model, QD, np.int64(0), fd.S, fd.M, (at[0], at[1], at[2]))

    return from_d if isinstance(articulated, types.NoneType) else from_twists


@jit
def dormand_prince(plant, src, tab, t, h, y, out, lock, k, rw):
    """One Dormand-Prince 5(4) step (scipy's RK45 tableau) from (t, y) with ``k[0] = f(t,
    y)`` already in the stages: ``out`` = the fifth-order solution, ``k[6] = f(t + h,
    out)``, on the stages k and the rates' scratch rw. Returns the status of the rates."""
    A, B, C = tab.A, tab.B, tab.C
    m = y.shape[0]
    for s in range(1, 6):
        for i in range(m):
            acc = 0.0
            for j in range(s):
                acc += A[s, j] * k[j, i]
            out[i] = y[i] + h * acc
        status = rates(plant, src, t + C[s] * h, out, lock, k[s], rw)
        if status != Status.OK:
            return status
    for i in range(m):
        acc = 0.0
        for j in range(6):
            acc += B[j] * k[j, i]
        out[i] = y[i] + h * acc
    return rates(plant, src, t + h, out, lock, k[6], rw)


@jit
def step(plant, src, integrator, t, h, y, lock, out, k, rw, start):
    """``out = y(t + h)`` by one step of the method from ``y = y(t)``: classic RK4 (four
    rates, weights 1/6, 1/3, 1/3, 1/6), semi-implicit (symplectic) Euler, ``qd += h qdd;
    q += h qd`` with the new qd, or Dormand-Prince's fifth-order solution (no error control:
    a step of a chosen length, for locating events), on the stages k, the rates' scratch rw
    and the Start (of a Work: the caller takes them out of it once). Returns the status of
    the rates."""
    method = integrator.method
    m = y.shape[0]
    n = joints(m)
    c = columns(n)
    if method == Method.DORMAND_PRINCE or method == Method.SEMI_IMPLICIT_EULER:
        status = rates(plant, src, t, y, lock, k[0], rw)
        if status != Status.OK:
            return status
        keep_start(plant, rw, start)
        if method == Method.DORMAND_PRINCE:
            if lock is None:  # (unreachable) runs in lanes are RK4 or semi-implicit Euler
                return Status.SINGULAR  # (in_lanes): numba then compiles no DP for lanes
            return dormand_prince(plant, src, integrator, t, h, y, out, lock, k, rw)
        for i in range(m):
            out[i] = y[i] + h * k[0, i]
        for j in range(n):
            out[c.q + j] = y[c.q + j] + h * out[c.qd + j]
        return Status.OK
    for s in range(4):
        a = 0.0 if s == 0 else (0.5 if s < 3 else 1.0)
        if s == 0:
            for i in range(m):
                out[i] = y[i]
        else:
            for i in range(m):
                out[i] = y[i] + a * h * k[s - 1, i]
        status = rates(plant, src, t + a * h, out, lock, k[s], rw)
        if status != Status.OK:
            return status
        if s == 0:
            keep_start(plant, rw, start)
    for i in range(m):
        out[i] = y[i] + h / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
    return Status.OK


# ------------------------------------------------------------------- checks and releases
@jit(inline="always")
def any_held(lock):
    """Is any joint held at a limit (``lock[j] != 0``)?"""
    for j in range(lock.shape[0]):
        if lock[j] != 0.0:
            return True
    return False


def is_free(lock, j):
    """Joint j is not held (None: runs in lanes, which hold none)."""


@overload(is_free, inline="always")
def _is_free(lock, j):
    if isinstance(lock, types.NoneType):
        return lambda lock, j: True
    return lambda lock, j: lock[j] == 0.0


@jit
def check_state(y, lock, guard):
    """``(status, joint)`` of a new state: BLOWUP (not finite, or a joint speed past
    ``max_speed``), LIMIT (a free joint past its limit, unless limits are ignored), OK."""
    n = joints(y.shape[0])
    c = columns(n)
    for j in range(n):
        if not math.isfinite(y[c.q + j]):
            return Status.BLOWUP, j
    for j in range(n):
        if not math.isfinite(y[c.qd + j]):
            return Status.BLOWUP, j
    for j in range(n):
        if abs(y[c.qd + j]) > guard.max_speed:
            return Status.BLOWUP, j
    if guard.mode != LimitMode.IGNORE:
        limits = guard.limits
        for j in range(n):
            q = y[c.q + j]
            if is_free(lock, j) and (q < limits[j, 0] or q > limits[j, 1]):
                return Status.LIMIT, j
    return Status.OK, -1


@jit
def release(plant, src, t, y, lock, k, rw):
    """Let go of the held joints whose stop would have to pull (``lock[j] lam[j] > 0``):
    they move away from the limit from here. Returns the first joint let go, or -1."""
    if rates(plant, src, t, y, lock, k[0], rw) != Status.OK:
        return -1
    first, lam = -1, rw.lam
    for j in range(lock.shape[0]):
        if lock[j] * lam[j] > 0.0:
            lock[j] = 0.0
            first = j if first < 0 else first
    return first


# ---------------------------------------------------------------------- the fixed-step loop
class Views(NamedTuple):
    """A run's (or a block's) numbers as plain ``(..., L)`` arrays, one column per run of
    the L (1, or LANES in lanes): the state before and after the step, and what the step's
    first stage left (``stages[0]``, ``start_*``), for the writes and checks made per run."""

    y: Any
    y_next: Any
    stages: Any
    start_tau: Any
    start_K: Any
    start_P: Any


@jit(inline="always")
def store_states(OUT, b, r, y):
    """Sample r of runs b, b + 1, ... (the columns of y): their states; their first qdd and
    their K NaN until the step that leaves the sample has given them."""
    c = columns(joints(y.shape[0]))
    for lane in range(y.shape[1]):
        for i in range(c.state):
            OUT[b + lane, r, i] = y[i, lane]
        OUT[b + lane, r, c.qdd] = np.nan
        OUT[b + lane, r, c.kinetic] = np.nan


@jit(inline="always")
def store_rates(OUT, b, r, stages, start_tau, start_K, start_P, held):
    """Sample r of runs b, b + 1, ... (the last axis of the arrays): qdd, tau (and K, P
    unless a joint is held) from the first stage of the step that leaves it."""
    n = start_tau.shape[0]
    c = columns(n)
    for lane in range(start_tau.shape[1]):
        for j in range(n):
            OUT[b + lane, r, c.qdd + j] = stages[0, c.qd + j, lane]
            OUT[b + lane, r, c.tau + j] = start_tau[j, lane]
        OUT[b + lane, r, c.kinetic] = np.nan if held else start_K[0, lane]
        OUT[b + lane, r, c.potential] = np.nan if held else start_P[0, lane]


@jit(inline="always")
def check_states(y, lock, guard):
    """``check_state`` of each run's new state (the columns of y): the first not OK."""
    for lane in range(y.shape[1]):
        status, joint = check_state(y[:, lane], lock, guard)
        if status != Status.OK:
            return status, joint
    return Status.OK, -1


@jit
def advance(plant, src, integrator, guard, grid, y, y_next, lock, k, until, OUT, b, work, views):
    """The fixed-step loop: from step k (state ``y = y(t_k)``) up to step ``until`` of the
    grid, for one run (plain arrays) or a block of LANES runs in lanes (LaneArrays; ``lock``
    None: none holds a joint). Writes sample 0 at step 0, and the state after each step k
    with ``k % stride == 0`` or ``k == steps`` into ``OUT[b.., sample]``, and the sample's
    qdd, tau, K and P from the first stage of the step that leaves it. Stops before a step
    that is not OK (the state and k stay before it), or after letting a held joint go
    (RELEASED). Returns ``(k, status, joint)``."""
    ys, ys_next, stages, start_tau, start_K, start_P = views  # once (references)
    k_stages, rw, start = work.stages, work.rates, work.start
    m = columns(start_tau.shape[0]).state
    if k == 0:  # the start is sample 0
        store_states(OUT, b, 0, ys)
    while k < until:
        t = k * grid.h
        t_next = grid.duration if k + 1 >= grid.steps else (k + 1) * grid.h
        held = False
        if lock is not None:
            held = any_held(lock)
            if held:
                let_go = release(plant, src, t, y, lock, k_stages, rw)
                if let_go >= 0:
                    return k, Status.RELEASED, let_go
        status = step(plant, src, integrator, t, t_next - t, y, lock, y_next, k_stages, rw, start)
        if status != Status.OK:
            return k, status, -1
        if k % grid.stride == 0:  # the sample at step k: qdd, tau, K, P
            store_rates(OUT, b, k // grid.stride, stages, start_tau, start_K, start_P, held)
        status, joint = check_states(ys_next, lock, guard)
        if status != Status.OK:
            return k, status, joint
        for lane in range(ys.shape[1]):
            for i in range(m):
                ys[i, lane] = ys_next[i, lane]
        k += 1
        if k % grid.stride == 0 or k == grid.steps:
            store_states(OUT, b, -(-k // grid.stride), ys)
    return k, Status.OK, -1


@jit(inline="always")
def in_lanes(src, integrator):
    """Runs of this source and method go in lanes: RK4 or semi-implicit Euler, a table or PD
    torque, no Python."""
    fixed = integrator.method == Method.RK4 or integrator.method == Method.SEMI_IMPLICIT_EULER
    table_or_pd = src.kind == TorqueLaw.TABLE or src.kind == TorqueLaw.PD
    return fixed and table_or_pd and src.callback < 0


@jit(inline="always")
def advance_blocks(plant, src, integrator, guard, grid, Y, LOCK, K, until, OUT):
    """``advance`` for blocks of LANES members together in lanes (armkit._kernels.lanes):
    each block whose members are at one step and hold no joint, until a step is not OK in
    one of them (an event, a blow-up, a singular D), where its members stay for ``run`` to
    take on one at a time. The step is the same code, so each member gets the bits it gets
    alone."""
    B, m = Y.shape
    n = joints(m)
    y, y_next = np.empty((m, LANES)), np.empty((m, LANES))
    y_l, y_next_l = lane_array(y), lane_array(y_next)
    work = work_arrays(y_l, n)
    start = work.start
    views = Views(y, y_next, work.stages.data, start.tau.data, start.K.data, start.P.data)
    src_l = lane_source(src)
    for b in range(0, B - B % LANES, LANES):
        together = True
        for lane in range(LANES):
            together = together and K[b + lane] == K[b] and not any_held(LOCK[b + lane])
        if not together:
            continue
        for lane in range(LANES):
            for i in range(m):
                y[i, lane] = Y[b + lane, i]
        k, _, _ = advance(plant, src_l, integrator, guard, grid, y_l, y_next_l, None, K[b],
                          until, OUT, b, work, views)  # fmt: skip
        for lane in range(LANES):
            for i in range(m):
                Y[b + lane, i] = y[i, lane]
            K[b + lane] = k


@jit(inline="always")
def fits(Y, LOCK, K, OUT, END):
    """The members' arrays fit one another: B rows each, a state of ``columns(n).state``
    numbers, samples of ``columns(n).width``."""
    B, m = Y.shape
    n = joints(m)
    c = columns(n)
    rows = LOCK.shape[0] == B and K.shape[0] == B and OUT.shape[0] == B and END.shape[0] == B
    return rows and n >= 1 and m == c.state and LOCK.shape[1] == n and OUT.shape[2] == c.width


@jit(inline="always")
def members(plant, src, integrator, guard, grid, Y, LOCK, K, until, OUT, END):
    """``advance`` for each member b (rows of Y, LOCK, K, OUT, END) from step ``K[b]``,
    recording how it stopped in ``END[b]`` (``_simlayout.RUN_END``: status, step, joint)."""
    B, m = Y.shape
    n = joints(m)
    work = work_arrays(Y, n)
    stages, start = work.stages, work.start
    y_next = np.empty(m)
    for b in range(B):
        views = Views(Y[b].reshape((m, 1)), y_next.reshape((m, 1)), stages.reshape((7, m, 1)),
                      start.tau.reshape((n, 1)), start.K.reshape((1, 1)),
                      start.P.reshape((1, 1)))  # fmt: skip
        k, status, joint = advance(plant, src, integrator, guard, grid, Y[b], y_next, LOCK[b],
                                   K[b], until, OUT, b, work, views)  # fmt: skip
        END[b].status, END[b].step, END[b].joint = status, k, joint
        K[b] = k


@jit(nogil=True)
def run(plant, src, integrator, guard, grid, Y, LOCK, K, until, OUT, END):
    """Advance every member b (rows of Y, LOCK, K, OUT, END) from step ``K[b]`` (state
    ``Y[b]``) to step ``until`` of the grid, one member at a time (``members``). ``OUT`` is
    (B, samples, ``columns(n).width``). Returns -1 for arrays that do not fit, else 0."""
    if not fits(Y, LOCK, K, OUT, END):
        return -1
    plant, src, integrator = named(plant, src, integrator)
    members(plant, src, integrator, Guard(*guard), Grid(*grid), Y, LOCK, K, until, OUT, END)
    return 0


@jit(nogil=True)
def run_blocks(plant, src, integrator, guard, grid, Y, LOCK, K, until, OUT, END):
    """``run``, with blocks of LANES members stepped together in lanes first
    (``advance_blocks``) when the source and the method allow (``in_lanes``); then each
    member on from where it is. Each member gets the bits ``run`` alone gives it."""
    if not fits(Y, LOCK, K, OUT, END):
        return -1
    plant, src, integrator = named(plant, src, integrator)
    guard, grid = Guard(*guard), Grid(*grid)
    if in_lanes(src, integrator):
        advance_blocks(plant, src, integrator, guard, grid, Y, LOCK, K, until, OUT)
    members(plant, src, integrator, guard, grid, Y, LOCK, K, until, OUT, END)
    return 0


# ------------------------------------------------------------------ entries from Python
@jit(nogil=True)
def step_entry(plant, src, integrator, t, h, y, lock, out):
    """One step from Python (events): ``out = y(t + h)``; returns the status."""
    plant, src, integrator = named(plant, src, integrator)
    work = work_arrays(y, joints(y.shape[0]))
    return step(plant, src, integrator, t, h, y, lock, out, work.stages, work.rates, work.start)


@jit(nogil=True)
def rates_entry(plant, src, t, y, lock, dy, lam):
    """``dy`` at (t, y) from Python (scipy's solvers' right-hand side); ``lam`` gets the
    torques of the held joints' stops. Returns the status."""
    n = joints(y.shape[0])
    work = work_arrays(y, n)
    plant, src = Plant(*plant), Source(*src)
    rw = work.rates
    status = rates(plant, src, t, y, lock, dy, rw)
    held = rw.lam
    for j in range(n):
        lam[j] = held[j]
    return status


@jit(nogil=True)
def sample_rates(plant, src, T, Y, LOCK, QDD, TAU):
    """At the samples (rows of ``T (N, 1)``, ``Y (N, state)``, ``LOCK (N, n)``): ``QDD`` and
    the source's ``TAU`` (N, n); a row whose D is singular gets NaN in QDD. Returns the
    first status not OK and not SINGULAR (a Python torque that raised), else 0."""
    N, m = Y.shape
    n = joints(m)
    c = columns(n)
    work = work_arrays(Y, n)
    dy = np.empty(m)
    plant, src = Plant(*plant), Source(*src)
    rw = work.rates
    TAU_ = rw.TAU
    for b in range(N):
        status = rates(plant, src, T[b, 0], Y[b], LOCK[b], dy, rw)
        if status != Status.OK and status != Status.SINGULAR:
            return status
        for j in range(n):
            QDD[b, j] = dy[c.qd + j] if status == Status.OK else np.nan
            TAU[b, j] = TAU_[0, j]
    return 0


# ------------------------------------------------------------------- the adaptive loop
@jit
def rms(x, scale):
    """``sqrt(mean((x / scale)^2))``, scipy's error norm."""
    acc = 0.0
    for i in range(x.shape[0]):
        acc += (x[i] / scale[i]) ** 2
    return math.sqrt(acc / x.shape[0])


@jit(inline="always")
def initial_step(plant, src, t, y, f, tol, lock, k, rw):
    """scipy's ``select_initial_step`` for an error of order 4 (Hairer, Norsett and Wanner,
    II.4)."""
    m = y.shape[0]
    length = abs(tol.duration - t)
    if length == 0.0:
        return 0.0
    scale, y1 = np.empty(m), np.empty(m)
    for i in range(m):
        scale[i] = tol.atol + abs(y[i]) * tol.rtol
    d0, d1 = rms(y, scale), rms(f, scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, length)
    for i in range(m):
        y1[i] = y[i] + h0 * f[i]
    f1 = k[1]
    if rates(plant, src, t + h0, y1, lock, f1, rw) != Status.OK:
        return h0
    for i in range(m):
        y1[i] = f1[i] - f[i]
    d2 = rms(y1, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    return min(100.0 * h0, h1, length)


@jit
def dense_samples(tab, T, t, t_end, y, y_new, k, T_OUT, Y_OUT, b, r, Q):
    """The samples of T in (t, t_end] from scipy's quartic dense output (``Q = K^T P``, (m,
    4) scratch), or the step's end when T is empty, into ``T_OUT[b, r..]``, ``Y_OUT[b,
    r..]``. The step ends at ``t_end`` itself (the duration for the last one), as scipy's
    does, not at ``t + h``, which can round past it. Returns the next free row, or -1 when
    the output is full."""
    m, P = y.shape[0], tab.P
    h = t_end - t
    if T.shape[0] == 0:
        if r >= T_OUT.shape[1]:
            return -1
        T_OUT[b, r] = t_end
        for i in range(m):
            Y_OUT[b, r, i] = y_new[i]
        return r + 1
    if r < T.shape[0] and T[r] <= t_end:
        for i in range(m):
            for c in range(4):
                acc = 0.0
                for j in range(7):
                    acc += k[j, i] * P[j, c]
                Q[i, c] = acc
    while r < T.shape[0] and T[r] <= t_end:
        T_OUT[b, r] = T[r]
        if T[r] == t_end:
            for i in range(m):
                Y_OUT[b, r, i] = y_new[i]
        else:
            x = (T[r] - t) / h
            for i in range(m):
                p, acc = x, 0.0
                for c in range(4):
                    acc += Q[i, c] * p
                    p *= x
                Y_OUT[b, r, i] = y[i] + h * acc
        r += 1
    return r


@jit(inline="always")
def rk45_start(plant, src, tol, t, y, f, lock, k, rw):
    """A run (re)starting at t, as a new solver does: held joints let go where their stops
    would pull, the rate f, scipy's first step. Returns ``(status, joint, h_abs)``."""
    if any_held(lock):
        let_go = release(plant, src, t, y, lock, k, rw)
        if let_go >= 0:
            return Status.RELEASED, let_go, 0.0
    status = rates(plant, src, t, y, lock, f, rw)
    if status != Status.OK:
        return status, -1, 0.0
    return Status.OK, -1, initial_step(plant, src, t, y, f, tol, lock, k, rw)


@jit(inline="always")
def rk45_member(plant, src, tab, guard, tol, T, y, lock, f, state, budget, T_OUT, Y_OUT, b,
                NEXT, k, rw, y_new, Q):  # fmt: skip
    """One member of ``adaptive_run``: at most ``budget`` steps of scipy's RK45 from
    ``state.t`` (state y, rate f; ``state.h`` the next step's length, 0 to start afresh);
    each step tries ``h_abs`` and shrinks it until the error estimate is within the
    tolerance, as scipy's ``RK45._step_impl`` does. Returns ``(status, joint)``."""
    m, E = y.shape[0], tab.E
    t, h_abs, taken = state.t, state.h, 0
    if h_abs == 0.0:
        status, joint, h_abs = rk45_start(plant, src, tol, t, y, f, lock, k, rw)
        if status != Status.OK:
            return status, joint
    status, joint = Status.OK, -1
    while t < tol.duration and taken < budget:
        if T.shape[0] == 0 and NEXT[b] >= T_OUT.shape[1]:  # no room for the step's end
            status = Status.FULL
            break
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        h_abs, rejected, t_new = max(h_abs, min_step), False, t
        while status == Status.OK:  # until a step is accepted (or fails)
            if h_abs < min_step:
                status = Status.TOO_SMALL
                break
            t_new = min(t + h_abs, tol.duration)
            h = t_new - t
            h_abs = abs(h)
            for i in range(m):
                k[0, i] = f[i]
            status = dormand_prince(plant, src, tab, t, h, y, y_new, lock, k, rw)
            if status != Status.OK:
                break
            err = 0.0
            for i in range(m):
                e = 0.0
                for j in range(7):
                    e += k[j, i] * E[j]
                err += (e * h / (tol.atol + max(abs(y[i]), abs(y_new[i])) * tol.rtol)) ** 2
            err = math.sqrt(err / m)
            if err < 1.0:
                factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err**-0.2)
                h_abs *= min(1.0, factor) if rejected else factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * err**-0.2 if math.isfinite(err) else MIN_FACTOR)
            rejected = True
        if status == Status.OK:
            status, joint = check_state(y_new, lock, guard)
        if status != Status.OK:
            state.t_end = t_new
            break
        r = dense_samples(tab, T, t, t_new, y, y_new, k, T_OUT, Y_OUT, b, NEXT[b], Q)
        if r < 0:
            status = Status.FULL
            break
        NEXT[b] = r
        for i in range(m):
            y[i] = y_new[i]
            f[i] = k[6, i]
        t = t_new
        taken += 1
        if any_held(lock) and t < tol.duration:
            joint = release(plant, src, t, y, lock, k, rw)
            if joint >= 0:
                status, h_abs = Status.RELEASED, 0.0
                break
    state.t, state.h = t, h_abs
    state.steps += taken
    return status, joint


@jit(nogil=True)
def adaptive_run(plant, src, integrator, guard, tol, T, Y, LOCK, STATE, FS, NEXT, budget, T_OUT,
                 Y_OUT, END):  # fmt: skip
    """scipy's RK45 (Dormand-Prince 5(4), its step-size control and quartic dense output),
    compiled: for every member b (rows of Y, LOCK, STATE, FS, NEXT, T_OUT, Y_OUT, END) from
    ``STATE[b].t`` (state ``Y[b]``, rate ``FS[b]``; ``_simlayout.RK45_STATE``) up to the
    duration, at most ``budget`` steps this call (``rk45_member``). Samples: the dense output
    at each time of ``T`` passed, or every step's end when ``T`` is empty (FULL when the
    output is full), from row ``NEXT[b]`` on. Stops early as ``run`` does (``END[b]``); a
    LIMIT or BLOWUP leaves the state before the step, ``STATE[b].t_end`` the end of the
    step that crossed."""
    plant, src, integrator = named(plant, src, integrator)
    guard, tol = Guard(*guard), Tolerance(*tol)
    m = Y.shape[1]
    work = work_arrays(Y, joints(m))
    k, rw = work.stages, work.rates  # once (references)
    y_new, Q = np.empty(m), np.empty((m, 4))
    for b in range(Y.shape[0]):
        END[b].status, END[b].step, END[b].joint = Status.OK, -1, -1
        if STATE[b].t >= tol.duration:
            continue
        status, joint = rk45_member(
            plant,
            src,
            integrator,
            guard,
            tol,
            T,
            Y[b],
            LOCK[b],
            FS[b],
            STATE[b],
            budget,
            T_OUT,
            Y_OUT,
            b,
            NEXT,
            k,
            rw,
            y_new,
            Q,
        )
        END[b].status, END[b].joint = status, joint
    return 0


# ------------------------------------------------------------------- the energy balance
@jit(nogil=True)
def energy_balance(K, P, W, Wf, E0, runs, E, resid):
    """Over the samples of a result (K, P, the work W and the friction loss Wf at each,
    ``E0[b]`` the start energy of run b, ``runs`` samples per run when every run has every
    sample, else ``-1`` and ``E0`` given per sample): ``E = K + P`` and the residual
    ``resid = (E - E0) - (W - Wf)``, which stays 0 for an exact integration. Returns the
    largest ``|resid|``, the largest of ``|E - E0|``, ``|W|``, ``|Wf|`` and K (the scale the
    residual is measured against) and the largest ``|P|``, in one pass; a NaN anywhere makes
    the drift NaN (the balance then fails), as numpy's maxima would."""
    drift, scale, peak = 0.0, 0.0, 0.0
    finite = True
    for i in range(K.shape[0]):
        e = K[i] + P[i]
        gained = e - (E0[i // runs] if runs > 0 else E0[i])
        r = gained - (W[i] - Wf[i])
        E[i], resid[i] = e, r
        finite = finite and r == r and gained == gained and P[i] == P[i]
        drift = max(drift, abs(r))
        scale = max(scale, abs(gained), abs(W[i]), abs(Wf[i]), K[i])
        peak = max(peak, abs(P[i]))
    return (drift if finite else np.nan), scale, peak
