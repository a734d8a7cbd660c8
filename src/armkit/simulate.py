"""Simulation (notes §5): given q(0), qd(0) and tau(t) on [0, t_f], solve the n coupled ODEs
``D(q) qdd + C(q, qd) qd + g(q) = tau`` for q(t), qd(t) and qdd(t).

:func:`simulate` integrates the state ``[q; qd]`` with ``qdd`` from the forward-dynamics
kernel's steps (composed as ``armkit.forward_dynamics`` composes them), by one of

- scipy's adaptive solvers (``"RK45"``, ``"DOP853"``, ``"RK23"``, ``"Radau"``, ``"BDF"``,
  ``"LSODA"``): the classes ``scipy.integrate.solve_ivp`` runs, stepped here the way it
  steps them (samples from each step's dense output, events located on it by ``brentq``),
  so that a run can also stop on a budget, a joint limit or a blow-up and keep what it has;
- compiled fixed-step integrators (``"rk4"``, ``"semi-implicit-euler"``), which run whole
  in numba (no Python per step) when the torque is None, constant, sampled or a built-in
  controller, and B initial states in parallel.

The torque ``tau`` is None (zero), a constant ``(n,)``, samples ``(t_i, tau_i)`` (linear
between them), a callable ``tau(t, q, qd) -> (n,)`` or a controller (:class:`PD`,
:class:`PDGravity`, :class:`ComputedTorque`). It is what the joints' motors apply; the
robot's armature and friction act as in :func:`armkit.forward_dynamics`, with the Coulomb
term ``coulomb sign(qd)`` smoothed to ``coulomb tanh(qd / coulomb_speed)`` (an ODE with a
jump in it makes adaptive solvers crawl, and fixed steps chatter).

Alongside the motion the integration carries the work ``W = int qd . tau dt`` and the
energy friction takes, so the result checks itself: ``K + P - (W - W_f - W_stops)`` must
stay at its start value (:class:`EnergyBalance`).
"""

from __future__ import annotations

import time
from typing import Any

from numpy.typing import ArrayLike

from .controllers import PD, ComputedTorque, PDGravity
from .model import Robot
from .scale.hook import dask_input, simulate_blocks
from .simulation import inputs, result
from .simulation.progress import Progress
from .simulation.runners import CompiledRK45, FixedRun
from .simulation.scipy_run import ScipyRun
from .simulation.sources import System
from .trajectory import EnergyBalance, Event, SimulationWarning, StoppedEarlyWarning, Trajectory

__all__ = [
    "PD",
    "ComputedTorque",
    "EnergyBalance",
    "Event",
    "PDGravity",
    "SimulationWarning",
    "StoppedEarlyWarning",
    "Trajectory",
    "simulate",
]


