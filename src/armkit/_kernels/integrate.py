"""Compiled fixed-step integrators of the notes' §5 equations of motion, around the one
forward-dynamics kernel's steps (``dynamics.forward_row``: Newton-Euler for the bias, the
composite inertias for D, the one Cholesky, in the order ``dynamics.forward_dynamics`` runs
them, so the same numbers to the bit).

The state of a run is ``y = [q; qd; W; W_f]`` (``2n + 2`` numbers): the joint values and
velocities, the work ``W = int qd . tau dt`` the joint torques have done and the energy
``W_f = int qd . tau_f dt`` friction has taken, so that ``K + P - (W - W_f)`` stays at its
start value (the energy balance the API checks). Its rate is

    d/dt [q; qd; W; W_f] = [qd; qdd; qd . tau; qd . tau_f],
    D(q) qdd + C(q, qd) qd + g(q) = tau - tau_f,     tau_f = viscous qd + coulomb tanh(qd / v)

with ``tau`` from the run's torque source (``source_torque``) and the Coulomb term smoothed
over joint speeds of about ``v`` (the plant's ``speed``; ``v = 0`` is the bare sign, which
chatters where a joint stops). A joint held at a limit (``lock[j] = +1`` upper, ``-1``
lower) has ``qd_j = qdd_j = 0``; the others move by the dynamics with it held
(``held_dynamics``), and ``lam[j]`` is the torque the stop supplies.

Tuples passed in (all arrays float64):

- ``plant = (model, friction (2, n): viscous and Coulomb rows, speed v, rubbing)``: ``model``
  is the packed robot with its own friction off (the smoothed law above replaces it);
  ``rubbing`` is False when every friction coefficient is zero (nothing to compute).
- ``src = (kind, times (m,), values (m, n), gains (2, n), knots (p + 1,), coef (p, 4, n),
  tau_max (n,), cmodel, cfriction (2, n))``: the torque source. ``tau(t)`` is the table
  ``(times, values)`` interpolated linearly (held before the first and after the last
  time; one row is a constant), plus for ``kind`` PD, PD_GRAVITY or COMPUTED_TORQUE the
  control law on the error ``e = q_d - q``, ``ed = qd_d - qd`` from the target, a piecewise
  cubic ``q_d(t) = c0 + c1 s + c2 s^2 + c3 s^3`` (``s = t - knots[i]``; held, at rest,
  outside the knots), with the controller's model ``cmodel`` (friction off) and its
  friction ``cfriction``; then clipped to ``+-tau_max``.

Kernels never raise: a step reports a singular D or a state that is no longer finite by
its status (``OK``, ``SINGULAR``, ``BLOWUP``, ``LIMIT``).
"""

from __future__ import annotations

import math

import numpy as np

from . import dynamics, statics
from .compile import jit
from .lanes import LANES, empty_for, lane_array, sign, zeros_for
from .linalg import cholesky, cholesky_solve

# torque sources
TABLE, PD, PD_GRAVITY, COMPUTED_TORQUE = 0, 1, 2, 3
# integrators
RK4, SEMI_IMPLICIT_EULER, DORMAND_PRINCE = 0, 1, 2
# joint limits
IGNORE, STOP, CLAMP = 0, 1, 2
# statuses (a run's, per member)
OK, SINGULAR, BLOWUP, LIMIT, RELEASED, FULL, TOO_SMALL = 0, 1, 2, 3, 4, 5, 6
# scipy's RK45 step-size control (scipy.integrate._ivp.rk)
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0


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
    m, n = values.shape
    if m == 1 or t <= times[0]:
        for j in range(n):
            out[j] = values[0, j]
        return
    if t >= times[m - 1]:
        for j in range(n):
            out[j] = values[m - 1, j]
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


