"""The pieces of the fuzz suite (tests/test_fuzz_*.py): the classes of values each kind of
argument is tried with, how a call of a public function is made from them, and what its
outcome must be.

An outcome is good when it is one of
- an :class:`armkit.ArmkitError` whose message is one reasonable line (at most
  ``MAX_MESSAGE`` characters), or
- a result whose every float is finite (but the documented infinities: the radius of a
  force ellipsoid along a direction the structure holds, a capacity no joint limits), of
  the shape the function promises, whose flags are true (``exact``, ``success``,
  ``is_singular``, ``feasible``, ``reached``: checked against the numbers themselves),

and no warning was issued on the way (NumPy's "overflow encountered" and the like mean a
NaN or an infinity was made somewhere; armkit's own PhysicallyImplausibleWarning is the
only one allowed, about a model). Anything else fails the test with the function, the
argument and the class of value that did it.
"""

from __future__ import annotations

import dataclasses
import decimal
import fractions
import math
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import armkit

MAX_MESSAGE = 600

DATA = Path(__file__).parent / "data"


# ---------------------------------------------------------------------------- the robots
@dataclasses.dataclass
class Ctx:
    """A robot and valid arguments for it."""

    robot: armkit.Robot
    n: int
    q: np.ndarray  # (n,)
    Q: np.ndarray  # (3, n)
    T: np.ndarray  # fk(q), (4, 4)
    J: np.ndarray  # jacobian(q), (6, n)


_CTX: dict[str, Ctx] = {}


def ctx(name: str) -> Ctx:
    """Valid arguments for a robot: a built-in name, ``"panda-urdf"`` (a general chain
    read from URDF) or ``"chain-30"`` (a random chain of 30 joints, long enough for the
    articulated-body forward dynamics)."""
    if name not in _CTX:
        if name == "panda-urdf":
            robot = armkit.load(DATA / "urdf" / "panda.urdf", tip="panda_hand_tcp")
        elif name == "chain-30":
            from conftest import random_chain

            robot = random_chain(30, n=30)
        else:
            robot = armkit.load(name)
        q = robot.random_q(seed=5)
        _CTX[name] = Ctx(
            robot=robot,
            n=robot.n,
            q=q,
            Q=robot.random_q(3, seed=6),
            T=armkit.fk(robot, q),
            J=armkit.jacobian(robot, q),
        )
    return _CTX[name]


# ------------------------------------------------------------------ classes of values
Values = list[tuple[str, Any]]


def _masked(x: np.ndarray, hide: bool) -> np.ndarray:
    mask = np.zeros(x.shape, dtype=bool)
    if hide:
        mask.flat[0] = True
    return np.ma.masked_array(x, mask=mask)


