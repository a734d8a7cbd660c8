"""Validation and broadcasting of numeric inputs, shared by every API module.

Arrays reach the kernels as C-contiguous float64, batches flattened to ``(N, n)``; the
caller reshapes the results back to the batch shape. Every check raises
:class:`armkit.errors.InputError` naming the argument, its expected and actual shape, and
the first offending entry; values a message repeats are shortened (:func:`brief`).

What counts as a number: real integers and floats of any NumPy width (and Python's
``int``, ``float``, ``Fraction``, ``Decimal``), finite. Booleans, complex numbers, strings,
dates and times, masked entries and objects that are not numbers are refused, never
converted: ``True`` is not 1 kg, and ``1 + 2j`` is not 1. Results are checked too:
:func:`finite_result` refuses to return a NaN or an infinity that finite inputs made
(inputs so large that float64 arithmetic overflows).
"""

from __future__ import annotations

import decimal
import math
import numbers
import warnings
from typing import Any

import numpy as np

from ._memory import empty
from .errors import InputError, ModelError, ModelWarning, brief
from .model import Robot, caller_level
from .scale.hook import refuse_dask
from .transforms import transform


def check_robot(robot: Any) -> None:
    """An InputError unless ``robot`` is a :class:`Robot` (the first thing every function
    checks, before anything reads it)."""
    if isinstance(robot, Robot):
        return
    raise robot_error(robot)


def robot_error(robot: Any) -> InputError:
    """The error for something that is not a Robot where one is expected."""
    hint = ""
    if isinstance(robot, str):
        hint = f"; use armkit.load({brief(robot, 60)}) to get one"
    elif isinstance(robot, np.ndarray):
        hint = " (the robot comes first: f(robot, q, ...))"
    return InputError(f"robot must be an armkit.Robot, got {type(robot).__name__}{hint}")


def _links_without_inertia(robot: Robot) -> str:
    """``"links 1 ('upper') and 2 ('fore')"``: the links that have no inertial parameters."""
    missing = [f"{i} ({brief(lk.name, 40)})" for i, lk in enumerate(robot.links, 1)
               if not lk.has_inertia]  # fmt: skip
    if len(missing) == 1:
        return f"link {missing[0]}"
    if len(missing) > 8:
        return "links " + ", ".join(missing[:8]) + f" and {len(missing) - 8} more"
    return "links " + ", ".join(missing[:-1]) + " and " + missing[-1]


def require_masses(robot: Robot, what: str) -> None:
    """A ModelError unless every link has inertial parameters, saying which have none and
    how to give them."""
    if robot.has_inertia:
        return
    raise ModelError(
        f"{what} needs the inertial parameters of every link; robot {brief(robot.name, 40)} "
        f"has none for {_links_without_inertia(robot)}: give each a mass (kg), com (its "
        "centre of mass in frame {i}, m) and inertia (kg m^2, about the centre of mass), "
        "e.g. Link(..., mass=1.0, com=[-0.5, 0, 0], inertia=[0, 0, 0.083]) or mass:, com:, "
        "inertia: in the robot file; mass=0.0 makes a link massless"
    )


def massless_note(robot: Robot, what: str) -> str:
    """For a robot some of whose links have no inertial parameters, which statics takes as
    massless: the note saying so ("" when every link has them), warned once per robot
    (:class:`armkit.ModelWarning`)."""
    if robot.has_inertia:
        return ""
    note = (
        f"robot {brief(robot.name, 40)}: {_links_without_inertia(robot)} "
        f"{'have' if sum(not lk.has_inertia for lk in robot.links) > 1 else 'has'} no "
        f"inertial parameters; {what} takes them as massless (give a link mass, com and "
        "inertia to count its weight)"
    )
    _say_once(robot, "_massless_said", note)
    return note