@jit
def source_torque(src, cmodel, speed, t, Q, QD, out, V, A, F):
    """``out[0] = tau(t, q, qd)`` of the source, for ``Q``, ``QD`` (1, n); ``V`` and ``A``
    (1, n) are scratch, ``F`` (1, 6) zeros. ``cmodel`` is ``src[7]``, or None for runs in
    lanes, whose sources need no model (the branches that do are then not compiled)."""
    kind, times, values, gains, knots, coef, tau_max, _, cfriction = src
    n = Q.shape[1]
    tau = out[0]
    table_torque(times, values, t, tau)
    if kind != TABLE:
        for j in range(n):
            q_d, qd_d, qdd_d = target_at(knots, coef, t, j)
            e, ed = q_d - Q[0, j], qd_d - QD[0, j]
            V[0, j] = gains[0, j] * e + gains[1, j] * ed  # PD
            if kind == COMPUTED_TORQUE:
                V[0, j] += qdd_d  # the acceleration asked for
        if kind == PD:
            for j in range(n):
                tau[j] += V[0, j]
        elif cmodel is None:
            pass
        elif kind == PD_GRAVITY:
            for j in range(n):
                tau[j] += V[0, j]
            statics.gravity_torques(cmodel, Q, V)  # V <- g(q)
            for j in range(n):
                tau[j] += V[0, j]
        else:  # D(q) v + C qd + g + tau_f: Newton-Euler at qdd = v
            for j in range(n):
                tau[j] += friction_torque(cfriction, j, speed, QD[0, j])
            dynamics.inverse_dynamics(cmodel, Q, QD, V, F, A)
            for j in range(n):
                tau[j] += A[0, j]
    for j in range(n):
        tau[j] = min(max(tau[j], -tau_max[j]), tau_max[j])


# ---------------------------------------------------------------------------- dynamics
@jit
def forward_dynamics_work(X, n):
    """Scratch of ``dynamics.forward_row`` on rows like X (``lanes.empty_for``): ``(S,
    M, frames, D, L, zero, bias, rhs)``."""
    S, M, frames = dynamics.scratch_apart(X, n)
    return (
        S, M, frames, empty_for(X, (1, n, n)), empty_for(X, (n, n)), zeros_for(X, (1, n)),
        empty_for(X, (1, n)), empty_for(X, (n,)),
    )  # fmt: skip


@jit
def work_arrays(X, n):
    """Scratch of one run on rows like X (a plain array, or a LaneArray for runs in lanes:
    ``lanes.empty_for``): ``(fd, Q, QD, TAU, NET, QDD, V, F, k, lam, start, at)``, the
    forward-dynamics kernel's own, rows (1, n) for the joint arrays, ``F`` (1, 6) zeros (no
    end-effector wrench), the stages ``k`` (7, 2n + 2), the stops' torques ``lam`` (n,),
    what a step's first stage leaves for its sample ``start`` (n + 2,: the torque, K and
    P; ``keep_start``) and the point its walk was about ``at`` (3,)."""
    return (
        forward_dynamics_work(X, n), empty_for(X, (1, n)), empty_for(X, (1, n)),
        empty_for(X, (1, n)), empty_for(X, (1, n)), empty_for(X, (1, n)), empty_for(X, (1, n)),
        zeros_for(X, (1, 6)), empty_for(X, (7, 2 * n + 2)), zeros_for(X, (n,)),
        zeros_for(X, (n + 2,)), zeros_for(X, (3,)),
    )  # fmt: skip


@jit
def held_dynamics(model, Q, QD, NET, F, lock, QDD, lam):
    """qdd with the joints ``lock != 0`` held (``qdd = 0`` there): ``D_ff qdd_f = (tau -
    h)_f`` over the free joints, and ``lam = D qdd + h - tau`` on the held ones, the torque
    their stops supply. Returns False when ``D_ff`` is not positive definite."""
    n = Q.shape[1]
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


