"""The single-configuration fast path (``armkit._dispatch.fast``, the C caller
``armkit._fastcall.Kernel``): the same numbers as the batch path, bit for bit; anything it
cannot take goes back to the general path (None), never a wrong number; nothing given to
it, however wrong, can crash the interpreter; and calls from several threads give the
serial results."""

from __future__ import annotations

import subprocess
import sys
import threading

import numpy as np
import pytest

import armkit
from armkit import _dispatch

ROBOT = armkit.load("panda")  # 7 joints, modified DH, a tool
N = ROBOT.n
RNG = np.random.default_rng(3)
Q, QD, X = ROBOT.random_q(seed=3), RNG.normal(size=N), RNG.normal(size=N)
F = RNG.normal(size=6)
INPUTS = {  # the inputs of each single-call entry
    "fk": (Q,),
    "jacobian": (Q,),
    "mass_matrix": (Q,),
    "christoffel": (Q,),
    "coriolis_matrix": (Q, QD),
    "inverse_dynamics": (Q, QD, X),
    "forward_dynamics": (Q, QD, X),
    "articulated_forward_dynamics": (Q, QD, X),  # (a long chain's; here on the Panda)
    "inverse_dynamics_derivatives": (Q, QD, X),
    "forward_dynamics_derivatives": (Q, QD, X),
    "jacobian_derivative": (Q, QD),
    "linear_model": (Q, QD),
    "gravity_torques": (Q,),
    "joint_torques": (Q, F),
    "kinetic_energy": (Q, QD),
    "potential_energy": (Q,),
    "regressor": (Q, QD, X),
    "regressor_armature": (Q, QD, X),
    "regressor_friction": (Q, QD, X),
    "regressor_friction_armature": (Q, QD, X),
}


def batch_of_one(name, inputs):
    """The same quantity through the batch path (a batch of one configuration)."""
    if name == "linear_model":  # linearize's general path (lists: not the fast path's)
        lm = armkit.linearize(ROBOT, *(list(x) for x in inputs))
        below = np.zeros((2, 3 * N))
        below[0, :N] = lm.tau0
        return np.concatenate([np.hstack([lm.A, lm.B]), below]).reshape(2, N + 1, 3, N)
    rows = [x[None] for x in inputs]
    if name == "articulated_forward_dynamics":  # the articulated bodies' batch kernel
        from armkit._dispatch import kernels

        out = np.empty((1, ROBOT.n))
        assert kernels().aba.forward_dynamics(ROBOT.packed, *rows, np.zeros((1, 6)), out) == 0
        return out[0]
    if name.startswith("regressor"):  # the entries of one function, its columns (n, n, p / n)
        options = {"friction": "friction" in name, "armature": "armature" in name}
        return armkit.regressor(ROBOT, *rows, **options)[0].reshape(ROBOT.n, ROBOT.n, -1)
    result = getattr(armkit, name)(ROBOT, *rows)
    if isinstance(result, tuple):  # the derivatives: the fast path gives them stacked
        return np.stack([r[0] for r in result])
    return result[0]


def test_the_c_extension_is_built_and_every_entry_has_inputs():
    """armkit builds ``armkit._fastcall`` at install when a C compiler is there (CI has
    gcc); without it single calls still work, through a Python stand-in (below)."""
    assert _dispatch.COMPILED, "armkit._fastcall is missing: reinstall with a C compiler"
    from armkit._kernels import entry

    assert set(INPUTS) == set(entry.declared())
    for name, (_, inputs, _) in entry.ENTRIES.items():
        assert [len(x) for x in INPUTS[name]] == [ROBOT.n if k == entry.N else k for k in inputs]


@pytest.mark.parametrize("name", sorted(INPUTS))
def test_the_fast_path_equals_the_batch_path_bit_for_bit(name):
    fast = _dispatch.fast[name](ROBOT.packed, *INPUTS[name])
    assert fast is not None
    np.testing.assert_array_equal(fast, batch_of_one(name, INPUTS[name]))
    stand_in = _dispatch.PythonKernel(lambda: _compiled(name))
    np.testing.assert_array_equal(stand_in(ROBOT.packed, *INPUTS[name]), fast)


def _compiled(name):
    from armkit._kernels import entry

    return entry.compiled(name)