# ------------------------------------------------------------------------------ simulate
# fmt: off
def simulate(robot: Robot, q0: ArrayLike, qd0: ArrayLike | None = None, *, duration: float,
             tau: Any = None, method: str = "RK45", dt: float | None = None,
             t_eval: ArrayLike | None = None, rtol: float = 1e-9, atol: float = 1e-9,
             substeps: int = 1, friction: bool = True, armature: bool = True,
             coulomb_speed: float = 1e-2, joint_limits: str = "stop", max_speed: float = 1e4,
             max_steps: int = 1_000_000, max_time: float | None = 300.0,
             energy_tol: float | None = None, progress: bool = True) -> Trajectory:
    # fmt: on
    """Solve the equations of motion ``D(q) qdd + C(q, qd) qd + g(q) = tau`` from ``q(0) =
    q0``, ``qd(0) = qd0`` over ``[0, duration]`` (notes §5).

    Args:
        robot: the manipulator (every link with inertial parameters).
        q0: initial joint values ``(n,)``, or ``(B, n)`` for a batch of B runs.
        qd0: initial joint velocities, shaped as q0 (default zero).
        duration: ``t_f`` > 0, s.
        tau: the joint torques (forces): None (zero), a constant ``(n,)``, samples
            ``(t_i (m,), tau_i (m, n))`` interpolated linearly (held outside), a callable
            ``tau(t, q, qd) -> (n,)`` (Python, called at every stage), or a controller
            (:class:`PD`, :class:`PDGravity`, :class:`ComputedTorque`).
        method: ``"RK45"``, ``"DOP853"``, ``"RK23"``, ``"Radau"``, ``"BDF"``, ``"LSODA"``
            (scipy's adaptive solvers, at ``rtol``, ``atol``), or the compiled fixed-step
            ``"rk4"`` and ``"semi-implicit-euler"`` (step ``dt / substeps``).
        dt: the output sample spacing, s (samples at 0, dt, 2 dt, ..., and ``duration``);
            for the fixed-step methods also their step (default 1 ms). Adaptive methods
            without dt or t_eval give their own steps (a batch: 1001 samples).
        t_eval: sample times for the adaptive methods, increasing in ``[0, duration]``
            (``duration`` is added when missing).
        rtol, atol: the adaptive solvers' tolerances.
        substeps: fixed-step methods: steps per sample.
        friction, armature: the robot's friction (viscous and Coulomb) and armature, as in
            :func:`armkit.forward_dynamics`; False leaves them out.
        coulomb_speed: the Coulomb term is ``coulomb tanh(qd / coulomb_speed)``: within a
            few ``coulomb_speed`` (rad/s, m/s) of rest it grows smoothly instead of jumping
            (0: the bare sign, which makes adaptive solvers crawl).
        joint_limits: what a joint reaching its limit (``Link.qlim``) does: ``"stop"`` the
            run there (the last sample at the event), ``"clamp"`` it (an inelastic stop:
            the joint is held at the limit until the dynamics pull it away), or
            ``"ignore"`` the limits.
        max_speed: a joint speed past it counts as a blow-up and stops the run.
        max_steps: the adaptive solvers' step budget per run (a stiff problem runs out of
            it and says so); the fixed-step methods refuse a grid of more steps.
        max_time: wall-clock budget in seconds for the whole call (None: none).
        energy_tol: the relative energy balance (or drift) the run must hold to count as
            ``ok`` (default: ``1e3 max(rtol, atol)`` for the adaptive solvers, 1e-4 for
            rk4, 1e-2 for semi-implicit Euler).
        progress: show a progress bar (tqdm, on stderr) for a run expected to take more
            than about 2 s.

    Returns:
        A :class:`Trajectory`. A run that blows up, meets a singular D or runs out of a
        budget stops there and keeps its samples; its ``status`` and ``message`` say why,
        and a :class:`SimulationWarning` is issued; a run stopped at a joint limit
        (``joint_limits="stop"``) before the duration issues a :class:`StoppedEarlyWarning`.

    Raises:
        InputError: wrong shapes or values; a callable that raises or returns the wrong
            shape or a non-finite value (the message gives t).
        ModelError: a link without inertial parameters.
    """
    if dask_input(q0, qd0, tau):  # runs on a Dask cluster (armkit.scale.simulation)
        return simulate_blocks(locals())
    started = time.perf_counter()
    plan = inputs.plan(
        robot, q0, qd0, started, duration=duration, method=method, dt=dt, t_eval=t_eval,
        rtol=rtol, atol=atol, substeps=substeps, friction=friction, armature=armature,
        coulomb_speed=coulomb_speed, joint_limits=joint_limits, max_speed=max_speed,
        max_steps=max_steps, max_time=max_time, energy_tol=energy_tol, progress=progress,
    )  # fmt: skip
    options = dict(friction=plan.friction, armature=plan.armature,
                   coulomb_speed=plan.coulomb_speed)  # fmt: skip
    with System(robot, tau, method=plan.method, **options) as system, \
            Progress(plan.progress, "simulate") as bar:  # fmt: skip
        runner = runner_for(plan, system)(system, plan, bar)
        samples = runner.run()
        return result.trajectory(system, plan, samples, time.perf_counter() - started)


def runner_for(plan: inputs.Plan, system: System) -> type:
    """The fixed-step loop, the compiled RK45 (a compiled torque), or scipy's solver."""
    if plan.fixed:
        return FixedRun
    return CompiledRK45 if plan.method == "RK45" and system.compiled else ScipyRun
