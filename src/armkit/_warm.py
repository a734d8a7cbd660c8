"""Compile every kernel now, on every core: ``armkit warm`` (and ``make demo``, ``make test``).

numba compiles a kernel the first time it is called and caches it on disk; a fresh install
would otherwise pay that at the first call of each function, one after the other, on one
core. Here each task calls one group of public functions on a small robot, so that their
kernels compile (or load, when already cached), and the tasks run in separate processes,
as many as there are CPUs: numba compiles one function at a time per process.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from queue import Empty
from typing import Any

import numpy as np

from ._boundary import ARTICULATED_FROM


def _robot() -> Any:
    from .files import load

    return load("puma560")


def _kinematics() -> None:
    import armkit

    r = _robot()
    q, Q = r.random_q(seed=0), r.random_q(2, seed=1)
    for args in ((q,), (Q,)):
        armkit.fk(*(r, *args))
        armkit.fk_all(*(r, *args))
        armkit.jacobian(*(r, *args))
    armkit.jacobian(r, Q, link=2, point=[0.1, 0, 0], frame="local")
    armkit.jacobian_numeric(r, q)


#: Batches of two rows (one at a time) and of 8 (the dynamics kernels' blocks, lanes.LANES).
_BATCHES = tuple(np.random.default_rng(k).uniform(-1.0, 1.0, (k, 6)) for k in (2, 8))


def _statics() -> None:
    import armkit

    r = _robot()
    q, Q, F = r.random_q(seed=0), r.random_q(2, seed=1), np.ones(6)
    for x in (q, Q):
        armkit.gravity_torques(r, x)
        armkit.joint_torques(r, x, F)
    armkit.wrench_from_torques(r, q, np.ones(r.n))


def _velocity() -> None:
    import armkit

    r = _robot()
    q, Q = r.random_q(seed=0), r.random_q(2, seed=1)
    J = armkit.jacobian(r, q)
    armkit.solve_velocity(J, np.ones(6))
    armkit.solve_velocity(armkit.jacobian(r, Q), np.ones(6))
    armkit.singularity(r, q)


def _ik() -> None:
    import armkit

    r = _robot()
    q = r.random_q(seed=0)
    armkit.ik(r, armkit.fk(r, q))
    armkit.resolved_rate(r, q, xdot=[0.01, 0, 0, 0, 0, 0], duration=0.02)


def _dynamics(*calls: str) -> Callable[[], None]:
    """A task: each of the dynamics functions ``calls`` (names in armkit) on one
    configuration and on each of ``_BATCHES``, with joint rates (and a third array) of ones
    where they take them."""

    def task() -> None:
        import inspect

        import armkit

        r = _robot()
        ones = np.ones(r.n)
        for x in (r.random_q(seed=0), *_BATCHES):
            for name in calls:
                f = getattr(armkit, name)
                arrays = [p for p in inspect.signature(f).parameters if p in ("qd", "qdd", "tau")]
                f(r, x, *[ones] * len(arrays))

    return task


_energy_and_mass = _dynamics("kinetic_energy", "potential_energy", "mass_matrix")
_coriolis = _dynamics("coriolis_matrix", "christoffel")
_newton_euler = _dynamics("inverse_dynamics", "forward_dynamics")
_batched_derivatives = _dynamics("inverse_dynamics_derivatives", "forward_dynamics_derivatives",
                                 "jacobian_derivative")  # fmt: skip


def _derivatives() -> None:
    """The derivatives of the dynamics and dJ/dt (one and batches), and a linear model."""
    import armkit

    _batched_derivatives()
    r = _robot()
    armkit.linearize(r, list(r.random_q(seed=0)))  # (a list: its general path)


def _simulate_fixed() -> None:
    import armkit

    r = _robot()
    q = r.random_q(seed=0)
    for x in (q, r.random_q(8, seed=1)):  # one run, and a block of runs in lanes
        for method in ("rk4", "semi-implicit-euler"):
            armkit.simulate(r, x, duration=0.002, method=method, dt=1e-3, progress=False)


def _chain() -> Any:
    """A chain of ``ARTICULATED_FROM`` joints (the shortest that takes that path)."""
    import armkit

    n = ARTICULATED_FROM
    link = dict(joint="revolute", a=0.1, alpha=0.5, d=0.0, theta=0.0, mass=1.0,
                com=[0.05, 0.0, 0.0], inertia=np.eye(3) * 1e-2)  # fmt: skip
    return armkit.Robot.from_dh([link] * n, convention="standard", name="chain")


def _long_chains() -> None:
    """Forward dynamics of a chain long enough for the articulated-body algorithm
    (``armkit._kernels.aba``): one configuration, a batch one at a time, one in lanes."""
    import armkit

    r = _chain()
    n = r.n
    for Q in (r.random_q(seed=0), r.random_q(2, seed=1), r.random_q(8, seed=2)):
        armkit.forward_dynamics(r, Q, np.ones(n), np.ones(n))


def _simulate_adaptive() -> None:
    import armkit

    r = _robot()
    armkit.simulate(r, r.random_q(seed=0), duration=0.002, method="RK45", progress=False)


def _single_calls() -> None:
    """Every single-call entry (a kernel's cfunc, and the kernel for one configuration): a
    new kernel's entry is compiled here without a task of its own."""
    from ._dispatch import kernels

    for name in kernels().entry.declared():
        kernels().entry.compiled(name)


def _simulate_long_chain() -> None:
    """A run of a chain long enough for the articulated-body algorithm: the integrators
    compiled with that path (an arm's runs are compiled without it)."""
    import armkit

    r = _chain()
    armkit.simulate(r, r.random_q(seed=0), duration=0.002, method="rk4", dt=1e-3, progress=False)


# The tasks, in two lanes of about equal length (a cold compile on the development machine,
# one process per lane: 131 s and 126 s, 2026-12-22). A lane runs in one process, so a task
# reuses what the tasks before it compiled: the simulations come after the batched dynamics
# they are built on (the block kernels in lanes), rather than compiling the same kernels at
# the same time in two processes.
LANES: tuple[tuple[str, ...], ...] = (
    ("newton_euler", "simulate (rk4)", "derivatives", "single calls"),
    (
        "energy_and_mass",
        "kinematics",
        "statics",
        "ik",
        "coriolis",
        "velocity",
        "simulate (RK45)",
        "long chains",
        "simulate (long chain)",
    ),
)
#: What ``armkit demo`` runs (``armkit warm --tour``, which make demo runs): the rest
#: compiles at its first use, or with ``armkit warm``.
TOUR = ("newton_euler", "simulate (rk4)", "energy_and_mass", "kinematics", "statics", "ik",
        "coriolis", "velocity", "simulate (RK45)")  # fmt: skip
TASKS: dict[str, Callable[[], None]] = {
    "energy_and_mass": _energy_and_mass,
    "newton_euler": _newton_euler,
    "simulate (rk4)": _simulate_fixed,
    "simulate (RK45)": _simulate_adaptive,
    "long chains": _long_chains,
    "simulate (long chain)": _simulate_long_chain,
    "kinematics": _kinematics,
    "statics": _statics,
    "ik": _ik,
    "velocity": _velocity,
    "coriolis": _coriolis,
    "derivatives": _derivatives,
    "single calls": _single_calls,
}


_progress: Any = None  # a worker's queue for a line per finished task


def _worker(queue: Any) -> None:
    global _progress
    _progress = queue


def _run(names: tuple[str, ...]) -> None:
    from ._dispatch import quiet

    with quiet():  # warm says what it compiles itself (and leaves ARMKIT_QUIET as it was)
        for name in names:
            t = time.perf_counter()
            TASKS[name]()
            if _progress is not None:
                _progress.put((name, time.perf_counter() - t))


def warm(
    jobs: int | None = None,
    say: Callable[[str], None] | None = None,
    tasks: tuple[str, ...] | None = None,
) -> float:
    """Compile (or load) every kernel, or the kernels of ``tasks`` (names in ``TASKS``; the
    tour's: ``TOUR``), the lanes in up to ``jobs`` processes at once (default: the CPUs this
    process may use). Returns the wall time in seconds; ``say`` gets a line per task as it
    finishes."""
    from ._batch import threads

    global _progress
    wanted = tuple(TASKS) if tasks is None else tasks
    unknown = [t for t in wanted if t not in TASKS]
    if unknown:
        raise ValueError(f"armkit warm: no task {unknown[0]!r}; the tasks are {list(TASKS)}")
    jobs = jobs or threads()
    t0 = time.perf_counter()
    ctx = get_context("spawn")
    queue = ctx.Queue()
    if jobs <= 1:  # in this process, in TASKS' order
        _progress = queue
        try:
            for name in (t for t in TASKS if t in wanted):
                _run((name,))
                _say(say, queue.get())
        finally:
            _progress = None
        return time.perf_counter() - t0
    lanes = tuple(kept for lane in LANES if (kept := tuple(t for t in lane if t in wanted)))
    with ProcessPoolExecutor(
        max_workers=min(jobs, len(lanes)), mp_context=ctx, initializer=_worker, initargs=(queue,)
    ) as pool:
        futures = [pool.submit(_run, lane) for lane in lanes]
        for _ in wanted:
            while True:
                failed = [f for f in futures if f.done() and f.exception() is not None]
                if failed:
                    raise failed[0].exception()  # type: ignore[misc]
                try:
                    _say(say, queue.get(timeout=0.5))
                    break
                except Empty:
                    continue
    return time.perf_counter() - t0


def _say(say: Callable[[str], None] | None, done: tuple[str, float]) -> None:
    if say:
        say(f"  {done[0]:16s} {done[1]:6.1f} s")