def test_inputs_the_fast_path_does_not_take_go_back_to_the_caller():
    read_only = Q.copy()
    read_only.setflags(write=False)
    nan = Q.copy()
    nan[3] = np.nan
    misfits = {
        "a list": Q.tolist(),
        "float32": Q.astype(np.float32),
        "a batch": Q[None],
        "strided": np.repeat(Q, 2)[::2],
        "too short": Q[:-1],
        "a NaN": nan,
        "a subclass": Q.view(np.ma.MaskedArray),
    }
    for name, inputs in INPUTS.items():
        k = _dispatch.fast[name]
        for what, bad in misfits.items():
            assert k(ROBOT.packed, bad, *inputs[1:]) is None, (name, what)
        assert k(ROBOT.packed, read_only, *inputs[1:]) is not None  # read-only is fine
        assert k(ROBOT.packed) is None  # too few inputs
        assert k(ROBOT.packed, *inputs, Q) is None  # too many
        assert k(ROBOT.packed.tolist(), *inputs) is None  # the model not an array
        assert k(ROBOT.packed[:, :10].copy(), *inputs) is None  # not a packed robot
        assert k(ROBOT.packed[:3].copy(), *inputs) is None  # rows that do not match n
        assert k(ROBOT.packed, *inputs, extra=1) is None
    # finite inputs whose results overflow: the Stanford arm's prismatic joint 3 out at
    # 1e307 m, or joint rates of 1e200 rad/s (their squares)
    stanford = armkit.load("stanford")
    far, fast_rates = np.zeros(6), np.full(6, 1e200)
    far[2] = 1e307
    for name, args in [("mass_matrix", (far,)),
                       ("inverse_dynamics", (np.zeros(6), fast_rates, np.zeros(6)))]:  # fmt: skip
        assert _dispatch.fast[name](stanford.packed, *args) is None, name
    # a robot without inertial parameters: the dynamics kernels refuse it
    bare = armkit.Robot.from_dh([{"a": 1.0}, {"a": 1.0}], convention="standard")
    assert _dispatch.fast["mass_matrix"](bare.packed, np.zeros(2)) is None
    assert _dispatch.fast["fk"](bare.packed, np.zeros(2)) is not None


def test_the_packed_robot_is_read_only():
    with pytest.raises(ValueError, match="read-only"):
        ROBOT.packed[0, 0] = 3.0


HOSTILE = r"""
import numpy as np
import warnings
warnings.simplefilter("ignore")  # (each failed bind warns)
from armkit._fastcall import Kernel
from armkit._dispatch import fast
import armkit

r = armkit.load("panda")
q = np.zeros(7)
results = []
def attempt(f, *a, **kw):
    try:
        results.append(f(*a, **kw))
    except Exception as e:
        results.append(type(e).__name__)
# a model whose n disagrees with its rows, huge n, a 1-row model, garbage floats
m = np.array(r.packed)
m[0, 0] = 1e6
attempt(fast["jacobian"], m, q)
attempt(fast["christoffel"], np.zeros((2000, 48)), np.zeros(1999))
attempt(fast["fk"], np.zeros((1, 48)), np.zeros(0))
attempt(fast["mass_matrix"], np.full((8, 48), np.nan), q)
attempt(fast["mass_matrix"], np.full((8, 48), 1e308), q)
attempt(fast["fk"], np.random.default_rng(0).normal(size=(8, 48)) * 1e3, q)
# Kernels whose loader gives something else, or a spec that does not fit the cfunc
from armkit._kernels import entry
fk = entry.compiled("fk")[0]
for spec in [((-1,), (4, 4, 4, 4, 4)), ((-3,), (4,)), ((-1, -1, -1, -1), (1,)), ((65,), (1,)),
             ("ab", (1,)), ((-1,), None)]:
    attempt(Kernel(lambda: (fk, *spec)), r.packed, q)
for loader in [lambda: 12345, lambda: "fk", lambda: fast, lambda: (12345, (-1,), (4, 4)),
               lambda: (fast, (-1,), (4, 4)), lambda: (fk, (-1,)), lambda: 1 / 0]:
    attempt(Kernel(loader), r.packed, q)
attempt(Kernel, lambda: None, 5)
from numba import cfunc, types
wrong = cfunc(types.int64(types.CPointer(types.float64), types.int64))(lambda p, n: 0)
attempt(Kernel(lambda: (wrong, (-1,), (4, 4))), r.packed, q)
# a real kernel behind a spec that does not match it: the kernel refuses the sizes
for spec in [((-1,), (-1, -1, -1)), ((-1,), (2,)), ((6,), (4, 4)), ((-1, -1, -1), (1,))]:
    attempt(Kernel(lambda: (fk, *spec)), r.packed, *([q] * len(spec[0])))
attempt(Kernel(lambda: (entry.compiled("inverse_dynamics")[0], (-1,), (-1,))), r.packed, q)
attempt(Kernel(lambda: (entry.compiled("christoffel")[0], (-1,), (2, 2))), r.packed, q)
print("survived", len(results), results)
"""


