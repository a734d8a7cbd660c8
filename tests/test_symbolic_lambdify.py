"""armkit.symbolic.lambdify: every backend computes the same numbers as the numeric
kernels, batches equal loops, the compiled code is cached, mistakes are clear errors."""

from __future__ import annotations

import re

import numpy as np
import pytest
import sympy as sp

import armkit
import armkit.symbolic as S
from symbolic_robots import builtin, rel

q1, q2 = sp.symbols("q1 q2", real=True)


@pytest.fixture(autouse=True)
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_llvm_and_python_agree_with_the_kernels():
    robot = builtin("puma560")
    eom = S.equations_of_motion(robot)
    fast = S.lambdify(eom)  # checked against the kernels at three states when made
    slow = S.lambdify(eom, backend="python", check=False)
    assert fast.backend == "llvm" and slow.backend == "python"
    rng = np.random.default_rng(1)
    for q in robot.random_q(3, seed=rng):
        qd = rng.normal(size=6)
        D, C, g = fast(q, qd)
        Ds, Cs, gs = slow(q, qd)
        assert rel(D, Ds) < 1e-13 and rel(C, Cs) < 1e-13 and rel(g, gs) < 1e-13
        assert rel(D, armkit.mass_matrix(robot, q)) < 1e-12
        assert rel(C, armkit.coriolis_matrix(robot, q, qd)) < 1e-12
        assert rel(g, armkit.gravity_torques(robot, q)) < 1e-12
    assert fast.operations > 1000 and "define void" in fast.source


@pytest.fixture(scope="module")
def cylindrical_eom():
    robot = builtin("cylindrical")  # RPP
    return robot, S.lambdify(S.equations_of_motion(robot), check=False)


@pytest.mark.parametrize("shape", [(), (1,), (5,), (3, 1, 2)])
def test_batches_equal_a_loop(shape, cylindrical_eom):
    robot, f = cylindrical_eom
    n = robot.n
    rng = np.random.default_rng(2)
    Q = robot.random_q(shape, seed=rng)
    QD = rng.normal(size=(*shape, n))
    D, C, g = f(Q, QD)
    assert D.shape == (*shape, n, n) and C.shape == (*shape, n, n) and g.shape == (*shape, n)
    for idx in np.ndindex(*shape):
        Di, Ci, gi = f(Q[idx], QD[idx])
        np.testing.assert_array_equal(D[idx], Di)
        np.testing.assert_array_equal(C[idx], Ci)
        np.testing.assert_array_equal(g[idx], gi)
    # a q of shape (5, n) with one qd of shape (n,) broadcasts
    Dq, _, _ = f(robot.random_q(5, seed=3), np.zeros(n))
    assert Dq.shape == (5, n, n)
    assert rel(D, armkit.mass_matrix(robot, Q)) < 1e-12


def test_compiled_code_is_cached_on_disk(cache_dir):
    expr = sp.Matrix([[sp.sin(q1) * q2, sp.cos(q1 + q2)]])
    first = S.lambdify(expr)
    assert not first.cached and list(cache_dir.glob("symbolic/*.o"))
    again = S.lambdify(expr)
    assert again.cached
    q = np.array([0.3, 0.7])
    np.testing.assert_array_equal(first(q), again(q))
    np.testing.assert_allclose(first(q), [[np.sin(0.3) * 0.7, np.cos(1.0)]], rtol=1e-15)
    (obj,) = cache_dir.glob("symbolic/*.o")
    obj.write_bytes(obj.read_bytes()[:-100])  # a damaged cache file is compiled again
    third = S.lambdify(expr)
    assert not third.cached
    np.testing.assert_array_equal(third(q), first(q))


def test_numba_backend_can_be_called_from_numba():
    import numba

    f = S.lambdify([sp.sin(q1) * q2 + q1**3, sp.sqrt(q2) / 2], backend="numba")
    assert f.backend == "numba"
    kernel = f.kernel

    @numba.njit
    def twice(x):
        y = np.empty(2)
        kernel(x, y)
        return 2 * y

    x = np.array([0.3, 0.7])
    np.testing.assert_allclose(
        twice(x), 2 * np.array([np.sin(0.3) * 0.7 + 0.027, np.sqrt(0.7) / 2])
    )


