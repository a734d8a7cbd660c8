"""What a run meets on its way, and the words for it: a free joint crossing its limit
(located, then stopped there or held by an inelastic impact), a held joint let go, a
blow-up, a singular D, a budget spent. The compiled loops stop at such a step and hand it
here (:class:`Limits`); the Python torque's and scipy's runs call the same pieces."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..trajectory import BLEW_UP, COMPLETED, FAILED, LIMIT_STOP, STEP_BUDGET, TIME_BUDGET, Event

if TYPE_CHECKING:
    from .inputs import Plan
    from .sources import System

Array = NDArray[np.float64]


class Stop(Exception):
    """A run ends here: its status, the time and the message."""

    def __init__(self, status: str, t: float, message: str) -> None:
        super().__init__(message)
        self.status, self.t, self.message = status, t, message


class Record:
    """What one run (one member of a batch) met: how it ended, its steps and events, and a
    final sample off the output's grid (a stop between two samples) not yet in the output."""

    def __init__(self) -> None:
        self.status = COMPLETED
        self.message = ""
        self.steps = 0
        self.extra: tuple[float, Array] | None = None
        self.events: list[Event] = []

    def end(self, stop: Stop) -> None:
        self.status, self.message = stop.status, stop.message

    def out_of_steps(self, max_steps: int, t: float) -> None:
        self.status = STEP_BUDGET
        self.message = (
            f"ran out of its step budget (max_steps={max_steps}) at t = {t:.6g} s; the problem "
            "may be stiff (Coulomb friction, stiff gains): try method='Radau' or 'LSODA', a "
            "larger coulomb_speed, or raise max_steps"
        )


def singular_message(t: float, q: Array) -> str:
    return (
        f"D(q) is not positive definite at t = {t:.6g} s (q = {np.round(q, 6).tolist()}): a joint "
        "moves no inertia there; the run stops"
    )


def blew_up(t0: float, t1: float, why: str) -> Stop:
    return Stop(BLEW_UP, t0, f"blew up between t = {t0:.6g} and {t1:.6g} s: {why}")


class Budget:
    """The call's wall-clock budget and Ctrl-C (``cancelled``: set by the thread that met
    it), shared by the threads of a batch."""

    def __init__(self, deadline: float) -> None:
        self.deadline = deadline
        self.cancelled = False

    def spent(self, record: Record, t: float) -> bool:
        """True (and the record's status set) when the time budget or Ctrl-C ends the run."""
        if self.cancelled:
            record.status = "interrupted"
            return True
        if time.perf_counter() > self.deadline:
            record.status = TIME_BUDGET
            record.message = (
                f"ran out of its time budget (max_time) at t = {t:.6g} s; raise max_time, or "
                "integrate with larger steps"
            )
            return True
        return False