@jit
def rates(plant, src, t, y, lock, dy, work):
    """``dy = d/dt [q; qd; W; W_f]`` at (t, y) (module docstring). Returns OK, or SINGULAR
    when D (with the held joints held) is not positive definite."""
    model, friction, speed, rubbing = plant
    fd_work, Q, QD, TAU, NET, QDD, V, F, _, lam, _, at = work
    n = Q.shape[1]
    held = False
    for j in range(n):
        Q[0, j] = y[j]
        QD[0, j] = y[n + j]
    if lock is not None:  # (None for runs in lanes, which hold no joint: not compiled there)
        for j in range(n):
            if lock[j] != 0.0:
                QD[0, j] = 0.0
                held = True
    if src[0] == TABLE and src[2].shape[0] == 1:  # a constant: no call
        values = src[2]
        for j in range(n):
            TAU[0, j] = values[0, j]
    else:  # NET: scratch until below
        source_torque(src, src[7], speed, t, Q, QD, TAU, V, NET, F)
    power, loss = 0.0, 0.0
    for j in range(n):
        tau_f = friction_torque(friction, j, speed, QD[0, j]) if rubbing else 0.0
        NET[0, j] = TAU[0, j] - tau_f
        power += QD[0, j] * TAU[0, j]
        loss += QD[0, j] * tau_f
    if lock is not None:
        if held and not held_dynamics(model, Q, QD, NET, F, lock, QDD, lam):
            return SINGULAR
    if not held:
        S, M, frames, D, L, zero, bias, rhs = fd_work
        first = np.int64(0)  # (not the literal 0: numba would compile the callees again)
        solved, P = dynamics.forward_row(
            model, Q, QD, NET, F, first, QDD, S, M, frames, D, L, zero, bias, rhs
        )
        if not solved:
            return SINGULAR
        at[0], at[1], at[2] = P
    for j in range(n):
        dy[j] = QD[0, j]
        dy[n + j] = QDD[0, j]
    dy[2 * n] = power
    dy[2 * n + 1] = loss
    return OK


# ----------------------------------------------------------------------------- one step
@jit
def dormand_prince(plant, src, tab, t, h, y, out, lock, work):
    """One Dormand-Prince 5(4) step (scipy's RK45 tableau ``tab = (A, B, C, E, P)``) from
    (t, y) with ``k[0] = f(t, y)`` already in the stages: ``out`` = the fifth-order
    solution, ``k[6] = f(t + h, out)``. Returns the status of the rates."""
    A, B, C = tab[0], tab[1], tab[2]
    k = work[8]
    m = y.shape[0]
    for s in range(1, 6):
        for i in range(m):
            acc = 0.0
            for j in range(s):
                acc += A[s, j] * k[j, i]
            out[i] = y[i] + h * acc
        status = rates(plant, src, t + C[s] * h, out, lock, k[s], work)
        if status != OK:
            return status
    for i in range(m):
        acc = 0.0
        for j in range(6):
            acc += B[j] * k[j, i]
        out[i] = y[i] + h * acc
    return rates(plant, src, t + h, out, lock, k[6], work)


@jit
def step(plant, src, method, tab, t, h, y, lock, out, work):
    """``out = y(t + h)`` by one step of the method from ``y = y(t)``: classic RK4 (four
    rates, weights 1/6, 1/3, 1/3, 1/6), semi-implicit (symplectic) Euler, ``qd += h qdd;
    q += h qd`` with the new qd, or Dormand-Prince's fifth-order solution (no error control:
    a step of a chosen length, for locating events). Returns the status of the rates."""
    k = work[8]
    m = y.shape[0]
    n = (m - 2) // 2
    if method == DORMAND_PRINCE or method == SEMI_IMPLICIT_EULER:
        status = rates(plant, src, t, y, lock, k[0], work)
        if status != OK:
            return status
        keep_start(plant[0], work)
        if method == DORMAND_PRINCE:
            return dormand_prince(plant, src, tab, t, h, y, out, lock, work)
        for i in range(m):
            out[i] = y[i] + h * k[0, i]
        for j in range(n):
            out[j] = y[j] + h * out[n + j]
        return OK
    for s in range(4):
        c = 0.0 if s == 0 else (0.5 if s < 3 else 1.0)
        if s == 0:
            for i in range(m):
                out[i] = y[i]
        else:
            for i in range(m):
                out[i] = y[i] + c * h * k[s - 1, i]
        status = rates(plant, src, t + c * h, out, lock, k[s], work)
        if status != OK:
            return status
        if s == 0:
            keep_start(plant[0], work)
    for i in range(m):
        out[i] = y[i] + h / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
    return OK