def test_symengine_backend():
    robot = builtin("planar-2r")
    f = S.lambdify(S.equations_of_motion(robot), backend="symengine")
    assert f.backend.startswith("symengine")
    q, qd = np.array([0.3, 0.5]), np.array([1.0, -2.0])
    D, C, g = f(q, qd)
    assert rel(D, armkit.mass_matrix(robot, q)) < 1e-12
    assert rel(C, armkit.coriolis_matrix(robot, q, qd)) < 1e-12
    assert rel(g, armkit.gravity_torques(robot, q)) < 1e-12


def test_arguments_values_and_scalars():
    a, b = sp.symbols("a b", real=True)
    f = S.lambdify(a * sp.exp(b) + sp.atan2(a, b), [a, b])
    assert f(2.0, 0.5) == pytest.approx(2 * np.exp(0.5) + np.arctan2(2, 0.5), rel=1e-15)
    m = sp.Symbol("m", positive=True)
    g = S.lambdify(m * sp.cos(q1), values={"m": 2.0})  # by name: a plain 'm' is the same m
    assert g(np.array([0.0])) == pytest.approx(2.0)
    h = S.lambdify([q1 + q2, sp.Matrix([q1 * q2])])  # a list of parts keeps its parts
    s, M = h(np.array([1.0, 2.0]))
    assert s == 3.0 and M.shape == (1, 1) and M[0, 0] == 2.0


@pytest.mark.parametrize(
    "call, fragment",
    [
        (lambda f: f(np.array([1.0])), "shape (2,)"),
        (lambda f: f(np.array([1.0, np.nan])), "must be finite"),
        (lambda f: f(np.array([1.0, 2.0]), 3), "takes 1 argument"),
        (lambda f: f(["x", 2]), "must be numeric"),
    ],
)
def test_bad_calls_are_clear_errors(call, fragment):
    f = S.lambdify(sp.Matrix([q1 * q2]))
    with pytest.raises(armkit.InputError, match=re.escape(fragment)):
        call(f)


@pytest.mark.parametrize(
    "make, fragment",
    [
        (lambda: S.lambdify(sp.Symbol("m") * q1), "which are not arguments"),
        (lambda: S.lambdify(q1, backend="gpu"), "backend must be one of"),
        (lambda: S.lambdify(q1, values={"m": "x"}), "must be a number"),
        (lambda: S.lambdify(q1, [q1, q1]), "repeated"),
        (lambda: S.lambdify(q1 * q2, 1), "joint 2 of a 1-joint robot"),
        (lambda: S.lambdify(sp.Piecewise((q1, q1 > 0), (0, True))), "cannot compile Piecewise"),
        (lambda: S.lambdify(object()), "expected a number"),
    ],
)
def test_bad_lambdify_is_a_clear_error(make, fragment):
    with pytest.raises(armkit.InputError, match=fragment):
        make()


def test_symbolic_parameters_take_the_robots_values():
    robot = builtin("planar-2r")
    eom = S.equations_of_motion(robot, parameters="symbolic")
    f = S.lambdify(eom)  # a1, m1, ..., g from parameter_values(robot)
    q, qd = np.array([0.2, -0.4]), np.array([0.5, 1.5])
    D, C, g = f(q, qd)
    assert rel(D, armkit.mass_matrix(robot, q)) < 1e-12
    assert rel(C, armkit.coriolis_matrix(robot, q, qd)) < 1e-12
    assert rel(g, armkit.gravity_torques(robot, q)) < 1e-12
    heavier = S.lambdify(eom, values={"m2": 2.0})
    assert heavier(q, qd)[0][1, 1] == pytest.approx(2 * D[1, 1] - 1 / 12)