def test_no_call_can_crash_the_interpreter():
    run = subprocess.run([sys.executable, "-c", HOSTILE], capture_output=True, text=True,
                         timeout=600)  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.startswith("survived"), run.stdout
    tail = run.stdout
    # every misfit above came back as None or as a Python exception, never as a number
    assert "array(" not in tail, tail


def test_calls_from_several_threads_give_the_serial_results():
    robots = [armkit.load("panda"), armkit.load("puma560")]
    cases = []
    for r in robots:
        for s in range(20):
            q = r.random_q(seed=s)
            qd = np.random.default_rng(s).normal(size=r.n)
            cases.append((r, q, qd))

    def all_of(r, q, qd):
        return [armkit.fk(r, q), armkit.jacobian(r, q), armkit.mass_matrix(r, q),
                armkit.inverse_dynamics(r, q, qd, qd), armkit.forward_dynamics(r, q, qd, qd),
                armkit.coriolis_matrix(r, q, qd), armkit.gravity_torques(r, q)]  # fmt: skip

    serial = [all_of(*c) for c in cases]
    got: dict[int, list] = {}
    errors: list[BaseException] = []

    def worker(t):
        try:
            for _ in range(20):
                for i, c in enumerate(cases):
                    if i % 4 == t:
                        got[i] = all_of(*c)
        except BaseException as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=worker, args=(t,)) for t in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for i, expected in enumerate(serial):
        for a, b in zip(got[i], expected, strict=True):
            np.testing.assert_array_equal(a, b)


def test_without_the_extension_single_calls_take_the_python_stand_in():
    """A Python that cannot import ``armkit._fastcall`` (as without a C compiler) gives the
    same numbers and the same errors."""
    code = """
import sys
sys.modules["armkit._fastcall"] = None  # import armkit._fastcall now raises ImportError
import numpy as np
import armkit
from armkit import _dispatch
assert not _dispatch.COMPILED and isinstance(_dispatch.fast["fk"], _dispatch.PythonKernel)
r = armkit.load("panda")
rng = np.random.default_rng(3)
q, qd, x = r.random_q(seed=3), rng.normal(size=r.n), rng.normal(size=r.n)
out = [armkit.fk(r, q), armkit.jacobian(r, q), armkit.mass_matrix(r, q),
       armkit.christoffel(r, q), armkit.coriolis_matrix(r, q, qd),
       armkit.inverse_dynamics(r, q, qd, x), armkit.forward_dynamics(r, q, qd, x)]
try:
    armkit.inverse_dynamics(r, np.full(r.n, np.nan), qd, x)
except armkit.InputError as e:
    print("error:", e, flush=True)
np.save(sys.stdout.buffer, np.concatenate([a.ravel() for a in out]))
"""
    import io

    run = subprocess.run([sys.executable, "-c", code], capture_output=True, check=True)
    head, _, data = run.stdout.partition(b"\n")
    assert head.startswith(b"error: q must be finite")
    got = np.load(io.BytesIO(data))
    expected = [armkit.fk(ROBOT, Q), armkit.jacobian(ROBOT, Q), armkit.mass_matrix(ROBOT, Q),
                armkit.christoffel(ROBOT, Q), armkit.coriolis_matrix(ROBOT, Q, QD),
                armkit.inverse_dynamics(ROBOT, Q, QD, X),
                armkit.forward_dynamics(ROBOT, Q, QD, X)]  # fmt: skip
    np.testing.assert_array_equal(got, np.concatenate([a.ravel() for a in expected]))


def test_the_c_caller_reads_the_signature_numba_gives_a_cfunc():
    """The C caller checks a cfunc's signature by numba's private ``CFunc._sig`` before it
    calls its address: this fails when numba renames it or prints it otherwise (then the
    C caller hands every call to the Python one, below, and single calls are slower)."""
    from armkit import _fastcall
    from armkit._kernels import entry

    for name in INPUTS:
        assert str(entry.compiled(name)[0]._sig) == _fastcall.SIGNATURE, name
        kernel = _dispatch.fast[name]
        assert kernel(ROBOT.packed, *INPUTS[name]) is not None
        assert kernel.bound and not kernel.failed, name