def gravity_note(robot: Robot, what: str) -> None:
    """Warn once per robot (:class:`armkit.ModelWarning`) that its gravity, the default,
    does no work on any joint (``robot.idle_gravity``): ``what`` is 0 at every q."""
    g = robot.gravity
    u = g / np.linalg.norm(g)
    # a direction across the joint axes, for the suggestion (y before x before z)
    k = min((1, 0, 2), key=lambda i: abs(float(u[i])))
    shown = [0.0, 0.0, 0.0]
    shown[k] = -float(np.linalg.norm(g))
    fix = "[" + ", ".join(f"{x:g}" for x in shown) + "]"
    now = "[" + ", ".join(f"{x:g}" for x in g) + "]"
    _say_once(
        robot,
        "_gravity_said",
        f"robot {brief(robot.name, 40)}: its gravity is the default {now}, which lies along "
        f"every joint axis, so it does no work on any joint and {what} is 0 at every q. For "
        f"an arm in a vertical plane give its gravity: Robot.from_dh(..., gravity={fix}) or "
        f"robot = robot.replace(gravity={fix}) (a Robot does not change: robot.gravity "
        f"cannot be assigned); for a horizontal arm pass gravity={now} to say so",
    )


def _say_once(robot: Robot, mark: str, text: str) -> None:
    if robot.__dict__.get(mark):
        return
    object.__setattr__(robot, mark, True)  # the robot's own: said once while it lives
    warnings.warn(text, ModelWarning, stacklevel=caller_level())


def point_target(robot: Robot, link: Any, point: Any) -> tuple[int, np.ndarray]:
    """``(k, X)``: the point ``T_world_k @ X`` that ``link`` and ``point`` name (as in
    :func:`armkit.jacobian`); X ``(4, 4)`` is fixed to link k (the tool, moved by ``point``,
    for the end effector)."""
    if link is None:
        k, X = robot.n, np.array(robot.tool)
        if point is not None:
            with np.errstate(over="ignore", invalid="ignore"):
                X = X @ transform(p=vector(point, 3, "point"))
    else:
        k = link_index(robot, link)
        X = transform(p=np.zeros(3) if point is None else vector(point, 3, "point"))
    if not np.all(np.isfinite(X)):
        raise InputError(
            f"point {brief(np.asarray(point).tolist())} is too large: moved by the tool it is "
            "beyond float64's range"
        )
    return k, np.ascontiguousarray(X)


_REFUSED_KINDS = {
    "b": "booleans (True/False), not numbers",
    "c": "complex numbers (pass x.real if the imaginary parts are zero)",
    "U": "text (armkit does not convert strings to numbers)",
    "S": "bytes",
    "M": "dates (datetime64), not numbers",
    "m": "time spans (timedelta64; give seconds as numbers)",
    "V": "structured records, not numbers",
}


def as_float_array(x: Any, name: str) -> np.ndarray:
    """``x`` as a float64 array, or an InputError naming ``name``: see the module
    docstring for what counts as a number. Non-finite values pass (see check_finite)."""
    if isinstance(x, np.ma.MaskedArray):
        if np.ma.is_masked(x):
            raise InputError(
                f"{name} has masked entries; fill them first (x.filled(value)) or pass the "
                "numbers themselves"
            )
        x = np.ma.getdata(x)
    if type(x) is np.ndarray and x.dtype == np.float64:
        return x
    refuse_dask(x, name)  # (the batched functions map a dask array before they get here)
    if isinstance(x, (bool, np.bool_)):
        raise InputError(f"{name} must be numeric; got {x!r} (a boolean, not a number)")
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError, OverflowError, RecursionError, MemoryError) as e:
        why = "lists of unequal lengths" if "inhomogeneous" in str(e) else type(e).__name__
        raise InputError(
            f"{name} must be numeric, an array of regular shape; got {brief(x)} ({why})"
        ) from None
    kind = arr.dtype.kind
    if kind in "fiu":
        with np.errstate(over="ignore"):  # a longdouble beyond float64: inf, refused later
            return arr.astype(np.float64, copy=False)
    if kind in _REFUSED_KINDS:
        raise InputError(f"{name} must be numeric (real numbers); got {_REFUSED_KINDS[kind]}: "
                         f"{brief(x)}")  # fmt: skip
    # dtype object: Python numbers one by one (ints too large for float64 are refused)
    flat = arr.ravel()
    out = np.empty(flat.shape)
    for i, v in enumerate(flat):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (numbers.Real, decimal.Decimal)):
            where = (
                f"{name}[{', '.join(map(str, np.unravel_index(i, arr.shape)))}]"
                if arr.ndim
                else name
            )
            raise InputError(f"{name} must be numeric (real numbers); {where} is {brief(v)}")
        try:
            out[i] = float(v)
        except (OverflowError, ValueError, TypeError):
            raise InputError(
                f"{name}: {brief(v, 40)} is too large for a float64 (at most about 1.8e308)"
            ) from None
    return out.reshape(arr.shape)


