"""The result of a simulation (:func:`armkit.simulate`): a :class:`Trajectory` of samples,
the :class:`EnergyBalance` that checks it, the :class:`Event` s of its joint limits, and how
it ended."""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InputError, brief
from .model import Robot

__all__ = ["EnergyBalance", "Event", "SimulationWarning", "StoppedEarlyWarning", "Trajectory"]

Array = NDArray[np.float64]

FIXED = ("rk4", "semi-implicit-euler")
# how a run ended (per member)
COMPLETED, LIMIT_STOP, BLEW_UP, SINGULAR, FAILED = (
    "completed", "joint limit", "blew up", "singular", "solver failed"
)  # fmt: skip
STEP_BUDGET, TIME_BUDGET = "step budget", "time budget"


class SimulationWarning(RuntimeWarning):
    """A run stopped before its end for a reason other than a joint limit it was asked to
    stop at (a blow-up, a singular D, a budget, a solver failure)."""


class StoppedEarlyWarning(UserWarning):
    """A run ended before its duration at a joint limit, as ``joint_limits="stop"`` (the
    default) asks: the message names the joint, the limit and the time.
    ``joint_limits="clamp"`` holds the joint at its limit and goes on; ``"ignore"`` runs
    through it. Silence it with ``warnings.filterwarnings("ignore",
    category=armkit.StoppedEarlyWarning)``."""


# ------------------------------------------------------------------------------ results
@dataclass(frozen=True)
class Event:
    """Something that happened during a run: a joint reaching a limit (``"stopped"`` at it,
    or ``"held"`` there by a clamp, which took ``energy`` J of kinetic energy in an
    inelastic impact) or ``"released"`` from it; ``member`` is the batch index (0 for one
    run)."""

    t: float
    joint: int
    what: str
    side: str
    member: int = 0
    energy: float = 0.0

    def __str__(self) -> str:
        where = f" [{self.member}]" if self.member else ""
        extra = f", impact took {self.energy:.3g} J" if self.what == "held" else ""
        what = f"joint {self.joint} {self.what} at its {self.side} limit"
        return f"t = {self.t:.6g} s{where}: {what}{extra}"


@dataclass(frozen=True)
class EnergyBalance:
    """How well a run kept ``K + P = E_0 + W - W_f - W_stops``.

    Attributes:
        passive: no torque, no friction, no impacts: the check is the energy's drift.
        residual: ``(E - E_0) - (W - W_f - W_stops)`` at each sample, J; ``(k,)`` or
            ``(B, k)``.
        drift: ``max |residual|``, J (over every member).
        scale: the energy the run moved around (the largest of ``|E - E_0|``, ``|W|``,
            ``W_f``, ``W_stops`` and K), J.
        relative: ``drift / scale``.
        tolerance: the relative drift the method should hold (the ``energy_tol`` of the
            call).
        ok: ``relative <= tolerance``.
    """

    passive: bool
    residual: Array
    drift: float
    scale: float
    relative: float
    tolerance: float
    ok: bool

    def explain(self) -> str:
        what = "energy drift (passive run)" if self.passive else "energy balance K + P - work"
        verdict = "ok" if self.ok else "BEYOND TOLERANCE: integrate more tightly"
        return (
            f"{what}: {self.drift:.3g} J, {self.relative:.3g} of the {self.scale:.3g} J moved "
            f"(tolerance {self.tolerance:.1g}): {verdict}"
        )

    def __str__(self) -> str:
        return self.explain()