@jit(inline="always")
def any_held(lock):
    """Is any joint held at a limit (``lock[j] != 0``)?"""
    for j in range(lock.shape[0]):
        if lock[j] != 0.0:
            return True
    return False


@jit(inline="always")
def keep_start(model, work):
    """What a step's first stage leaves for the sample at its start: ``start = (tau, K,
    P)``, the stage's torque and, from its walk, the energies (``dynamics.walk_energies``;
    meaningless when a joint is held: the walk did not run, and ``run`` does not take
    them then)."""
    fd, QD, TAU, start, at = work[0], work[2], work[3], work[10], work[11]
    n = QD.shape[1]
    for j in range(n):
        start[j] = TAU[0, j]
    P = (at[0], at[1], at[2])
    start[n], start[n + 1] = dynamics.walk_energies(model, QD, np.int64(0), fd[3], fd[1], P)


@jit
def check_state(y, n, lock, limits, mode, max_speed):
    """``(status, joint)`` of a new state: BLOWUP (not finite, or a joint speed past
    ``max_speed``), LIMIT (a free joint past its limit, unless limits are ignored), OK."""
    for j in range(2 * n):
        if not math.isfinite(y[j]):
            return BLOWUP, j % n
    for j in range(n):
        if abs(y[n + j]) > max_speed:
            return BLOWUP, j
    if mode != IGNORE:
        for j in range(n):
            if lock[j] == 0.0 and (y[j] < limits[j, 0] or y[j] > limits[j, 1]):
                return LIMIT, j
    return OK, -1


@jit
def release(plant, src, t, y, lock, work):
    """Let go of the held joints whose stop would have to pull (``lock[j] lam[j] > 0``):
    they move away from the limit from here. Returns the first joint let go, or -1."""
    n = lock.shape[0]
    if rates(plant, src, t, y, lock, work[8][0], work) != OK:
        return -1
    lam = work[9]
    first = -1
    for j in range(n):
        if lock[j] * lam[j] > 0.0:
            lock[j] = 0.0
            first = j if first < 0 else first
    return first


