"""Large results on recycled memory (armkit._memory): a result in use is never handed out
again, a released one is, the pool keeps no more than its limit, threads included, and
the API's batches and simulations give the same numbers on it."""

from __future__ import annotations

import gc
import threading
import warnings

import numpy as np
import pytest

import armkit
from armkit import _memory

BIG = (_memory.MIN_BYTES // 8 // 49 + 1, 7, 7)  # just over the threshold


def address(a: np.ndarray) -> int:
    return a.__array_interface__["data"][0]


@pytest.fixture(autouse=True)
def _empty_pool(monkeypatch):
    monkeypatch.delenv("ARMKIT_KEEP_MB", raising=False)
    _memory.clear()
    yield
    _memory.clear()


def test_small_results_are_plain_arrays():
    a = _memory.empty((100, 6))
    assert a.flags.owndata and a.shape == (100, 6) and a.dtype == np.float64


def test_a_released_result_is_reused_and_one_in_use_is_not():
    a = _memory.empty(BIG)
    assert a.shape == BIG and a.dtype == np.float64
    assert a.flags.c_contiguous and a.flags.writeable and a.flags.aligned
    where = address(a)
    del a
    gc.collect()
    assert _memory.kept() == 8 * int(np.prod(BIG))
    b = _memory.empty(BIG)
    assert address(b) == where and _memory.kept() == 0  # the released memory again
    view = b[3:5].T  # a view keeps it in use
    b[:] = 1.0
    del b
    gc.collect()
    c = _memory.empty(BIG)
    assert address(c) != where
    c[:] = 2.0
    assert np.all(view == 1.0)  # untouched by the new result
    del view
    gc.collect()
    d = _memory.empty(BIG)
    assert address(d) == where  # free once its last view went


def test_the_pool_keeps_at_most_its_limit_the_newest_first_and_can_be_off(monkeypatch):
    nbytes = 8 * int(np.prod(BIG))
    other = (BIG[0] + 1, 7, 7)
    monkeypatch.setenv("ARMKIT_KEEP_MB", str(2.5 * nbytes / 2**20))  # room for two
    a, b, c = (_memory.empty(BIG) for _ in range(3))
    second, third = address(b), address(c)
    del a, b, c  # released in this order: the first is freed when the third comes back
    gc.collect()
    assert _memory.kept() == 2 * nbytes
    x = _memory.empty(BIG)
    y = _memory.empty(BIG)
    assert (address(x), address(y)) == (third, second)  # the most recent of its size first
    assert _memory.kept() == 0
    del x, y  # third, then second: second is now the most recent
    odd = _memory.empty(other)  # another size: new memory
    del odd  # released, it pushes out the oldest (third)
    gc.collect()
    assert _memory.kept() == nbytes + 8 * int(np.prod(other))
    z = _memory.empty(BIG)
    assert address(z) == second and _memory.kept() == 8 * int(np.prod(other))
    del z
    monkeypatch.setenv("ARMKIT_KEEP_MB", "0")
    _memory.clear()
    a = _memory.empty(BIG)
    assert a.flags.owndata  # np.empty itself
    del a
    gc.collect()
    assert _memory.kept() == 0


def test_threads_never_share_a_live_result():
    live: list[np.ndarray] = []
    lock = threading.Lock()
    errors: list[str] = []

    def work(seed: int) -> None:
        rng = np.random.default_rng(seed)
        for _ in range(6):
            a = _memory.empty(BIG)
            a[0, 0, 0] = seed
            with lock:
                live.append(a)
                if len(live) > 3:
                    live.pop(int(rng.integers(len(live))))
            if a[0, 0, 0] != seed:
                errors.append(f"thread {seed}: its result was overwritten")

    threads = [threading.Thread(target=work, args=(s,)) for s in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    starts = [address(a) for a in live]
    assert len(set(starts)) == len(starts)


def test_a_batch_on_recycled_memory_gives_the_same_numbers():
    robot = armkit.load("panda")
    Q = robot.random_q(BIG[0], seed=1)
    first = armkit.mass_matrix(robot, Q)
    assert not first.flags.owndata  # on the pool's memory
    expected = first.copy()
    second = armkit.mass_matrix(robot, Q[::-1].copy())  # while the first is in use
    assert address(second) != address(first)
    np.testing.assert_array_equal(first, expected)
    np.testing.assert_array_equal(second, expected[::-1])
    del first, second
    gc.collect()
    again = armkit.mass_matrix(robot, Q)
    np.testing.assert_array_equal(again, expected)


def test_a_simulation_on_recycled_memory_keeps_each_result():
    """Runs whose output is over the threshold: a second batch, made while the first
    trajectory is in use, leaves it as it was, and one made after it is gone reuses its
    memory with the same numbers."""
    robot = armkit.load("planar-2r")
    B, k = 1200, 501  # 1200 runs x 501 samples x 12 numbers: 58 MB
    Q0 = np.array([0.3, 0.9]) + np.linspace(0, 0.5, B)[:, None]
    opts = dict(duration=0.5, method="rk4", dt=1e-3, joint_limits="ignore", progress=False)
    one = armkit.simulate(robot, Q0, **opts)
    assert one.q.shape == (B, k, 2)
    q, energy = one.q.copy(), one.energy.copy()
    two = armkit.simulate(robot, Q0[::-1].copy(), **opts)
    np.testing.assert_array_equal(one.q, q)
    np.testing.assert_array_equal(one.energy, energy)
    np.testing.assert_array_equal(two.q, q[::-1])
    del one, two
    gc.collect()
    three = armkit.simulate(robot, Q0, **opts)
    np.testing.assert_array_equal(three.q, q)
    np.testing.assert_array_equal(three.energy, energy)


@pytest.mark.parametrize(
    ("name", "value", "words"),
    [
        ("ARMKIT_KEEP_MB", "lots", "a number of megabytes >= 0"),
        ("ARMKIT_KEEP_MB", "-3", "a number of megabytes >= 0"),
        ("ARMKIT_KEEP_MB", "nan", "a number of megabytes >= 0"),
        ("ARMKIT_THREADS", "0", "a whole number of threads >= 1"),
        ("ARMKIT_THREADS", "2.5", "a whole number of threads >= 1"),
    ],
)
def test_a_setting_that_is_not_a_number_is_named_and_left_out(monkeypatch, name, value, words):
    from armkit import _batch, _env

    monkeypatch.setenv(name, value)
    monkeypatch.setattr(_env, "_told", set())
    read = _memory.keep_limit if name == "ARMKIT_KEEP_MB" else _batch.threads
    monkeypatch.delenv(name)
    default = read()
    monkeypatch.setenv(name, value)
    with pytest.warns(RuntimeWarning, match=f"{name}='{value}' is left out.*{words}"):
        assert read() == default
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert read() == default  # said once
    monkeypatch.setenv(name, "3")
    assert read() == (3 * 2**20 if name == "ARMKIT_KEEP_MB" else 3)