def arrays_like(valid: np.ndarray) -> Values:
    """Every class of array value, built around a valid float array ``valid`` of shape
    ``(..., k)``: other dtypes, shapes, scales and special values, and things that are
    not arrays."""
    k = valid.shape[-1] if valid.ndim else 1
    ro = valid.copy()
    ro.setflags(write=False)
    wide = np.zeros((*valid.shape[:-1], 2 * k))
    wide[..., ::2] = valid
    out: Values = [
        ("valid", valid),
        ("list", valid.tolist()),
        ("tuple", tuple(valid.tolist())) if valid.ndim == 1 else ("nested list", valid.tolist()),
        ("int64", np.round(valid).astype(np.int64)),
        ("uint8", np.abs(np.round(valid)).astype(np.uint8)),
        ("float32", valid.astype(np.float32)),
        ("float16", valid.astype(np.float16)),
        ("longdouble", valid.astype(np.longdouble)),
        ("big-endian float64", valid.astype(">f8")),
        ("read-only", ro),
        ("strided view", wide[..., ::2]),
        ("Fortran order", np.asfortranarray(np.broadcast_to(valid, (2, *valid.shape)))),
        ("fractions", np.array([fractions.Fraction(1, 3)] * k, dtype=object)),
        ("decimals", np.array([decimal.Decimal("0.25")] * k, dtype=object)),
        ("masked, nothing hidden", _masked(valid, False)),
        ("masked, an entry hidden", _masked(valid, True)),
        ("zeros", np.zeros_like(valid)),
        ("negative zero", -np.zeros_like(valid)),
        ("subnormal 1e-320", np.full(valid.shape, 1e-320)),
        ("tiny 1e-300", np.full(valid.shape, 1e-300)),
        ("1e154", np.full(valid.shape, 1e154)),
        ("1e200", np.full(valid.shape, 1e200)),
        ("1e300", np.full(valid.shape, 1e300)),
        ("1e308", np.full(valid.shape, 1e308)),
        ("+-1.7e308", np.where(np.arange(valid.size).reshape(valid.shape) % 2, 1.7e308, -1.7e308)),
        (
            "mixed scales 1e300 and 1e-300",
            np.where(np.arange(k) % 2, 1e300, 1e-300) * np.ones_like(valid),
        ),
        ("nan", np.where(np.arange(k) == 0, np.nan, valid)),
        ("inf", np.where(np.arange(k) == k - 1, np.inf, valid)),
        ("-inf", np.full(valid.shape, -np.inf)),
        ("longdouble beyond float64", np.full(valid.shape, np.longdouble(10) ** 400)),
        ("python int 10**400", [10**400] * k),
        ("complex", valid + 1j),
        ("complex, zero imaginary", valid + 0j),
        ("bool", np.ones(valid.shape, dtype=bool)),
        ("python bools", [True] * k),
        ("datetime64", np.zeros(valid.shape, dtype="datetime64[s]")),
        ("timedelta64", np.zeros(valid.shape, dtype="timedelta64[s]")),
        ("strings", np.array(["1"] * k)),
        ("bytes", np.array([b"1"] * k)),
        ("structured", np.zeros(k, dtype=[("x", float), ("y", float)])),
        ("object mixed", np.array(["a", 1.0] + [0.0] * max(k - 2, 0), dtype=object)),
        ("None in a list", [None] * k),
        ("ragged list", [[0.0] * k, [0.0]]),
        ("ragged: the last row short", [*valid.tolist()[:-1], valid.tolist()[-1][:-1]])
        if valid.ndim >= 2
        else ("ragged: a list in a row", [*valid.tolist()[:-1], [valid.tolist()[-1]] * 2]),
        ("one too few", valid[..., :-1]),
        ("one too many", np.concatenate([valid, valid[..., :1]], axis=-1)),
        ("scalar", 0.5),
        ("0-d array", np.array(0.5)),
        ("empty list", []),
        ("empty batch", np.zeros((0, k))),
        ("batch (3, 1, ...)", np.broadcast_to(valid, (3, 1, *valid.shape)).copy()),
        ("None", None),
        ("string", "puma560"),
        ("dict", {"q": 1}),
        ("set", {1, 2}),
        ("object", object()),
        ("generator", (x for x in range(k))),
        ("huge batch of one row", np.zeros((1, 1, 1, 1, 1, 1, 1, 1, k))),
    ]
    return out


NUMBER_VALUES: Values = [
    ("zero", 0.0),
    ("negative", -1.0),
    ("tiny 1e-300", 1e-300),
    ("subnormal", 5e-324),
    ("1e300", 1e300),
    ("1.7e308", 1.7e308),
    ("nan", math.nan),
    ("inf", math.inf),
    ("-inf", -math.inf),
    ("True", True),
    ("string", "1"),
    ("None", None),
    ("list", [1.0]),
    ("complex", 1 + 1j),
    ("float32", np.float32(0.5)),
    ("0-d array", np.array(0.5)),
    ("1-d array", np.array([0.5])),
    ("int", 2),
    ("numpy int", np.int64(3)),
    ("fraction", fractions.Fraction(1, 2)),
    ("decimal", decimal.Decimal("0.5")),
    ("python int 10**400", 10**400),
    ("object", object()),
]

