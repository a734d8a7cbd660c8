"""Validation and broadcasting of numeric inputs, shared by every API module.

Arrays reach the kernels as C-contiguous float64, batches flattened to ``(N, n)``; the
caller reshapes the results back to the batch shape. Every check raises
:class:`armkit.errors.InputError` naming the argument, its expected and actual shape, and
the first offending entry.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InputError, ModelError
from .model import Robot
from .transforms import transform


def check_robot(robot: Any) -> None:
    """An InputError unless ``robot`` is a :class:`Robot` (the first thing every function
    checks, before anything reads it)."""
    if isinstance(robot, Robot):
        return
    hint = f"; use armkit.load({robot!r})" if isinstance(robot, str) else ""
    raise InputError(f"robot must be an armkit.Robot, got {type(robot).__name__}{hint}")


def require_masses(robot: Robot, what: str) -> None:
    """A ModelError unless every link has inertial parameters."""
    missing = [f"{i} ({lk.name!r})" for i, lk in enumerate(robot.links, 1) if not lk.has_inertia]
    if missing:
        raise ModelError(
            f"{what} needs the inertial parameters of every link; robot {robot.name!r} has "
            f"none for link(s) {', '.join(missing)} (give them mass, com and inertia)"
        )


def point_target(robot: Robot, link: Any, point: Any) -> tuple[int, np.ndarray]:
    """``(k, X)``: the point ``T_world_k @ X`` that ``link`` and ``point`` name (as in
    :func:`armkit.jacobian`); X ``(4, 4)`` is fixed to link k (the tool, moved by ``point``,
    for the end effector)."""
    if link is None:
        k, X = robot.n, np.array(robot.tool)
        if point is not None:
            X = X @ transform(p=vector(point, 3, "point"))
    else:
        k = link_index(robot, link)
        X = transform(p=np.zeros(3) if point is None else vector(point, 3, "point"))
    return k, np.ascontiguousarray(X)


def as_float_array(x: Any, name: str) -> np.ndarray:
    """``x`` as a float64 array, or an InputError naming ``name``."""
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be numeric; got {x!r}") from None
    return arr


def check_finite(arr: np.ndarray, name: str) -> None:
    if not np.all(np.isfinite(arr)):
        raise nonfinite_error(arr, name)


def nonfinite_error(arr: np.ndarray, name: str) -> InputError:
    where = np.argwhere(~np.isfinite(arr))[0]
    idx = ", ".join(str(int(i)) for i in where)
    return InputError(f"{name} must be finite; {name}[{idx}] is {arr[tuple(where)]}")


def joint_array(robot: Robot, q: Any, name: str = "q") -> tuple[np.ndarray, tuple[int, ...]]:
    """Validate a joint-space array of shape ``(n,)`` or ``(..., n)``.

    Returns the values flattened to a C-contiguous ``(N, n)`` array and the batch shape.
    """
    arr = as_float_array(q, name)
    n = robot.n
    if arr.ndim == 0 or arr.shape[-1] != n:
        raise InputError(
            f"{name} must have shape ({n},) or (..., {n}) for robot {robot.name!r} "
            f"({n} joints: {robot.structure}); got shape {arr.shape}"
        )
    check_finite(arr, name)
    batch = arr.shape[:-1]
    return np.ascontiguousarray(arr.reshape(-1, n)), batch


def broadcast_joint_arrays(robot: Robot, **arrays: Any) -> tuple[list[np.ndarray], tuple[int, ...]]:
    """Validate several joint-space arrays (``q``, ``qd``, ``qdd``, ``tau`` ...) and broadcast
    their batch shapes together. Returns the flattened ``(N, n)`` arrays (writable,
    C-contiguous) and the batch shape.
    """
    checked = []
    for name, value in arrays.items():
        flat, batch = joint_array(robot, value, name)
        checked.append((name, flat.reshape(*batch, robot.n)))
    try:
        batch = np.broadcast_shapes(*(a.shape[:-1] for _, a in checked))
    except ValueError:
        shapes = ", ".join(f"{name}: {a.shape}" for name, a in checked)
        raise InputError(f"batch shapes do not broadcast ({shapes})") from None
    # An array that already has the batch shape is passed on as it is: np.broadcast_to
    # would return a read-only view, which ``writable`` would then copy.
    n = robot.n
    out = [
        writable(
            a.reshape(-1, n)
            if a.shape[:-1] == batch
            else np.broadcast_to(a, (*batch, n)).reshape(-1, n)
        )
        for _, a in checked
    ]
    return out, batch


def writable(a: np.ndarray) -> np.ndarray:
    """``a`` as a writable C-contiguous array (copied only if it is not one already): numba
    compiles a kernel again for read-only arrays, such as the views ``np.broadcast_to``
    returns, and passes them more slowly."""
    if a.flags.writeable and a.flags.c_contiguous:
        return a
    return np.array(a, order="C")


def output(out: Any, shape: tuple[int, ...], what: str, *inputs: np.ndarray) -> np.ndarray:
    """The array a batch function writes its result into: a new one, or the caller's
    ``out``, checked to be a writable C-contiguous float64 array of exactly ``shape`` that
    shares no memory with the inputs (a kernel reads its inputs while it writes). Nothing
    is written before these checks pass."""
    if out is None:
        return np.empty(shape)
    if not isinstance(out, np.ndarray):
        raise InputError(
            f"{what}: out must be a numpy array of shape {shape} (float64); "
            f"got {type(out).__name__}"
        )
    problems = []
    if out.shape != shape:
        problems.append(f"shape {out.shape}, expected {shape}")
    if out.dtype != np.float64:
        problems.append(f"dtype {out.dtype}, expected float64")
    if not out.flags.c_contiguous:
        problems.append("it is not C-contiguous")
    if not out.flags.writeable:
        problems.append("it is read-only")
    if problems:
        raise InputError(f"{what}: out does not fit the result: {'; '.join(problems)}")
    if any(np.may_share_memory(out, a) for a in inputs):
        raise InputError(f"{what}: out shares memory with an input; give a separate array")
    return out


def vector(x: Any, size: int, name: str) -> np.ndarray:
    """A finite float vector of exactly ``size`` entries."""
    arr = as_float_array(x, name)
    if arr.shape != (size,):
        raise InputError(f"{name} must have shape ({size},); got shape {arr.shape}")
    check_finite(arr, name)
    return np.ascontiguousarray(arr)


def link_index(robot: Robot, link: Any) -> int:
    """A link given by number (1..n; 0 is the base frame {0}) or by name -> its number."""
    if isinstance(link, str):
        if link in robot.link_names:
            return robot.link_names.index(link) + 1
        raise InputError(
            f"robot {robot.name!r} has no link named {link!r}; links: {list(robot.link_names)}"
        )
    if isinstance(link, (bool, np.bool_)) or not isinstance(link, (int, np.integer)):
        raise InputError(f"link must be a link number 1..{robot.n} or a name; got {link!r}")
    if not 0 <= int(link) <= robot.n:
        raise InputError(
            f"link must be between 1 and {robot.n} for robot {robot.name!r} (0 is the base); "
            f"got {link}"
        )
    return int(link)


def matrix_stack(x: Any, name: str, finite: bool = True) -> np.ndarray:
    """A float array of shape ``(m, n)`` or ``(..., m, n)`` with ``m, n >= 1``, checked
    finite unless ``finite=False`` (for a kernel that checks it itself)."""
    arr = as_float_array(x, name)
    if arr.ndim < 2 or arr.shape[-1] == 0 or arr.shape[-2] == 0:
        raise InputError(
            f"{name} must be a matrix of shape (m, n) or (..., m, n) with m, n >= 1; "
            f"got shape {arr.shape}"
        )
    if finite:
        check_finite(arr, name)
    return arr


# Rows of a twist [v; omega] by name: the notes' J = [J_v; J_omega].
TWIST_ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")
_ROW_ALIASES = {
    "x": (0,), "y": (1,), "z": (2,),
    "vx": (0,), "vy": (1,), "vz": (2,),
    "wx": (3,), "wy": (4,), "wz": (5,),
    "rx": (3,), "ry": (4,), "rz": (5,),
    "position": (0, 1, 2), "linear": (0, 1, 2), "v": (0, 1, 2),
    "orientation": (3, 4, 5), "angular": (3, 4, 5), "w": (3, 4, 5), "omega": (3, 4, 5),
    "all": (0, 1, 2, 3, 4, 5), "pose": (0, 1, 2, 3, 4, 5),
}  # fmt: skip


def task_rows(rows: Any, m: int = 6, name: str = "rows") -> tuple[int, ...]:
    """The task rows to keep, as indices into ``0 .. m-1``, in the order given.

    ``rows`` is ``None`` (all), a comma-separated string or a sequence of row names
    (``"x,y,z"``, ``"vx,vy,wz"``, ``"position"``, ``"orientation"``; names only for the
    six rows ``[vx, vy, vz, wx, wy, wz]`` of a twist), a sequence of integer indices, or a
    boolean mask of length m. Unknown names, indices out of range, repeated rows and an
    empty selection raise :class:`InputError`.
    """
    if rows is None:
        return tuple(range(m))
    if isinstance(rows, str):
        items: list[Any] = [r.strip() for r in rows.split(",") if r.strip()]
    else:
        try:
            items = (
                list(np.asarray(rows).ravel())
                if not isinstance(rows, (list, tuple))
                else list(rows)
            )
        except Exception:  # pragma: no cover - np.asarray accepts nearly anything
            raise InputError(f"{name} must be row names or indices; got {rows!r}") from None
        if items and all(isinstance(r, (bool, np.bool_)) for r in items):
            if len(items) != m:
                raise InputError(
                    f"{name} as a mask must have {m} entries (one per task row); got {len(items)}"
                )
            items = [i for i, keep in enumerate(items) if keep]
            if not items:
                raise InputError(f"{name}: the mask selects no row")
    out: list[int] = []
    for r in items:
        if isinstance(r, (str, np.str_)):
            key = str(r).strip().lower()
            if key not in _ROW_ALIASES or m != 6:
                known = ", ".join(TWIST_ROWS)
                raise InputError(
                    f"{name}: unknown task row {r!r}; rows of a twist are {known} "
                    "(or x, y, z, position, orientation), or give indices 0..5"
                    if m == 6
                    else f"{name}: row names need a 6-row twist; this matrix has {m} rows: "
                    f"give indices 0..{m - 1}"
                )
            out.extend(_ROW_ALIASES[key])
        elif isinstance(r, (int, np.integer)) and not isinstance(r, (bool, np.bool_)):
            if not 0 <= int(r) < m:
                raise InputError(f"{name}: row index {int(r)} is out of range 0..{m - 1}")
            out.append(int(r))
        else:
            raise InputError(f"{name}: a row must be a name or an integer index; got {r!r}")
    if not out:
        raise InputError(f"{name}: no task row selected (got {rows!r})")
    dup = sorted({TWIST_ROWS[i] if m == 6 else str(i) for i in out if out.count(i) > 1})
    if dup:
        raise InputError(f"{name}: rows repeated: {', '.join(dup)}")
    return tuple(out)


def row_labels(rows: tuple[int, ...], m: int = 6) -> list[str]:
    """Names of the selected rows (twist names for m = 6, else ``row i``)."""
    return [TWIST_ROWS[i] if m == 6 else f"row {i}" for i in rows]