def check_finite(arr: np.ndarray, name: str, what: str | None = None) -> None:
    """An InputError naming the first NaN or infinity of ``arr`` (``name[i, j] is nan``),
    its message led by ``what`` (the function) when given."""
    if not all_finite(arr):
        raise nonfinite_error(arr, name, what)


def nonfinite_error(arr: np.ndarray, name: str, what: str | None = None) -> InputError:
    where = np.argwhere(~np.isfinite(arr))[0]
    idx = ", ".join(str(int(i)) for i in where)
    at = f"{name}[{idx}]" if arr.ndim else name
    message = f"{name} must be finite; {at} is {arr[tuple(where)]}"
    return InputError(f"{what}: {message}" if what else message)


def number(
    x: Any,
    name: str,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    above: float | None = None,
    below: float | None = None,
    terse: bool = False,
) -> float:
    """A finite real number (not a boolean), within the bounds given: ``minimum <= x <=
    maximum``, ``above < x < below``; an InputError that says what was expected (``terse``:
    in armkit.simulate's words, "must be a number", "must be a finite number > 0")."""
    if type(x) is float or type(x) is int:  # the common case, without building a message
        v = float(x) if type(x) is float or -(2**53) <= x <= 2**53 else math.nan
        if (
            math.isfinite(v)
            and (minimum is None or v >= minimum)
            and (maximum is None or v <= maximum)
            and (above is None or v > above)
            and (below is None or v < below)
        ):
            return v
    bounds = []
    if minimum is not None:
        bounds.append(f">= {minimum:g}")
    if above is not None and (above != 0 or terse):
        bounds.append(f"> {above:g}")
    if maximum is not None:
        bounds.append(f"<= {maximum:g}")
    if below is not None:
        bounds.append(f"< {below:g}")
    kind = "a positive number" if above == 0 and not terse else "a finite number"
    want = f"{name} must be {kind}" + (f" {' and '.join(bounds)}" if bounds else "")
    if isinstance(x, (bool, np.bool_)) or not isinstance(
        x, (numbers.Real, decimal.Decimal, np.ndarray)
    ):
        raise InputError(
            f"{name} must be a number; got {brief(x)}" if terse else f"{want}; got {brief(x)}"
        )
    if isinstance(x, np.ndarray):
        if x.shape != () or x.dtype.kind not in "fiu":
            raise InputError(f"{want}; got {brief(x)}")
        x = x[()]
    try:
        v = float(x)
    except (OverflowError, ValueError, TypeError):
        raise InputError(f"{want}; got {brief(x)}") from None
    if not math.isfinite(v) or (
        (minimum is not None and v < minimum)
        or (maximum is not None and v > maximum)
        or (above is not None and not v > above)
        or (below is not None and not v < below)
    ):
        raise InputError(f"{want}; got {brief(x)}")
    return v


def integer(x: Any, name: str, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """An integer (Python or NumPy, not a boolean or a float) within the bounds given."""
    if type(x) is int and (minimum is None or x >= minimum) and (maximum is None or x <= maximum):
        return x
    if minimum == 1:
        want = f"{name} must be a positive integer"
    else:
        want = f"{name} must be an integer" + (f" >= {minimum}" if minimum is not None else "")
    if maximum is not None:
        want += f" (at most {maximum:,})"
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)):
        raise InputError(f"{want}; got {brief(x)}")
    v = int(x)
    if (minimum is not None and v < minimum) or (maximum is not None and v > maximum):
        raise InputError(f"{want}; got {brief(v)}")
    return v


def flag(x: Any, name: str) -> bool:
    """``True`` or ``False`` (Python or NumPy), nothing else: ``"no"`` is not False."""
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    raise InputError(f"{name} must be True or False; got {brief(x)}")