FLAG_VALUES: Values = [
    ("True", True),
    ("False", False),
    ("numpy True", np.True_),
    ("'no'", "no"),
    ("'False'", "False"),
    ("0", 0),
    ("1", 1),
    ("None", None),
    ("[True]", [True]),
    ("numpy array", np.array([True, False])),
]

COUNT_VALUES: Values = [
    ("0", 0),
    ("1", 1),
    ("3", 3),
    ("numpy 2", np.int64(2)),
    ("-5", -5),
    ("2.5", 2.5),
    ("True", True),
    ("'abc'", "abc"),
    ("None", None),
    ("2**70", 2**70),
    ("10**12", 10**12),
    ("nan", math.nan),
]

SEED_VALUES: Values = [*COUNT_VALUES, ("2**32", 2**32), ("-1", -1)]

ROWS_VALUES: Values = [
    ("None", None),
    ("'x,y,z'", "x,y,z"),
    ("'position'", "position"),
    ("'orientation'", "orientation"),
    ("'vx,wz'", "vx,wz"),
    ("indices", [0, 1, 2]),
    ("numpy indices", np.array([0, 5])),
    ("mask", [True, True, True, False, False, False]),
    ("slice", slice(0, 3)),
    ("empty slice", slice(3, 3)),
    ("'wx'", "wx"),
    ("'bogus'", "bogus"),
    ("''", ""),
    ("[]", []),
    ("repeated", [0, 0]),
    ("7", 7),
    ("-1", -1),
    ("[1.5]", [1.5]),
    ("long string", "x," * 300),
    ("100 indices", list(range(100))),
    ("mask of 5", [True] * 5),
    ("all-False mask", [False] * 6),
    ("True", True),
    ("dict", {"x": 1}),
    ("object", object()),
]

LINK_VALUES: Values = [
    ("None", None),
    ("1", 1),
    ("numpy 2", np.int64(2)),
    ("0 (the base)", 0),
    ("-1", -1),
    ("n + 1", 99),
    ("True", True),
    ("1.5", 1.5),
    ("'nope'", "nope"),
    ("''", ""),
    ("[1]", [1]),
    ("long name", "l" * 5000),
    ("object", object()),
]

STRING_VALUES: Values = [
    ("None", None),
    ("''", ""),
    ("'x'", "x"),
    ("5", 5),
    ("long", "n" * 100_000),
    ("non-ASCII", "bras articul\u00e9 \u2013 \u00b5"),
    ("surrogate", "\udcff"),
    ("NUL", "a\x00b"),
    ("bytes", b"abc"),
    ("list", ["a"]),
]


def junk() -> Values:
    """Values of no kind at all (for an argument armkit does not know)."""
    return [
        ("None", None),
        ("nan", math.nan),
        ("'x'", "x"),
        ("object", object()),
        ("complex", 1j),
        ("True", True),
        ("[]", []),
    ]


# ------------------------------------------------------------------------ one attempt
class Bad(AssertionError):
    """An outcome the fuzz suite does not accept."""