# ------------------------------------------------------------------------------- a run
@jit(nogil=True)
def run(plant, src, method, tab, limits, mode, max_speed, grid, stride, Y, LOCK, K, until, OUT,
        INFO):  # fmt: skip
    """Advance every member b (rows of Y, LOCK, K, OUT, INFO) from step ``K[b]`` (state
    ``Y[b]``) to step ``until`` of the time grid ``grid = (h, duration, steps)`` (step k at
    ``t_k = k h``, the last at ``duration``), writing the start (at step 0) and the state
    after each step k with ``k % stride == 0`` or ``k == steps`` into ``OUT[b, sample(k),
    :2n + 2]`` (and, when
    OUT has 2n more columns, the sample's qdd and tau after them, from the first stage of
    the step that leaves it; with two more, the sample's K and P from the same stage, unless
    a joint is held: NaN then). A sample's first qdd and its K are NaN until that step has
    run (``unfilled``: the caller fills the samples no step leaves). A member stops early
    at a step whose status is not OK (its state and K stay before that step), or after
    letting a held joint go (RELEASED, before the step), and records ``INFO[b] = (status,
    step, joint)``. Returns -1 for arrays that do not fit, else 0."""
    h, duration, steps = grid
    B, m = Y.shape
    n = (m - 2) // 2
    if n < 1 or LOCK.shape[0] != B or LOCK.shape[1] != n or OUT.shape[0] != B:
        return -1
    if not out_fits(OUT, m, n) or K.shape[0] != B or INFO.shape[0] != B or INFO.shape[1] != 3:
        return -1
    wide = OUT.shape[2] >= m + 2 * n  # room for each sample's qdd and tau
    energies = OUT.shape[2] == m + 2 * n + 2  # and its K and P
    work = work_arrays(Y, n)
    start = work[10]
    y_next = np.empty(m)
    for b in range(B):
        y, lock = Y[b], LOCK[b]
        INFO[b, 0], INFO[b, 1], INFO[b, 2] = OK, -1, -1
        k = int(K[b])
        if k == 0:  # the start is sample 0
            for i in range(m):
                OUT[b, 0, i] = y[i]
            unfilled(OUT, b, 0, m, n)
        while k < until:
            t = k * h
            t_next = duration if k + 1 >= steps else (k + 1) * h
            held = any_held(lock)
            if held:
                let_go = release(plant, src, t, y, lock, work)
                if let_go >= 0:
                    INFO[b, 0], INFO[b, 1], INFO[b, 2] = RELEASED, k, let_go
                    break
            status = step(plant, src, method, tab, t, t_next - t, y, lock, y_next, work)
            if status == OK and wide and k % stride == 0:  # the sample at step k: qdd, tau
                r = k // stride
                for j in range(n):
                    OUT[b, r, m + j] = work[8][0, n + j]
                    OUT[b, r, m + n + j] = start[j]
                if energies:  # and K, P (from the walk, which a held joint skips)
                    OUT[b, r, m + 2 * n] = np.nan if held else start[n]
                    OUT[b, r, m + 2 * n + 1] = np.nan if held else start[n + 1]
            joint = -1
            if status == OK:
                status, joint = check_state(y_next, n, lock, limits, mode, max_speed)
            if status != OK:
                INFO[b, 0], INFO[b, 1], INFO[b, 2] = status, k, joint
                break
            for i in range(m):
                y[i] = y_next[i]
            k += 1
            if k % stride == 0 or k == steps:
                r = k // stride if k % stride == 0 else k // stride + 1
                for i in range(m):
                    OUT[b, r, i] = y[i]
                unfilled(OUT, b, r, m, n)
        K[b] = k
    return 0


@jit(inline="always")
def unfilled(OUT, b, r, m, n):
    """Mark sample r of member b as waiting for the step that leaves it: NaN in its first
    qdd and its K, where OUT has them (``run``)."""
    if OUT.shape[2] >= m + 2 * n:
        OUT[b, r, m] = np.nan
    if OUT.shape[2] == m + 2 * n + 2:
        OUT[b, r, m + 2 * n] = np.nan


@jit(inline="always")
def out_fits(OUT, m, n):
    """A run's samples ``OUT (B, k, w)`` hold the state (``w = m``), and qdd and tau (``m +
    2n``), and K and P (``m + 2n + 2``)."""
    return OUT.shape[2] == m or OUT.shape[2] == m + 2 * n or OUT.shape[2] == m + 2 * n + 2


