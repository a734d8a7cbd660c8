"""Measured joint data for identification: arrays, a simulated Trajectory or a CSV file, read
and checked; velocities and accelerations derived from q where they are missing.

A CSV file has a header naming its columns: ``t``, ``q1`` .. ``qn``, ``tau1`` .. ``taun``,
optionally ``qd1`` .. ``qdn`` and ``qdd1`` .. ``qddn`` (any order; other columns are
ignored). Where qd or qdd are missing they are derived from q: a zero-phase Butterworth
low-pass (4th order, ``scipy.signal.butter`` + ``sosfiltfilt``, run forwards and backwards
so that nothing is delayed) at the cut-off ``cutoff`` Hz (default a tenth of the Nyquist
frequency), then central differences (``numpy.gradient``); ``trim`` samples at each end,
where the filter has no past or future, are dropped (``trim``: four periods of the
cut-off). The torques are not filtered: their
noise averages out in least squares, where a filtered Coulomb friction (a step when a
joint turns round) would no longer match ``sign(qd)``.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._inputs import as_float_array, number
from ..errors import FileFormatError, InputError, brief
from ..model import Robot

__all__ = ["Measured", "measured"]

Array = NDArray[np.float64]
ORDER = 4  # the low-pass filter's order (second-order sections)


@dataclass(frozen=True, eq=False)
class Measured:
    """Joint data ready for identification: k samples of t ``(k,)``, q, qd, qdd, tau ``(k,
    n)``; ``cutoff`` the low-pass cut-off (Hz) used to derive qd and qdd (None when they
    were given), ``trimmed`` the samples dropped at each end, ``source`` where it came
    from (for messages)."""

    t: Array
    q: Array
    qd: Array
    qdd: Array
    tau: Array
    cutoff: float | None
    trimmed: int
    source: str


def measured(robot: Robot, data: Any, *, cutoff: float | None = None) -> Measured:
    """``data`` (a mapping of arrays ``t``, ``q``, ``tau``, optional ``qd``, ``qdd``; an
    :class:`armkit.Trajectory`; or the path of a CSV file) as :class:`Measured`, checked:
    every error names the column or row (the module docstring)."""
    from ..trajectory import Trajectory

    if isinstance(data, Trajectory):
        if data.batch:
            raise InputError("identify: data is a batch of trajectories; give one (tr[b])")
        arrays = {"t": data.t, "q": data.q, "qd": data.qd, "qdd": data.qdd, "tau": data.tau}
        return _checked(robot, arrays, "the trajectory", cutoff)
    if isinstance(data, (str, Path)):
        return _checked(robot, read_csv(robot, Path(data)), str(data), cutoff)
    if isinstance(data, Mapping):
        unknown = sorted(str(k) for k in data if k not in ("t", "q", "qd", "qdd", "tau"))
        if unknown:
            raise InputError(
                f"identify: data has unknown key(s) {brief(unknown)}; keys are t, q, tau "
                "and optionally qd, qdd"
            )
        return _checked(robot, dict(data), "data", cutoff)
    raise InputError(
        "identify: data must be a mapping of arrays (t, q, tau, optional qd, qdd), an "
        f"armkit.Trajectory or the path of a CSV file; got {brief(data)}"
    )


def read_csv(robot: Robot, path: Path) -> dict[str, Array]:
    """The arrays of a CSV file of joint data (the module docstring): a FileFormatError
    names the file, the line and the column of anything wrong."""
    n = robot.n
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError) as e:
        raise FileFormatError(f"{path}: cannot read it ({e})") from None
    if not rows:
        raise FileFormatError(f"{path}: the file is empty; it needs a header (t, q1..q{n}, ...)")
    header = [h.strip() for h in rows[0]]
    where = {h: k for k, h in enumerate(header)}
    need = ["t", *(f"q{i}" for i in range(1, n + 1)), *(f"tau{i}" for i in range(1, n + 1))]
    missing = [h for h in need if h not in where]
    if missing:
        raise FileFormatError(
            f"{path}: line 1: column(s) {brief(missing)} missing; robot "
            f"{brief(robot.name, 40)} needs t, q1..q{n}, tau1..tau{n} (optional qd1..qd{n}, "
            f"qdd1..qdd{n}); the header has {brief(header)}"
        )
    groups = {"q": "q{}", "tau": "tau{}", "qd": "qd{}", "qdd": "qdd{}"}
    present = {k: [where.get(f.format(i)) for i in range(1, n + 1)] for k, f in groups.items()}
    for k in ("qd", "qdd"):
        got = [c for c in present[k] if c is not None]
        if got and len(got) < n:
            gone = [groups[k].format(i + 1) for i, c in enumerate(present[k]) if c is None]
            raise FileFormatError(f"{path}: line 1: column(s) {brief(gone)} missing (the "
                                  f"other {k} columns are there)")  # fmt: skip
        if not got:
            del present[k]
    body = [(line, r) for line, r in enumerate(rows[1:], start=2) if any(x.strip() for x in r)]
    values = np.empty((len(body), len(header)))
    used = [where["t"], *(c for cols in present.values() for c in cols)]
    for k, (line, r) in enumerate(body):
        if len(r) != len(header):
            raise FileFormatError(
                f"{path}: line {line}: {len(r)} values; the header names {len(header)} columns"
            )
        for c in used:
            try:
                values[k, c] = float(r[c])
            except ValueError:
                raise FileFormatError(
                    f"{path}: line {line}, column {header[c]}: {brief(r[c])} is not a number"
                ) from None
    out = {"t": values[:, where["t"]]}
    for k, cols in present.items():
        out[k] = values[:, cols]  # type: ignore[index]
    return out


def _checked(robot: Robot, arrays: dict[str, Any], source: str, cutoff: Any) -> Measured:
    n = robot.n
    for key in ("t", "q", "tau"):
        if arrays.get(key) is None:
            raise InputError(f"identify: {source} has no {key}; it needs t, q and tau")
    t = as_float_array(arrays["t"], "t")
    if t.ndim != 1 or t.size < 2:
        raise InputError(f"identify: t must be a 1-d array of sample times; got shape {t.shape}")
    k = t.size
    got: dict[str, Array] = {"t": t}
    for key in ("q", "qd", "qdd", "tau"):
        if arrays.get(key) is None:
            continue
        a = as_float_array(arrays[key], key)
        if a.shape != (k, n):
            raise InputError(
                f"identify: {key} must have shape ({k}, {n}), one row per sample time and one "
                f"column per joint of robot {brief(robot.name, 40)}; got shape {a.shape}"
            )
        got[key] = a
    for key, a in got.items():
        bad = np.argwhere(~np.isfinite(a.reshape(k, -1)))
        if bad.size:
            row, col = (int(x) for x in bad[0])
            column = key if key == "t" else f"{key}{col + 1}"
            raise InputError(f"identify: {source}: row {row} (t = {t[row]:.6g}), column "
                             f"{column} is {a.reshape(k, -1)[row, col]}: rows must be finite "
                             "(drop the row)")  # fmt: skip
    steps = np.diff(t)
    if np.any(steps <= 0):
        row = int(np.argmax(steps <= 0)) + 1
        raise InputError(f"identify: {source}: t must increase; row {row} has t = {t[row]:.9g} "
                         f"after t = {t[row - 1]:.9g} (row {row - 1})")  # fmt: skip
    if "qd" in got and "qdd" in got:
        if cutoff is not None:
            raise InputError("identify: cutoff filters q to derive qd and qdd; both are given")
        return Measured(t, got["q"], got["qd"], got["qdd"], got["tau"], None, 0, source)
    return derived(t, got, source, cutoff)


def derived(t: Array, got: dict[str, Array], source: str, cutoff: Any) -> Measured:
    """qd and qdd (those missing) from q, by the zero-phase low-pass and central
    differences, the ends trimmed (the module docstring)."""
    import scipy.signal

    steps = np.diff(t)
    dt = float(np.median(steps))
    if np.abs(steps - dt).max() > 0.01 * dt:
        row = int(np.argmax(np.abs(steps - dt))) + 1
        raise InputError(
            f"identify: {source}: deriving qd and qdd from q needs evenly spaced samples; "
            f"row {row} comes {steps[row - 1]:.6g} s after the one before, the median step "
            f"is {dt:.6g} s (resample, or give qd and qdd)"
        )
    nyquist = 0.5 / dt
    fc = 0.1 * nyquist if cutoff is None else number(cutoff, "cutoff", above=0.0)
    if not fc < nyquist:
        raise InputError(f"identify: cutoff must be below the Nyquist frequency {nyquist:.6g} Hz "
                         f"(samples every {dt:.6g} s); got {fc:.6g} Hz")  # fmt: skip
    trim = math.ceil(8.0 * nyquist / fc)  # four periods of the cut-off: the ends' transient
    k = t.size
    if k <= 2 * trim + 3 * (ORDER + 1):
        raise InputError(f"identify: {source}: {k} samples are too few to filter and "
                         f"differentiate at {fc:.3g} Hz (need more than "
                         f"{2 * trim + 3 * (ORDER + 1)})")  # fmt: skip
    sos = scipy.signal.butter(ORDER, fc / nyquist, output="sos")

    def low(x: Array) -> Array:  # odd extension by trim samples at each end
        return scipy.signal.sosfiltfilt(sos, x, axis=0, padlen=min(trim, k - 1))

    q = low(got["q"])
    qd = got["qd"] if "qd" in got else np.gradient(q, t, axis=0)
    qdd = got["qdd"] if "qdd" in got else np.gradient(low(qd) if "qd" in got else qd, t, axis=0)
    keep = slice(trim, k - trim)
    tau = got["tau"]
    return Measured(t[keep], q[keep], qd[keep], qdd[keep], tau[keep], float(fc), trim, source)