def all_finite(a: np.ndarray) -> bool:
    """No NaN and no infinity in ``a``: for a large array one vectorised sum (a NaN or an
    infinity anywhere makes it non-finite), checked entry by entry only if it is."""
    flat = a.reshape(-1)
    if flat.size <= 64:  # one configuration's result: cheaper in Python than in NumPy
        return all(map(math.isfinite, flat.tolist()))
    if flat.size < 4096:
        return bool(np.isfinite(flat).all())
    with np.errstate(over="ignore", invalid="ignore"):
        total = float(np.add.reduce(flat))
    return math.isfinite(total) or bool(np.isfinite(flat).all())  # else a sum past 1.8e308


def finite_result(result: Any, what: str, inputs: dict[str, Any] | None = None) -> None:
    """An InputError unless every entry of ``result`` is finite: finite inputs so large that
    float64 arithmetic overflows (results beyond about 1.8e308) are refused, never returned
    as NaN or infinity. ``inputs`` (name: array) say how large the inputs were."""
    arr = np.asarray(result)
    if arr.dtype.kind != "f" or all_finite(arr):
        return
    raise overflow_error(what, {k: np.asarray(v, dtype=float) for k, v in (inputs or {}).items()},
                         None)  # fmt: skip


def overflow_error(what: str, inputs: dict[str, Any] | None, where: str | None) -> InputError:
    """The error for a result that is not finite although the inputs are: it names the
    inputs that are large (beyond 1e6), the largest first."""
    sizes = []
    for name, v in (inputs or {}).items():
        if not name or not isinstance(v, np.ndarray) or v.dtype.kind != "f" or not v.size:
            continue
        a = np.abs(v[np.isfinite(v)])
        if a.size and a.max() > 1e6:
            sizes.append((float(a.max()), name))
    big = ", ".join(f"|{name}| up to {m:.3g}" for m, name in sorted(sizes, reverse=True)[:3])
    at = f" at {where}" if where else ""
    why = f"inputs this large ({big})" if big else "this robot's parameters and these inputs"
    return InputError(
        f"{what}: the result{at} is beyond float64's range (NaN or |x| > 1.8e308) for {why}; "
        "scale them down (SI units: m, rad, kg, N)"
    )


def rigid_transforms(x: Any, name: str) -> np.ndarray:
    """A stack of rigid transforms ``(..., 4, 4)``: finite, last row ``[0, 0, 0, 1]``,
    rotation part orthonormal with det +1 (to 1e-6, as :func:`armkit.ik` checks)."""
    T = as_float_array(x, name)
    if T.ndim < 2 or T.shape[-2:] != (4, 4):
        raise InputError(
            f"{name} must be a homogeneous transform of shape (4, 4) or (..., 4, 4); "
            f"got shape {T.shape}"
        )
    check_finite(T, name)
    R = T[..., :3, :3]
    with np.errstate(over="ignore", invalid="ignore"):
        err = np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max(axis=(-1, -2))
        det = np.linalg.det(R) if R.size else np.ones(R.shape[:-2])
    row = np.abs(T[..., 3, :] - [0.0, 0.0, 0.0, 1.0]).max(axis=-1) if T.size else err
    bad = ~(err <= 1e-6) | (row > 1e-12) | ~(det > 0)
    if np.any(bad):
        b = np.unravel_index(int(np.flatnonzero(bad)[0]), bad.shape) if bad.ndim else ()
        at = f"{name}[{', '.join(map(str, b))}]" if b else name
        raise InputError(
            f"{at} must be a rigid transform: rotation part orthonormal with det +1 (to 1e-6) "
            f"and last row [0, 0, 0, 1]; got {show_matrix(T[b])}"
        )
    return T


def show_matrix(M: np.ndarray) -> str:
    """A matrix for a message: its entries to 6 significant digits, at most 120 characters."""
    return brief([[float(f"{v:.6g}") for v in row] for row in np.asarray(M)], 120)