@jit(nogil=True)
def run_blocks(plant, src, method, tab, limits, mode, max_speed, grid, stride, Y, LOCK, K, until,
               OUT, INFO):  # fmt: skip
    """``run``, with the members in blocks of LANES stepped together in lanes
    (armkit._kernels.lanes) while nothing happens in any of them: a block whose members
    are at one step and hold no joint, with RK4 or semi-implicit Euler and a table or PD
    torque, goes in lanes until a step is not OK in some lane (an event, a blow-up, a
    singular D); ``run`` then takes every member on from where it is. The steps are the
    same code, so each member gets the bits ``run`` alone gives it."""
    h, duration, steps = grid
    B, m = Y.shape
    n = (m - 2) // 2
    fixed = method == RK4 or method == SEMI_IMPLICIT_EULER
    lanes_fit = fixed and (src[0] == TABLE or src[0] == PD)
    if n < 1 or LOCK.shape[0] != B or LOCK.shape[1] != n or OUT.shape[0] != B or not lanes_fit:
        return run(plant, src, method, tab, limits, mode, max_speed, grid, stride, Y, LOCK, K,
                   until, OUT, INFO)  # fmt: skip
    if not out_fits(OUT, m, n) or K.shape[0] != B:
        return -1
    wide = OUT.shape[2] >= m + 2 * n
    energies = OUT.shape[2] == m + 2 * n + 2
    y, y_next, one = np.empty((m, LANES)), np.empty((m, LANES)), np.empty(m)
    y_l, y_next_l = lane_array(y), lane_array(y_next)
    work = work_arrays(y_l, n)
    stages, start = work[8].data, work[10].data  # (7, m, LANES), (n + 2, LANES)
    free = np.zeros(n)  # no joint held
    # the source without its model (a table or PD needs none): what needs it is not compiled
    lane_src = (src[0], src[1], src[2], src[3], src[4], src[5], src[6], None, src[8])
    for b in range(0, B - B % LANES, LANES):
        together = True
        for lane in range(LANES):
            together = together and K[b + lane] == K[b] and not any_held(LOCK[b + lane])
        if not together:
            continue
        for i in range(m):
            for lane in range(LANES):
                y[i, lane] = Y[b + lane, i]
        k = int(K[b])
        if k == 0:  # the start is sample 0
            for lane in range(LANES):
                for i in range(m):
                    OUT[b + lane, 0, i] = y[i, lane]
                unfilled(OUT, b + lane, 0, m, n)
        while k < until:
            t = k * h
            t_next = duration if k + 1 >= steps else (k + 1) * h
            if step(plant, lane_src, method, tab, t, t_next - t, y_l, None, y_next_l, work) != OK:
                break
            fine = True
            for lane in range(LANES):
                for i in range(m):
                    one[i] = y_next[i, lane]
                fine = fine and check_state(one, n, free, limits, mode, max_speed)[0] == OK
            if not fine:
                break
            if wide and k % stride == 0:  # the sample at step k: qdd, tau (and K, P)
                r = k // stride
                for lane in range(LANES):
                    for j in range(n):
                        OUT[b + lane, r, m + j] = stages[0, n + j, lane]
                        OUT[b + lane, r, m + n + j] = start[j, lane]
                    if energies:
                        OUT[b + lane, r, m + 2 * n] = start[n, lane]
                        OUT[b + lane, r, m + 2 * n + 1] = start[n + 1, lane]
            for i in range(m):
                for lane in range(LANES):
                    y[i, lane] = y_next[i, lane]
            k += 1
            if k % stride == 0 or k == steps:
                r = k // stride if k % stride == 0 else k // stride + 1
                for lane in range(LANES):
                    for i in range(m):
                        OUT[b + lane, r, i] = y[i, lane]
                    unfilled(OUT, b + lane, r, m, n)
        for lane in range(LANES):
            for i in range(m):
                Y[b + lane, i] = y[i, lane]
            K[b + lane] = k
    return run(plant, src, method, tab, limits, mode, max_speed, grid, stride, Y, LOCK, K, until,
               OUT, INFO)  # fmt: skip


@jit(nogil=True)
def step_entry(plant, src, method, tab, t, h, y, lock, out):
    """One step from Python (events, and runs whose torque comes from Python): ``out =
    y(t + h)``; returns the status."""
    n = (y.shape[0] - 2) // 2
    return step(plant, src, method, tab, t, h, y, lock, out, work_arrays(y, n))


