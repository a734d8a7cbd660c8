"""What crosses between :func:`armkit.simulate`'s Python (armkit.simulation) and its
compiled integrators (armkit._kernels.integrate), written down once, here, as
``armkit._packed`` writes down the packed robot's layout. The kernels and the Python both
import it; a test (tests/test_simulate_layout.py) fails if a code or an offset is written
anywhere else.

- Codes: :class:`TorqueLaw` (how the torque source makes tau), :class:`Method` (the
  integrator), :class:`LimitMode` (what a joint at its limit does), :class:`Status` (how a
  step, or a segment of a run, ended).
- What a call passes: :class:`Plant` (the robot as the integrator sees it),
  :class:`Source` (the torque source), :class:`Integrator` (a method and its tableau),
  :class:`Guard` (the checks on a new state), :class:`Grid` (the fixed steps' time grid),
  :class:`Tolerance` (the adaptive steps'): named tuples. They cross into the kernels as
  plain tuples (:func:`plain`; numba's dispatcher types a tuple of arrays in a
  microsecond, a named tuple in 0.1-0.3 ms, which a call per stage would pay), and each
  entry kernel names them again at its top (``Plant(*plant)``).
- Where things are: :func:`columns` (a run's state ``y`` and a sample row of its output),
  and the records :data:`RUN_END` (how a member's segment ended) and :data:`RK45_STATE`
  (where a compiled RK45 run is).
- The one door for Python inside a compiled run (:func:`registered`, :func:`call`): a
  torque ``tau(t, q, qd)`` or a controller's target ``q_d(t)`` a user wrote in Python.

Adding a controller: a :class:`TorqueLaw` value here, its torque step in
``integrate.source_torque``, its class in armkit.controllers. Adding an output: a field of
:class:`Columns` and :func:`columns`, the kernel's write (``integrate.store_rates``) and
its read in armkit.simulation.result.
"""

from __future__ import annotations

import contextlib
import itertools
from collections.abc import Callable, Iterator
from enum import IntEnum
from typing import Any, NamedTuple

import numpy as np


# ---------------------------------------------------------------------------------- codes
class TorqueLaw(IntEnum):
    """How the compiled torque source turns the state into ``tau`` (``Source.kind``; a
    controller's ``kind``)."""

    TABLE = 0  # the table (times, values) alone: zero, a constant, samples, a Python tau
    PD = 1  # + Kp e + Kd ed
    PD_GRAVITY = 2  # + Kp e + Kd ed + g(q)
    COMPUTED_TORQUE = 3  # + D(q) (qdd_d + Kd ed + Kp e) + C qd + g + tau_f


class Method(IntEnum):
    """The integrator a step takes (``Integrator.method``)."""

    RK4 = 0
    SEMI_IMPLICIT_EULER = 1
    DORMAND_PRINCE = 2  # scipy's RK45 tableau

    @classmethod
    def of(cls, name: str) -> Method:
        """The code of a ``simulate(method=...)`` name that runs in the kernels."""
        return {"rk4": cls.RK4, "semi-implicit-euler": cls.SEMI_IMPLICIT_EULER}.get(
            name, cls.DORMAND_PRINCE
        )


class LimitMode(IntEnum):
    """``simulate(joint_limits=...)``: ``LimitMode[name.upper()]``."""

    IGNORE = 0
    STOP = 1
    CLAMP = 2


class Status(IntEnum):
    """How a step, or a run's segment, ended (the kernels never raise)."""

    OK = 0
    SINGULAR = 1  # D (with the held joints held) is not positive definite
    BLOWUP = 2  # a state that is not finite, or a joint speed past max_speed
    LIMIT = 3  # a free joint past its limit (the state stays before the step)
    RELEASED = 4  # a held joint let go (before the step)
    FULL = 5  # the output has no room for another sample
    TOO_SMALL = 6  # the adaptive step fell below the smallest allowed
    CALLBACK = 7  # a Python torque or target raised (the door below)


# ---------------------------------------------------------------------- what a call passes
class Plant(NamedTuple):
    """The robot as the integrator sees it."""

    model: np.ndarray  # the packed robot, its own friction off (the smoothed law replaces it)
    friction: np.ndarray  # (2, n): viscous and Coulomb coefficients
    speed: float  # the Coulomb term is coulomb tanh(qd / speed) (0: the bare sign)
    rubbing: bool  # some friction coefficient is not zero
    # True for a chain of _boundary.ARTICULATED_FROM joints or more (the articulated bodies),
    # else None: a type, so that the runs of an arm compile without that path (a third less)
    articulated: bool | None