def attempt(label: str, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[str, Any]:
    """Call ``fn(*args, **kwargs)``: ``("error", exception)`` for an ArmkitError with a
    reasonable message, ``("ok", result)`` otherwise; raise Bad for anything else (another
    exception, a warning, an overlong message)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # an object another test left open may be collected here and warn; it is not fn's
        warnings.simplefilter("ignore", ResourceWarning)
        try:
            result = fn(*args, **kwargs)
        except armkit.ArmkitError as e:
            outcome: tuple[str, Any] = ("error", e)
        except Exception as e:
            raise Bad(f"{label}: {type(e).__name__}: {str(e)[:300]}") from e
        else:
            outcome = ("ok", result)
    noise = [
        f"{w.category.__name__}: {str(w.message)[:200]}"
        for w in caught
        if not issubclass(w.category, armkit.PhysicallyImplausibleWarning)
    ]
    if noise:
        raise Bad(f"{label}: warned {noise}")
    if outcome[0] == "error":
        msg = str(outcome[1])
        if not msg or len(msg) > MAX_MESSAGE:
            raise Bad(f"{label}: a message of {len(msg)} characters: {msg[:200]!r}...")
    return outcome


# -------------------------------------------------------------------- finite results
#: Fields that may be infinite by their documentation.
MAY_BE_INFINITE = {("ForceEllipsoid", "radii"), ("Capacity", "value")}


def check_finite(label: str, x: Any, where: str = "result", seen: set[int] | None = None) -> None:
    """Raise Bad if a float in ``x`` (arrays, dataclass fields, tuples ...) is NaN or
    infinite, but where MAY_BE_INFINITE says it may be."""
    seen = set() if seen is None else seen
    if id(x) in seen:
        return
    seen.add(id(x))
    if isinstance(x, np.ndarray):
        if x.dtype.kind in "fc" and not np.all(np.isfinite(x)):
            raise Bad(f"{label}: {where} has NaN or infinite entries: {np.ravel(x)[:8]}")
        if x.dtype == object:
            for i, v in enumerate(x.ravel()[:50]):
                check_finite(label, v, f"{where}[{i}]", seen)
    elif isinstance(x, (float, np.floating)):
        if not math.isfinite(float(x)):
            raise Bad(f"{label}: {where} is {x}")
    elif isinstance(x, armkit.Robot):
        packed = x.packed.copy()
        packed[1:, 40:42] = 0.0  # joint limits: +-inf stands for none
        check_finite(label, packed, f"{where}.packed", seen)
    elif dataclasses.is_dataclass(x) and not isinstance(x, type):
        for f in dataclasses.fields(x):
            if (type(x).__name__, f.name) in MAY_BE_INFINITE:
                v = getattr(x, f.name)
                if np.any(np.isnan(np.asarray(v, dtype=float))):
                    raise Bad(f"{label}: {where}.{f.name} is NaN")
                continue
            check_finite(label, getattr(x, f.name), f"{where}.{f.name}", seen)
    elif isinstance(x, (tuple, list)):
        for i, v in enumerate(x):
            check_finite(label, v, f"{where}[{i}]", seen)


# ------------------------------------------------------------------- true flags
def _residual(J: np.ndarray, x: np.ndarray, q: np.ndarray) -> tuple[float, float]:
    """``(|J q - x|, max(|x|, s_max |q|))`` for one matrix, computed at scale (J, x and q
    divided by their largest entries) so that nothing overflows; both divided by the same
    factor, so their ratio is right."""
    sJ = float(np.abs(J).max()) or 1.0
    sx = float(np.abs(x).max()) or 1.0
    sq = float(np.abs(q).max()) or 1.0
    Js, xs, qs = J / sJ, x / sx, q / sq
    # J q - x = sx (Js qs (sJ sq / sx) - xs)
    ratio = sJ * sq / sx
    if not math.isfinite(ratio) or ratio > 1e300:  # x negligible beside J q
        r = np.linalg.norm(Js @ qs)
        return r, np.linalg.svd(Js, compute_uv=False)[0] * np.linalg.norm(qs)
    r = np.linalg.norm(Js @ qs * ratio - xs)
    smax = np.linalg.svd(Js, compute_uv=False)[0]
    return float(r), float(max(np.linalg.norm(xs), smax * np.linalg.norm(qs) * ratio))


def check_velocity_solution(label: str, sol: Any, J: Any, xdot: Any) -> None:
    """``exact`` is true: the residual of ``J qdot = xdot``, recomputed, is within 1e-9 of
    the scale when exact (with a factor 100 for the rounding of two computations), and
    above 1e-11 of it when not."""
    Jm = np.asarray(J, dtype=float)
    x = np.broadcast_to(np.asarray(xdot, dtype=float), (*sol.shape, Jm.shape[-2]))
    Jb = np.broadcast_to(Jm, (*sol.shape, *Jm.shape[-2:]))
    exact = np.broadcast_to(np.asarray(sol.exact), sol.shape)
    method = np.broadcast_to(np.asarray(sol.method), sol.shape)
    qdot = sol.qdot
    for idx in np.ndindex(*sol.shape):
        r, scale = _residual(Jb[idx], x[idx], qdot[idx])
        if exact[idx] and not r <= 1e-7 * scale + 1e-300:
            raise Bad(f"{label}: exact=True but |J qdot - xdot| = {r:.3g} of scale {scale:.3g}")
        if not exact[idx] and method[idx] != "damped" and r < 1e-11 * scale:
            raise Bad(f"{label}: exact=False but the residual is {r:.3g} of {scale:.3g}")


def check_report(label: str, rep: Any) -> None:
    """A singularity report agrees with itself: the rank counts the singular values above
    the tolerance, lost directions are orthogonal to J's columns, null motions move
    nothing."""
    s = rep.singular_values
    if rep.rank != int(np.count_nonzero(s > rep.tolerance)):
        raise Bad(f"{label}: rank {rep.rank} but singular values {s} over {rep.tolerance}")
    if rep.is_singular != (rep.rank < len(s)):
        raise Bad(f"{label}: is_singular={rep.is_singular} at rank {rep.rank} of {len(s)}")
    J = rep.jacobian
    scale = float(np.abs(J).max()) or 1.0
    # |u^T J| and |J v| are singular values at or below the tolerance (and rounding)
    bound = (rep.tolerance + 1e-12 * s[0]) / scale * (1 + 1e-9) if s.size else 1e-12
    if rep.lost_directions.size:
        worst = np.linalg.norm(rep.lost_directions.T @ (J / scale), axis=1).max()
        if worst > bound:
            raise Bad(f"{label}: a lost direction moves: |u^T J| = {worst * scale:.3g}")
    if rep.null_motions.size:
        worst = np.linalg.norm((J / scale) @ rep.null_motions, axis=0).max()
        if worst > bound:
            raise Bad(f"{label}: a null motion moves something: |J v| = {worst * scale:.3g}")


def check_ik(
    label: str, res: Any, robot: armkit.Robot, T_target: Any, link: Any, point: Any
) -> None:
    """``success`` is true: fk of the answer is within tol of the target on the rows asked."""
    if link is not None or point is not None:
        return  # the frame's pose needs fk_all; the end-effector case is checked
    T = armkit.fk(robot, res.q)
    e = armkit.pose_error(np.broadcast_to(T_target, T.shape), T)
    names = ("vx", "vy", "vz", "wx", "wy", "wz")
    idx = [names.index(r) for r in res.rows]
    err = np.linalg.norm(e[..., idx], axis=-1)
    success = np.asarray(res.success)
    if np.any(success & ~(err <= res.tol * (1 + 1e-6) + 1e-12)):
        raise Bad(f"{label}: success=True at a pose error {np.max(err[success]):.3g}")
    if np.any(np.abs(np.asarray(res.error) - err) > 1e-9 + 1e-6 * err):
        raise Bad(f"{label}: error {res.error} but fk(q) is off by {err}")


def check_capacity(label: str, cap: Any) -> None:
    if cap.feasible and np.any(np.abs(cap.tau) > cap.tau_max * (1 + 1e-9) + 1e-12):
        raise Bad(f"{label}: feasible but |tau| {np.abs(cap.tau)} over {cap.tau_max}")
    if cap.value < 0 or math.isnan(cap.value):
        raise Bad(f"{label}: capacity {cap.value}")