@jit(nogil=True)
def rates_entry(plant, src, t, y, lock, dy, lam):
    """``dy`` at (t, y) from Python (the adaptive solvers' right-hand side); ``lam`` gets the
    torques of the held joints' stops. Returns the status."""
    n = (y.shape[0] - 2) // 2
    work = work_arrays(y, n)
    status = rates(plant, src, t, y, lock, dy, work)
    for j in range(n):
        lam[j] = work[9][j]
    return status


@jit(nogil=True)
def sample_rates(plant, src, T, Y, LOCK, QDD, TAU):
    """At the samples (rows of ``T (N, 1)``, ``Y (N, 2n + 2)``, ``LOCK (N, n)``): ``QDD`` and
    the source's ``TAU`` (N, n); a row whose D is singular gets NaN in QDD. Returns 0."""
    N, m = Y.shape
    n = (m - 2) // 2
    work = work_arrays(Y, n)
    dy = np.empty(m)
    for b in range(N):
        ok = rates(plant, src, T[b, 0], Y[b], LOCK[b], dy, work) == OK
        for j in range(n):
            QDD[b, j] = dy[n + j] if ok else np.nan
            TAU[b, j] = work[3][0, j]
    return 0


# ------------------------------------------------------------------------ adaptive RK45
@jit
def rms(x, scale):
    """``sqrt(mean((x / scale)^2))``, scipy's error norm."""
    acc = 0.0
    for i in range(x.shape[0]):
        acc += (x[i] / scale[i]) ** 2
    return math.sqrt(acc / x.shape[0])


