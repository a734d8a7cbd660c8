"""The single-configuration fast path (``armkit._fast``): the C extension calls the same
kernels as the numba stand-in, bit for bit, and hands anything it cannot take back to the
general path (None), never a wrong number."""

from __future__ import annotations

import numpy as np
import pytest

import armkit
from armkit import _fast, dynamics, kinematics

ROBOT = armkit.load("panda")  # 7 joints, modified DH, a tool
N = ROBOT.n
RNG = np.random.default_rng(3)
Q, QD, X = ROBOT.random_q(seed=3), RNG.normal(size=N), RNG.normal(size=N)


def test_the_c_extension_is_built():
    """armkit builds ``armkit._fastcall`` at install when a C compiler is there (CI has
    gcc); without it single calls still work, through numba's dispatcher (below)."""
    assert _fast.COMPILED, "armkit._fastcall is missing: reinstall with a C compiler"


def kernels():
    """(name, C kernel, numba kernel, pack, kind, inputs) for every single-configuration
    kernel, bound as the API binds them."""
    for fn in (armkit.fk, armkit.jacobian, armkit.mass_matrix, armkit.christoffel):
        fn(ROBOT, Q)  # the first single call of each binds its kernel
    armkit.coriolis_matrix(ROBOT, Q, QD)
    armkit.inverse_dynamics(ROBOT, Q, QD, X), armkit.forward_dynamics(ROBOT, Q, QD, X)
    kc, kd = kinematics.kernels(), dynamics.kernels()
    from numba import njit

    def one(module, name):  # what armkit._fast.bind gives without the extension
        return njit(module.ONE_SIGS[name], cache=True)(getattr(module, f"{name}_one"))

    chain, pack = ROBOT._chain, ROBOT._dynamics_pack
    return [
        ("fk", kinematics._fk, one(kc, "fk"), chain, 3, (Q,)),
        ("jacobian", kinematics._jacobian, one(kc, "jacobian"), chain, 4, (Q,)),
        ("mass_matrix", dynamics._crba, one(kd, "crba"), pack, 1, (Q,)),
        ("christoffel", dynamics._christoffel, one(kd, "christoffel"), pack, 2, (Q,)),
        ("coriolis_matrix", dynamics._coriolis, one(kd, "coriolis"), pack, 1, (Q, QD)),
        ("inverse_dynamics", dynamics._rnea, one(kd, "rnea"), pack, 0, (Q, QD, X)),
        ("forward_dynamics", dynamics._fd, one(kd, "fd"), pack, 0, (Q, QD, X)),
    ]


def test_c_and_numba_paths_agree_bit_for_bit():
    for name, c_kernel, numba_kernel, pack, kind, inputs in kernels():
        fast = _fast.call(c_kernel, pack, kind, *inputs)
        stand_in = _fast._numba_call(numba_kernel, pack, kind, *inputs)
        general = getattr(armkit, name)(ROBOT, *[x[None] for x in inputs])[0]  # a batch of 1
        assert fast is not None and stand_in is not None, name
        np.testing.assert_array_equal(fast, stand_in, err_msg=name)
        np.testing.assert_array_equal(fast, general, err_msg=name)


def test_inputs_the_c_path_does_not_take_go_back_to_the_caller():
    read_only = Q.copy()
    read_only.setflags(write=False)
    nan = Q.copy()
    nan[3] = np.nan
    misfits = {
        "a list": Q.tolist(),
        "float32": Q.astype(np.float32),
        "a batch": Q[None],
        "strided": np.repeat(Q, 2)[::2],
        "read-only": read_only,
        "too short": Q[:-1],
        "a NaN (the kernel refuses it)": nan,
    }
    for name, c_kernel, _, pack, kind, inputs in kernels():
        for what, bad in misfits.items():
            assert _fast.call(c_kernel, pack, kind, bad, *inputs[1:]) is None, (name, what)
    rnea = dynamics._rnea
    # malformed calls: no input, no kernel (before binding), a model that is not an array
    assert _fast.call(rnea, ROBOT._dynamics_pack, 0) is None
    assert _fast.call(None, ROBOT._dynamics_pack, 0, Q, QD, X) is None
    assert _fast.call(rnea, ROBOT._dynamics_pack.tolist(), 0, Q, QD, X) is None


def test_the_api_answers_the_same_through_every_path():
    """The public functions for one configuration, a list of it, and a batch of one."""
    for name, _, _, _, _, inputs in kernels():
        fn = getattr(armkit, name)
        fast = fn(ROBOT, *inputs)
        np.testing.assert_array_equal(fast, fn(ROBOT, *[x.tolist() for x in inputs]))
        np.testing.assert_array_equal(fast, fn(ROBOT, *[x[None] for x in inputs])[0])
        with pytest.raises(armkit.InputError, match="must be finite"):
            fn(ROBOT, *[np.full(N, np.inf)] + list(inputs[1:]))


def test_without_the_extension_single_calls_take_numbas_dispatcher():
    """A Python that cannot import ``armkit._fastcall`` (as without a C compiler) gives the
    same numbers and the same errors, through the ``*_one`` kernels."""
    code = """
import sys
sys.modules["armkit._fastcall"] = None  # import armkit._fastcall now raises ImportError
import numpy as np
import armkit
from armkit import _fast
assert not _fast.COMPILED and _fast.call is _fast._numba_call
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
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-c", code], capture_output=True, check=True)
    head, _, data = run.stdout.partition(b"\n")
    assert head.startswith(b"error: q must be finite")
    got = np.load(io.BytesIO(data))
    expected = [armkit.fk(ROBOT, Q), armkit.jacobian(ROBOT, Q), armkit.mass_matrix(ROBOT, Q),
                armkit.christoffel(ROBOT, Q), armkit.coriolis_matrix(ROBOT, Q, QD),
                armkit.inverse_dynamics(ROBOT, Q, QD, X),
                armkit.forward_dynamics(ROBOT, Q, QD, X)]  # fmt: skip
    np.testing.assert_array_equal(got, np.concatenate([a.ravel() for a in expected]))