def test_a_failed_bind_hands_the_call_to_the_python_caller():
    from armkit._fastcall import Kernel

    from armkit._kernels import entry

    class NotACfunc:  # what a numba that changed its CFunc would look like to the C caller
        address = entry.compiled("fk")[0].address

    python = _dispatch.PythonKernel(lambda: entry.compiled("fk"))
    k = Kernel(lambda: (NotACfunc(), (-1,), (4, 4)), python)
    with pytest.warns(RuntimeWarning, match="could not bind"):
        T = k(ROBOT.packed, Q)
    np.testing.assert_array_equal(T, armkit.fk(ROBOT, Q))
    assert k.failed and not k.bound
    np.testing.assert_array_equal(k(ROBOT.packed, Q), T)  # and every later call, no warning
    alone = Kernel(lambda: (NotACfunc(), (-1,), (4, 4)))  # no fallback: the general path
    with pytest.warns(RuntimeWarning):
        assert alone(ROBOT.packed, Q) is None


def test_threads_binding_at_once_keep_one_cfunc():
    """Many threads make their first call of a fresh Kernel at once (the loader gives up
    the GIL, as numba compiling does): every call gives the result, the Kernel is bound
    once, and the cfunc the losers loaded is released (its reference count is back)."""
    import sys
    import time

    from armkit._fastcall import Kernel

    from armkit._kernels import entry

    expected = armkit.mass_matrix(ROBOT, Q)  # (the API's own Kernel bound: its reference)
    cf = entry.compiled("mass_matrix")[0]
    before = sys.getrefcount(cf)

    def slow_loader():
        time.sleep(0.05)  # every thread is in here before the first returns
        return cf, (-1,), (-1, -1)

    k = Kernel(slow_loader)
    results = [None] * 8

    def first_call(i):
        results[i] = k(ROBOT.packed, Q)

    threads = [threading.Thread(target=first_call, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        np.testing.assert_array_equal(r, expected)
    assert sys.getrefcount(cf) == before + 1  # the Kernel's one reference
    k = None  # the Kernel goes, and its reference with it
    assert sys.getrefcount(cf) == before


LEAKS = r"""
import sys, time, tracemalloc
import numpy as np
import armkit
from armkit import _dispatch
r = armkit.load("panda")
n = r.n
rng = np.random.default_rng(0)
q, qd, x, F = r.random_q(seed=1), rng.normal(size=n), rng.normal(size=n), rng.normal(size=6)
args = {"fk": (q,), "jacobian": (q,), "mass_matrix": (q,), "christoffel": (q,),
        "coriolis_matrix": (q, qd), "inverse_dynamics": (q, qd, x),
        "forward_dynamics": (q, qd, x), "gravity_torques": (q,), "joint_torques": (q, F),
        "kinetic_energy": (q, qd), "potential_energy": (q,)}
calls = [(_dispatch.fast[name], (r.packed, *a)) for name, a in args.items()]
rounds = int(sys.argv[1]) // len(calls)
def run(k):
    for _ in range(k):
        for f, a in calls:
            f(*a)
run(1000)
f64 = np.dtype(np.float64)
refs = sys.getrefcount(f64)
tracemalloc.start()
t0 = time.perf_counter()
before = tracemalloc.take_snapshot()
run(rounds)
after = tracemalloc.take_snapshot()
grown = sum(s.size_diff for s in after.compare_to(before, "filename"))
print(rounds * len(calls), grown, sys.getrefcount(f64) - refs, time.perf_counter() - t0)
"""


def test_a_million_calls_through_the_c_caller_leak_nothing():
    """Every kernel through the C caller, 10^6 calls in all, under tracemalloc: the memory
    the interpreter and numpy hold does not grow (by a result a call, it would: 10^6 of
    them), nor does the float64 type's reference count (a leaked scalar type per energy
    call would add one a call)."""
    run = subprocess.run([sys.executable, "-c", LEAKS, "1000000"], capture_output=True,
                         text=True, timeout=600, check=True)  # fmt: skip
    calls, grown, refs, _ = run.stdout.split()
    assert int(calls) >= 999_000
    assert int(grown) < 64 * 1024, f"{grown} bytes more after {calls} calls"
    assert int(refs) == 0, f"float64's reference count grew by {refs}"