@jit
def initial_step(plant, src, t, y, f, duration, rtol, atol, lock, work):
    """scipy's ``select_initial_step`` for an error of order 4 (Hairer, Norsett and Wanner,
    II.4)."""
    m = y.shape[0]
    length = abs(duration - t)
    if length == 0.0:
        return 0.0
    scale, y1 = np.empty(m), np.empty(m)
    for i in range(m):
        scale[i] = atol + abs(y[i]) * rtol
    d0, d1 = rms(y, scale), rms(f, scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, length)
    for i in range(m):
        y1[i] = y[i] + h0 * f[i]
    f1 = work[8][1]
    if rates(plant, src, t + h0, y1, lock, f1, work) != OK:
        return h0
    for i in range(m):
        y1[i] = f1[i] - f[i]
    d2 = rms(y1, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    return min(100.0 * h0, h1, length)


@jit(nogil=True)
def adaptive_run(plant, src, tab, limits, mode, max_speed, tol, T, Y, LOCK, STATE, FS, NEXT,
                 budget, OUT, INFO):  # fmt: skip
    """scipy's RK45 (Dormand-Prince 5(4), its step-size control and quartic dense output),
    compiled: for every member b (rows of Y, LOCK, STATE, FS, NEXT, OUT, INFO) from time
    ``STATE[b, 0]`` (state ``Y[b]``, rate ``FS[b]``; step length ``STATE[b, 1]``, 0 to start
    afresh as a new solver does) up to ``tol = (duration, rtol, atol)``'s duration, at most
    ``budget`` steps this call (``STATE[b, 3]`` counts them all). Samples: the dense output
    at each time of ``T`` passed (``OUT[b, NEXT[b]]``), or every step's end when ``T`` is
    empty (FULL when OUT is full). Stops early as ``run`` does (``INFO[b] = (status, -1,
    joint)``; a LIMIT or BLOWUP leaves the state before the step and ``STATE[b, 2]`` = the
    end of the step that crossed); TOO_SMALL when the step falls below scipy's minimum."""
    duration, rtol, atol = tol
    P, E = tab[4], tab[3]
    B_, m = Y.shape
    n = (m - 2) // 2
    work = work_arrays(Y, n)
    k = work[8]
    y_new, scale, Q = np.empty(m), np.empty(m), np.empty((m, 4))
    cap = OUT.shape[1]
    for b in range(B_):
        y, lock, f = Y[b], LOCK[b], FS[b]
        INFO[b, 0], INFO[b, 1], INFO[b, 2] = OK, -1, -1
        t, h_abs = STATE[b, 0], STATE[b, 1]
        taken = 0
        if t >= duration:
            continue
        if h_abs == 0.0:  # a fresh start: the rate here, and scipy's first step
            if any_held(lock):
                let_go = release(plant, src, t, y, lock, work)
                if let_go >= 0:
                    INFO[b, 0], INFO[b, 2] = RELEASED, let_go
                    continue
            if rates(plant, src, t, y, lock, f, work) != OK:
                INFO[b, 0] = SINGULAR
                continue
            h_abs = initial_step(plant, src, t, y, f, duration, rtol, atol, lock, work)
        while t < duration and taken < budget:
            min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
            h_abs = max(h_abs, min_step)
            accepted, rejected = False, False
            status = OK
            h, t_new = 0.0, t
            while not accepted:
                if h_abs < min_step:
                    status = TOO_SMALL
                    break
                t_new = min(t + h_abs, duration)
                h = t_new - t
                h_abs = abs(h)
                for i in range(m):
                    k[0, i] = f[i]
                status = dormand_prince(plant, src, tab, t, h, y, y_new, lock, work)
                if status != OK:
                    break
                for i in range(m):
                    scale[i] = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                err = 0.0
                for i in range(m):
                    e = 0.0
                    for j in range(7):
                        e += k[j, i] * E[j]
                    err += (e * h / scale[i]) ** 2
                err = math.sqrt(err / m)
                if err < 1.0:
                    factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err**-0.2)
                    if rejected:
                        factor = min(1.0, factor)
                    h_abs *= factor
                    accepted = True
                else:
                    shrink = SAFETY * err**-0.2 if math.isfinite(err) else MIN_FACTOR
                    h_abs *= max(MIN_FACTOR, shrink)
                    rejected = True
            joint = -1
            if status == OK:
                status, joint = check_state(y_new, n, lock, limits, mode, max_speed)
            if status != OK:
                INFO[b, 0], INFO[b, 2] = status, joint
                STATE[b, 2] = t_new
                break
            # samples in (t, t_new]: scipy's quartic dense output, Q = K^T P. The step ends
            # at t_new itself (the duration for the last one), as scipy's does, not at t + h,
            # which can round past it
            t_end = t_new
            if T.shape[0] == 0:
                r = int(NEXT[b])
                if r >= cap:
                    INFO[b, 0] = FULL
                    break
                OUT[b, r, 0] = t_end
                for i in range(m):
                    OUT[b, r, 1 + i] = y_new[i]
                NEXT[b] = r + 1
            else:
                if NEXT[b] < T.shape[0] and T[int(NEXT[b])] <= t_end:
                    for i in range(m):
                        for c in range(4):
                            acc = 0.0
                            for j in range(7):
                                acc += k[j, i] * P[j, c]
                            Q[i, c] = acc
                while NEXT[b] < T.shape[0] and T[int(NEXT[b])] <= t_end:
                    r = int(NEXT[b])
                    OUT[b, r, 0] = T[r]
                    if T[r] == t_end:
                        for i in range(m):
                            OUT[b, r, 1 + i] = y_new[i]
                    else:
                        x = (T[r] - t) / h
                        for i in range(m):
                            p, acc = x, 0.0
                            for c in range(4):
                                acc += Q[i, c] * p
                                p *= x
                            OUT[b, r, 1 + i] = y[i] + h * acc
                    NEXT[b] = r + 1
            for i in range(m):
                y[i] = y_new[i]
                f[i] = k[6, i]
            t = t_end
            taken += 1
            if any_held(lock) and t < duration:
                let_go = release(plant, src, t, y, lock, work)
                if let_go >= 0:
                    INFO[b, 0], INFO[b, 2] = RELEASED, let_go
                    h_abs = 0.0
                    break
        STATE[b, 0], STATE[b, 1] = t, h_abs
        STATE[b, 3] += taken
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