def joint_array(robot: Robot, q: Any, name: str = "q") -> tuple[np.ndarray, tuple[int, ...]]:
    """Validate a joint-space array of shape ``(n,)`` or ``(..., n)``.

    Returns the values flattened to a C-contiguous ``(N, n)`` array and the batch shape.
    """
    arr = as_float_array(q, name)
    n = robot.n
    if arr.ndim == 0 or arr.shape[-1] != n:
        raise InputError(
            f"{name} must have shape ({n},) or (..., {n}) for robot {brief(robot.name, 40)} "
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
        return empty(shape)  # np.empty; a large one on memory an earlier result released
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


def per_joint(robot: Robot, x: Any, name: str) -> np.ndarray:
    """A value for each joint, ``(n,)``: n numbers, or one number for every joint (as
    the controllers' gains and ``tau_max`` take it)."""
    arr = as_float_array(x, name)
    if arr.ndim == 0:
        arr = np.full(robot.n, float(arr))
    elif arr.shape != (robot.n,):
        raise InputError(
            f"{name} must be one number for every joint or one per joint, shape ({robot.n},) "
            f"for robot {brief(robot.name, 40)}; got shape {arr.shape}"
        )
    check_finite(arr, name)
    return np.ascontiguousarray(arr)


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
        names = ", ".join(brief(x, 30) for x in robot.link_names[:12])
        more = f" and {robot.n - 12} more" if robot.n > 12 else ""
        raise InputError(
            f"robot {brief(robot.name, 40)} has no link named {brief(link, 40)}; links: "
            f"{names}{more}"
        )
    if isinstance(link, (bool, np.bool_)) or not isinstance(link, (int, np.integer)):
        raise InputError(f"link must be a link number 1..{robot.n} or a name; got {brief(link)}")
    if not 0 <= int(link) <= robot.n:
        raise InputError(
            f"link must be between 1 and {robot.n} for robot {brief(robot.name, 40)} (0 is the "
            "base); "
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
    if isinstance(rows, slice):
        items: list[Any] = list(range(m))[rows]
        if not items:
            raise InputError(f"{name}: the slice {rows} selects no row of {m}")
    elif isinstance(rows, str):
        if len(rows) > 200:
            raise InputError(f"{name}: too long ({len(rows)} characters): {brief(rows)}")
        items = [r.strip() for r in rows.split(",") if r.strip()]
    else:
        try:
            items = (
                list(np.asarray(rows).ravel())
                if not isinstance(rows, (list, tuple))
                else list(rows)
            )
        except Exception:  # pragma: no cover - np.asarray accepts nearly anything
            raise InputError(f"{name} must be row names or indices; got {brief(rows)}") from None
        if items and all(isinstance(r, (bool, np.bool_)) for r in items):
            if len(items) != m:
                raise InputError(
                    f"{name} as a mask must have {m} entries (one per task row); got {len(items)}"
                )
            items = [i for i, keep in enumerate(items) if keep]
            if not items:
                raise InputError(f"{name}: the mask selects no row")
    if len(items) > m:
        raise InputError(
            f"{name}: {len(items)} rows asked for, but there are only {m}; some repeat"
        )
    out: list[int] = []
    for r in items:
        if isinstance(r, (str, np.str_)):
            key = str(r).strip().lower()
            if key not in _ROW_ALIASES or m != 6:
                known = ", ".join(TWIST_ROWS)
                raise InputError(
                    f"{name}: unknown task row {brief(r, 30)}; rows of a twist are {known} "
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
            raise InputError(f"{name}: a row must be a name or an integer index; got {brief(r)}")
    if not out:
        raise InputError(f"{name}: no task row selected (got {brief(rows)})")
    seen: set[int] = set()
    repeated = {i for i in out if i in seen or seen.add(i)}  # type: ignore[func-returns-value]
    dup = sorted(TWIST_ROWS[i] if m == 6 else str(i) for i in repeated)
    if dup:
        raise InputError(f"{name}: rows repeated: {', '.join(dup)}")
    return tuple(out)


def row_labels(rows: tuple[int, ...], m: int = 6) -> list[str]:
    """Names of the selected rows (twist names for m = 6, else ``row i``)."""
    return [TWIST_ROWS[i] if m == 6 else f"row {i}" for i in rows]