class Source(NamedTuple):
    """The torque source: ``tau(t)`` from the table (linear between ``times``, held
    outside), plus for a controller's ``kind`` the control law on the error to the target
    ``q_d(t)``, a piecewise cubic (``coef[i, p, j]`` the power p of joint j from
    ``knots[i]``; at rest outside the knots), clipped to ``+-tau_max``."""

    kind: int  # TorqueLaw
    times: np.ndarray  # (k,)
    values: np.ndarray  # (k, n); one row: a constant
    gains: np.ndarray  # (2, n): Kp, Kd
    knots: np.ndarray  # (p + 1,)
    coef: np.ndarray  # (p, 4, n)
    tau_max: np.ndarray  # (n,)
    cmodel: Any  # the controller's packed model (friction off); None in lanes
    cfriction: np.ndarray  # (2, n): the controller's friction
    callback: Any  # the token of a Python torque or target (callbacks), -1: none; None in lanes


class Integrator(NamedTuple):
    """A method, and the tableau of an explicit Runge-Kutta method with its error and
    dense-output rows (scipy's RK45, for Dormand-Prince; zeros for the other methods)."""

    method: int  # Method
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    E: np.ndarray
    P: np.ndarray


class Guard(NamedTuple):
    """The checks on each new state."""

    limits: np.ndarray  # (n, 2): lower, upper
    mode: int  # LimitMode
    max_speed: float  # a joint speed past it is a blow-up


class Grid(NamedTuple):
    """The fixed steps: step k at ``t_k = k h``, the last (``steps``) at ``duration``; a
    sample every ``stride`` steps, and at the last."""

    h: float
    duration: float
    steps: int
    stride: int


class Tolerance(NamedTuple):
    duration: float
    rtol: float
    atol: float


def plain(*named: tuple) -> tuple[tuple, ...]:
    """The named tuples as plain tuples, for a kernel's arguments (their codes are ints,
    ``int(Status.OK)``: numba's dispatcher types an enum member slowly too)."""
    return tuple(map(tuple, named))


# -------------------------------------------------------------------------- where things are
class Columns(NamedTuple):
    """Where each quantity sits: in a run's state ``y = [q; qd; W; W_f]`` (``state``
    numbers: the joint values, velocities, the work of tau and the energy friction took),
    and in a sample row of a fixed-step run's output (``width`` numbers: the state, then
    qdd, tau, K and P). ``q``, ``qd``, ``qdd`` and ``tau`` start n numbers each."""

    q: int
    qd: int
    work: int
    dissipated: int
    state: int
    qdd: int
    tau: int
    kinetic: int
    potential: int
    width: int


def columns(n: int) -> Columns:
    """The :class:`Columns` of a robot of n joints (compiled as well: the kernels call it)."""
    state = 2 * n + 2
    return Columns(0, n, 2 * n, 2 * n + 1, state, state, state + n, state + 2 * n,
                   state + 2 * n + 1, state + 2 * n + 2)  # fmt: skip


def joints(state: int) -> int:
    """n, from the length of a run's state."""
    return (state - 2) // 2


#: How a member's segment of a run ended: its :class:`Status`, the step it was at (the
#: fixed-step runs) and the joint concerned (-1: none).
RUN_END = np.dtype([("status", np.int64), ("step", np.int64), ("joint", np.int64)])

#: Where a compiled RK45 run is: its time, its next step's length (0: start afresh, as a
#: new solver does), the end of the step that crossed a limit or blew up, the steps taken.
RK45_STATE = np.dtype([("t", np.float64), ("h", np.float64), ("t_end", np.float64),
                       ("steps", np.int64)])  # fmt: skip


# ------------------------------------------------------------ Python inside a compiled run
# The compiled integrators take a Python torque or target through one door: the torque
# source's ``callback`` is a token, and at every stage the kernel leaves compiled code (a
# numba ``objmode`` block in ``integrate.python_source``) to call :func:`call` with it, the
# stage's time and state. The entry registered under the token writes what it computed
# where the compiled law reads it (the source's table, or its target) and returns a
# Status: CALLBACK when the user's code raised, which ends the run; the runner then raises
# the error the entry kept. A token lives as long as its ``with registered(...)``.
Entry = Callable[[float, np.ndarray], int]

_live: dict[int, Entry] = {}
_tokens = itertools.count()


@contextlib.contextmanager
def registered(entry: Entry | None) -> Iterator[int]:
    """A token for ``entry`` while the block runs (-1, and nothing registered, for None)."""
    if entry is None:
        yield -1
        return
    token = next(_tokens)
    _live[token] = entry
    try:
        yield token
    finally:
        del _live[token]


def call(token: int, t: float, y: np.ndarray) -> int:
    """What the kernel runs at a stage: the entry of ``token`` at ``(t, y)``."""
    return _live[token](t, y)