class Limits:
    """The joint limits and the speed bound of a call, and what a run does at a limit."""

    def __init__(self, system: System, plan: Plan) -> None:
        self.system, self.n = system, system.n
        self.limits = plan.limits
        self.mode, self.max_speed = plan.joint_limits, plan.max_speed
        self.cols = system.cols

    # ------------------------------------------------------------------ state checks
    def outside(self, y: Array, lock: Array) -> Array:
        """The free joints past a limit in state y (indices)."""
        if self.mode == "ignore":
            return np.zeros(0, dtype=int)
        q = self.q(y)
        bad = (lock == 0) & ((q < self.limits[:, 0]) | (q > self.limits[:, 1]))
        return np.flatnonzero(bad)

    def q(self, y: Array) -> Array:
        return y[self.cols.q : self.cols.q + self.n]

    def qd(self, y: Array) -> Array:
        return y[self.cols.qd : self.cols.qd + self.n]

    def blown(self, y: Array) -> str | None:
        """Why state y counts as a blow-up, or None."""
        q, qd = self.q(y), self.qd(y)
        if not (np.isfinite(q).all() and np.isfinite(qd).all()):
            return "the state is no longer finite"
        if np.abs(qd).max() > self.max_speed:
            j = int(np.argmax(np.abs(qd)))
            speed = f"{qd[j]:.3g} (rad/s or m/s)"
            return f"joint {j + 1} moves at {speed}, past max_speed={self.max_speed:g}"
        return None

    def side(self, j: int, y: Array) -> tuple[str, float, float]:
        """``(name, sign, limit)`` of the limit joint j is at or past."""
        upper = y[self.cols.q + j] > 0.5 * (self.limits[j, 0] + self.limits[j, 1])
        return ("upper", 1.0, self.limits[j, 1]) if upper else ("lower", -1.0, self.limits[j, 0])

    # ------------------------------------------------------------------ what happens there
    def stop_at(self, record: Record, t: float, y: Array, joints: Array, member: int) -> Array:
        """``joint_limits="stop"``: the state with ``joints`` put on the limits they reached,
        recorded (events, status, message, the final sample) as the run's end."""
        y = y.copy()
        for j in joints:
            name, _, lim = self.side(int(j), y)
            y[self.cols.q + j] = lim
            record.events.append(Event(t, int(j) + 1, "stopped", name, member))
        record.status = LIMIT_STOP
        names = ", ".join(
            f"joint {e.joint} at its {e.side} limit" for e in record.events[-len(joints) :]
        )
        record.message = f"stopped at t = {t:.6g} s: {names} (joint_limits='stop')"
        record.extra = (t, y)
        return y

    def impact(self, record: Record, t: float, y: Array, lock: Array, member: int,
               joints: Array) -> Array:  # fmt: skip
        """Hold ``joints`` at the limits they reached: an inelastic impact, the impulse on the
        held joints that brings their speeds to zero (``qd+ = qd- + D^-1 E L``), its energy
        added to what was dissipated; returns the new state (lock updated)."""
        c = self.cols
        y = y.copy()
        for j in joints:
            name, sign, lim = self.side(int(j), y)
            y[c.q + j] = lim
            lock[j] = sign
        held = np.flatnonzero(lock != 0)
        D = self.system.mass_matrix(self.q(y))
        qd = self.qd(y).copy()
        K_before = 0.5 * qd @ D @ qd
        Dinv_E = np.linalg.solve(D, np.eye(self.n)[:, held])  # (n, h)
        impulse = np.linalg.solve(Dinv_E[held], -qd[held])
        qd_after = qd + Dinv_E @ impulse
        qd_after[held] = 0.0
        loss = max(0.0, float(K_before - 0.5 * qd_after @ D @ qd_after))
        y[c.qd : c.qd + self.n] = qd_after
        y[c.dissipated] += loss
        for j in joints:
            name, _, _ = self.side(int(j), y)
            record.events.append(Event(t, int(j) + 1, "held", name, member, loss / len(joints)))
        return y

    def released(self, record: Record, t: float, y: Array, joint: int, member: int) -> None:
        """Record that the kernel let ``joint`` go at t."""
        side = "upper" if y[self.cols.q + joint] > 0.5 * self.limits[joint].sum() else "lower"
        record.events.append(Event(t, joint + 1, "released", side, member))

    def cross(self, record: Record, member: int, t_a: float, t_b: float, y: Array,
              lock: Array) -> tuple[Array, bool, list[Any]]:  # fmt: skip
        """Advance from t_a to t_b when the step crossed a limit: locate the crossing by
        bisection on the step's length, then stop there or hold the joint and go on. Returns
        ``(state at t_b or where it stopped, stopped, anchors)``, the anchors the known
        states ``(t, y, lock)`` within the step (for samples inside it)."""
        step = self.system.step
        anchors = [(t_a, y.copy(), lock.copy())]
        for _ in range(4 * self.n + 4):
            y_b = step(t_a, t_b - t_a, y, lock)
            why = self.blown(y_b)
            if why is not None:
                raise blew_up(t_a, t_b, why)
            if not len(self.outside(y_b, lock)):
                return y_b, False, anchors
            lo, hi, y_hi = 0.0, t_b - t_a, y_b
            for _ in range(200):
                if hi - lo <= 4e-16 * max(1.0, abs(t_a) + hi):
                    break
                mid = 0.5 * (lo + hi)
                y_m = step(t_a, mid, y, lock)
                if len(self.outside(y_m, lock)):
                    hi, y_hi = mid, y_m
                else:
                    lo = mid
            t_star = t_a + hi
            joints = self.outside(y_hi, lock)
            if self.mode == "stop":
                return self.stop_at(record, t_star, y_hi, joints, member), True, anchors
            y = self.impact(record, t_star, y_hi, lock, member, joints)
            t_a = t_star
            anchors.append((t_a, y.copy(), lock.copy()))
        raise Stop(FAILED, t_a, f"more than {4 * self.n + 4} joint-limit events in one step at "
                               f"t = {t_a:.6g} s")  # fmt: skip