@dataclass(frozen=True, eq=False)
class Trajectory:
    """The motion of a simulation: k samples (of B runs for a batch).

    Attributes:
        t: sample times, ``(k,)`` s; the last is the duration for a run that completed.
        q, qd, qdd: joint values, velocities, accelerations, ``(k, n)`` or ``(B, k, n)``.
        tau: the torques the source applied (after ``tau_max``), ``(k, n)`` or ``(B, k, n)``.
        energy: ``K + P`` at each sample, J, ``(k,)`` or ``(B, k)``.
        work: ``int qd . tau dt`` so far, J; ``dissipated``: the energy friction and the
            joint stops took so far, J.
        energy_balance: the check of the run (:class:`EnergyBalance`).
        status: how the run ended (``"completed"``, ``"joint limit"``, ``"blew up"``,
            ``"singular"``, ``"step budget"``, ``"time budget"``, ``"solver failed"``), one
            per member; ``message`` says it in words; ``completed``: every member reached
            the duration.
        count: real samples per member ``(B,)``: in a batch, the samples after a member
            stopped are NaN (``tr[b]`` is member b alone, without them).
        events: the joint-limit events (:class:`Event`).
        method, dt, rtol, atol, joint_limits, duration: how it was run; ``steps`` (solver
        or integrator steps, summed over members), ``elapsed`` (wall seconds).
        robot: the robot (for ``armkit.plot.animate``).
    """

    t: Array
    q: Array
    qd: Array
    qdd: Array
    tau: Array
    energy: Array
    work: Array
    dissipated: Array
    energy_balance: EnergyBalance
    status: tuple[str, ...]
    message: str
    count: NDArray[np.int64]
    events: tuple[Event, ...]
    method: str
    dt: float | None
    rtol: float
    atol: float
    joint_limits: str
    duration: float
    steps: int
    elapsed: float
    robot: Robot | None = field(default=None, repr=False)

    @property
    def batch(self) -> bool:
        return self.q.ndim == 3

    @property
    def completed(self) -> bool:
        return all(s == COMPLETED for s in self.status)

    def __len__(self) -> int:
        return self.q.shape[0] if self.batch else 1

    def __getitem__(self, b: int) -> Trajectory:
        """Member b of a batch, with only its real samples."""
        if not self.batch:
            raise InputError("this Trajectory is one run, not a batch: there is no member to take")
        B = self.q.shape[0]
        if not isinstance(b, (int, np.integer)) or not -B <= int(b) < B:
            raise InputError(f"member must be an integer in [{-B}, {B}); got {brief(b)}")
        b = int(b) % B
        k = int(self.count[b])
        bal = self.energy_balance
        residual = bal.residual[b, :k]
        drift = float(np.max(np.abs(residual))) if k else 0.0
        rel = drift / bal.scale
        balance = replace(
            bal, residual=residual, drift=drift, relative=rel, ok=rel <= bal.tolerance
        )
        return replace(
            self, t=self.t[:k], q=self.q[b, :k], qd=self.qd[b, :k], qdd=self.qdd[b, :k],
            tau=self.tau[b, :k], energy=self.energy[b, :k], work=self.work[b, :k],
            dissipated=self.dissipated[b, :k], energy_balance=balance,
            status=(self.status[b],), count=np.array([k]),
            events=tuple(replace(e, member=0) for e in self.events if e.member == b),
        )  # fmt: skip

    # -------------------------------------------------------------------------- output
    def __repr__(self) -> str:
        how = self.method + (f" dt={self.dt:g}" if self.method in FIXED else f" rtol={self.rtol:g}")
        name = self.robot.name if self.robot is not None else "robot"
        who = f"{self.q.shape[0]} runs of " if self.batch else ""
        head = f"Trajectory({who}{name}, {how}, {len(self.t)} samples over {self.t[-1]:.6g} s"
        if self.batch:
            done = sum(s == COMPLETED for s in self.status)
            state = f"{done}/{len(self.status)} completed"
        else:
            q, qd = np.round(self.q[-1], 4), np.round(self.qd[-1], 4)
            state = f"{self.status[0]}; final q={q.tolist()}, qd={qd.tolist()}"
        bal = self.energy_balance
        check = f"{'drift' if bal.passive else 'energy balance'} {bal.relative:.2g} relative"
        return f"{head}: {state}; {check} ({'ok' if bal.ok else 'beyond tolerance'}))"

    def explain(self) -> str:
        lines = [repr(self), self.message, self.energy_balance.explain()]
        lines += [str(e) for e in self.events[:20]]
        if len(self.events) > 20:
            lines.append(f"... and {len(self.events) - 20} more events")
        return "\n".join(lines)

    def plot(self, **options: Any) -> Any:
        """q, qd, tau and energy over time (:func:`armkit.plot.timeseries`; matplotlib is
        imported here). A batch whose members stopped early is drawn up to the first stop."""
        from . import plot

        tr = self
        if self.batch and not self.completed:
            k = int(self.count.min())
            tr = replace(self, t=self.t[:k], q=self.q[:, :k], qd=self.qd[:, :k],
                         tau=self.tau[:, :k], energy=self.energy[:, :k])  # fmt: skip
        options.setdefault("robot", self.robot)
        return plot.timeseries(tr, **options)  # q, qd, tau (unless 0 throughout), energy

    def view(self, **options: Any) -> Any:
        """Play the run in the browser (:func:`armkit.view`; needs ``armkit[view]``)."""
        from .viewer import view

        return view(self, **options)

    def _columns(self) -> tuple[list[str], list[Array]]:
        n = self.q.shape[-1]
        names = ["t"]
        names += [f"{f}{j}" for f in ("q", "qd", "qdd", "tau") for j in range(1, n + 1)]
        names += ["energy", "work", "dissipated"]
        return names, [self.q, self.qd, self.qdd, self.tau]

    def to_csv(self, path: str | Path) -> Path:
        """Write the samples as CSV (a header line; for a batch a first column ``member``
        and only each member's real samples)."""
        path = Path(path)
        names, arrays = self._columns()
        rows = []
        members = range(self.q.shape[0]) if self.batch else [None]
        for b in members:
            k = int(self.count[b]) if b is not None else len(self.t)

            def pick(a: Array, b: int | None = b, k: int = k) -> Array:
                return a if b is None else a[b, :k]

            block = np.column_stack(
                [self.t[:k], *[pick(a) for a in arrays],
                 pick(self.energy), pick(self.work), pick(self.dissipated)]
            )  # fmt: skip
            if b is not None:
                block = np.column_stack([np.full(k, b), block])
            rows.append(block)
        header = ",".join((["member"] if self.batch else []) + names)
        np.savetxt(path, np.vstack(rows), delimiter=",", header=header, comments="", fmt="%.17g")
        return path

    def save(self, path: str | Path) -> Path:
        """Write everything to a ``.npz`` file (the robot as its robot file, so that
        :meth:`load` gives it back)."""
        path = Path(path)
        if path.suffix != ".npz":
            raise InputError(f"Trajectory.save writes a .npz file; got {brief(str(path))}")
        meta = {
            "status": list(self.status), "message": self.message, "method": self.method,
            "dt": self.dt, "rtol": self.rtol, "atol": self.atol,
            "joint_limits": self.joint_limits, "duration": self.duration,
            "steps": self.steps, "elapsed": self.elapsed,
            "events": [e.__dict__ for e in self.events],
            "balance": {k: getattr(self.energy_balance, k)
                        for k in ("passive", "drift", "scale", "relative", "tolerance", "ok")},
        }  # fmt: skip
        robot_text = ""
        if self.robot is not None:
            from .files import dumps

            try:
                robot_text = dumps(self.robot)
            except Exception:  # a robot no robot file can hold: saved without it
                robot_text = ""
        np.savez_compressed(
            path, t=self.t, q=self.q, qd=self.qd, qdd=self.qdd, tau=self.tau,
            energy=self.energy, work=self.work, dissipated=self.dissipated,
            residual=self.energy_balance.residual, count=self.count,
            meta=np.array(json.dumps(meta)), robot=np.array(robot_text),
        )  # fmt: skip
        return path

    def to_zarr(self, path: str | Path) -> Path:
        """Write to a new Zarr store, a block of runs at a time (``armkit[dask]``; see
        :mod:`armkit.scale.stores`)."""
        from .scale.stores import to_zarr

        return to_zarr(self, path)

    @classmethod
    def from_zarr(cls, path: str | Path) -> Trajectory:
        """A Trajectory written by :meth:`to_zarr`, its per-run arrays dask arrays read from
        the store a chunk at a time."""
        from .scale.stores import from_zarr

        return from_zarr(path)

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """A Trajectory written by :meth:`save`."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except (OSError, ValueError) as e:
            raise InputError(f"{brief(str(path))} is not a Trajectory file (.npz): {e}") from None
        if "meta" not in data:
            raise InputError(
                f"{brief(str(path))} is not a Trajectory file written by Trajectory.save"
            )
        meta = json.loads(str(data["meta"]))
        robot = None
        if str(data["robot"]):
            from .files import loads

            robot = loads(str(data["robot"]))
        b = meta["balance"]
        balance = EnergyBalance(residual=data["residual"], **b)
        return cls(
            t=data["t"], q=data["q"], qd=data["qd"], qdd=data["qdd"], tau=data["tau"],
            energy=data["energy"], work=data["work"], dissipated=data["dissipated"],
            energy_balance=balance, status=tuple(meta["status"]), message=meta["message"],
            count=data["count"], events=tuple(Event(**e) for e in meta["events"]),
            method=meta["method"], dt=meta["dt"], rtol=meta["rtol"], atol=meta["atol"],
            joint_limits=meta["joint_limits"], duration=meta["duration"],
            steps=meta["steps"], elapsed=meta["elapsed"], robot=robot,
        )  # fmt: skip
