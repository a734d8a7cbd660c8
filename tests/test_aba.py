"""The articulated-body algorithm (armkit._kernels.aba): the same forward dynamics as the
mass matrix and its Cholesky factor, and as Pinocchio's ``aba``, on long chains; the path
``forward_dynamics`` and the integrators take from ``ARTICULATED_FROM`` joints on."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import armkit
from armkit._boundary import ARTICULATED_FROM, BAD_SHAPE
from armkit._dispatch import kernels
from conftest import random_chain
from pin_dh import build

RTOL = 1e-10
NO_WRENCH = np.zeros((1, 6))


def rough_chain(seed: int, n: int, convention: str = "standard") -> armkit.Robot:
    """A random chain (revolute and prismatic joints, base, tool) with viscous and Coulomb
    friction and armature on every joint."""
    robot = random_chain(seed, n=n, convention=convention)
    rng = np.random.default_rng(100 + seed)
    links = tuple(
        lk.replace(viscous=rng.uniform(0, 0.5), coulomb=rng.uniform(0, 0.3),
                   armature=rng.uniform(0.0, 0.2))
        for lk in robot.links
    )  # fmt: skip
    return robot.replace(links=links)


def friction(robot: armkit.Robot, qd: np.ndarray) -> np.ndarray:
    """``viscous qd + coulomb sign(qd)``, the torque the joints lose (Pinocchio has none)."""
    viscous = np.array([lk.viscous for lk in robot.links])
    coulomb = np.array([lk.coulomb for lk in robot.links])
    return viscous * qd + coulomb * np.sign(qd)


def kernel_paths(robot, Q, QD, TAU, F=NO_WRENCH):
    """qdd by the articulated-body kernel and by the composite-rigid-body one, on the
    robot's packed form (friction and armature in), and their statuses."""
    k = kernels()
    a, c = np.full(Q.shape, np.nan), np.full(Q.shape, np.nan)
    sa = k.aba.forward_dynamics(robot.packed, Q, QD, TAU, F, a)
    sc = k.dynamics.forward_dynamics(robot.packed, Q, QD, TAU, F, c)
    return a, c, sa, sc


def relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("n", [6, 30, 100, 300])
def test_equal_to_the_composite_path_and_to_pinocchio(convention, n):
    """1e-10 relative (the largest difference over the largest acceleration) on random
    chains with prismatic joints, friction and armature."""
    robot = rough_chain(n, n, convention)
    model, data, _, _ = build(robot)
    rng = np.random.default_rng(n)
    Q = robot.random_q(2, seed=n)
    QD, TAU = rng.normal(size=(2, n)), 3.0 * rng.normal(size=(2, n))
    a, c, sa, sc = kernel_paths(robot, Q, QD, TAU)
    assert sa == sc == 0
    for b in range(2):
        qdd_pin = pin.aba(model, data, Q[b], QD[b], TAU[b] - friction(robot, QD[b]))
        assert relative(a[b], qdd_pin) < RTOL
        assert relative(a[b], c[b]) < RTOL
    # the public function takes the path its length chooses, to the bit
    chosen = a if n >= ARTICULATED_FROM else c
    np.testing.assert_array_equal(armkit.forward_dynamics(robot, Q, QD, TAU), chosen)
    np.testing.assert_array_equal(armkit.forward_dynamics(robot, Q[1], QD[1], TAU[1]), chosen[1])


def test_the_crossover_is_past_an_arm():
    """Six- and seven-joint arms keep the mass matrix and Cholesky path (as fast or faster
    there: benchmarks/aba.py); the long chains of this file take the articulated bodies."""
    assert 7 < ARTICULATED_FROM <= 30


LONG = rough_chain(7, 30, "modified")


def test_a_batch_equals_a_loop_and_repeated_calls_are_identical():
    n = LONG.n
    rng = np.random.default_rng(1)
    for shape in [(), (1,), (5,), (3, 1, 2), (19,)]:  # 19: two blocks in lanes and 3 rows
        Q = LONG.random_q(shape, seed=2)
        QD, TAU = rng.normal(size=(*shape, n)), rng.normal(size=(*shape, n))
        batch = armkit.forward_dynamics(LONG, Q, QD, TAU)
        assert batch.shape == (*shape, n)
        for idx in np.ndindex(*shape):
            np.testing.assert_array_equal(
                batch[idx], armkit.forward_dynamics(LONG, Q[idx], QD[idx], TAU[idx])
            )
        np.testing.assert_array_equal(armkit.forward_dynamics(LONG, Q, QD, TAU), batch)
    # one row of qd and tau shared by a batch of q (in lanes: 8 and more)
    Q = LONG.random_q(12, seed=3)
    qd, tau = QD[0], TAU[0]
    shared = armkit.forward_dynamics(LONG, Q, qd, tau)
    for b in (2, 11):
        np.testing.assert_array_equal(shared[b], armkit.forward_dynamics(LONG, Q[b], qd, tau))


def test_blocks_in_lanes_give_the_bits_of_one_at_a_time():
    """``forward_dynamics_blocks`` (8 configurations at a time in lanes) equals the kernel
    one configuration at a time, bit for bit, with a wrench per row; shapes that do not
    fit are refused by both."""
    k = kernels().aba
    n, N = LONG.n, 21
    rng = np.random.default_rng(3)
    Q, QD, TAU = LONG.random_q(N, seed=3), rng.normal(size=(N, n)), rng.normal(size=(N, n))
    F = rng.normal(size=(N, 6))
    one, blocks = np.empty((N, n)), np.empty((N, n))
    assert k.forward_dynamics(LONG.packed, Q, QD, TAU, F, one) == 0
    assert k.forward_dynamics_blocks(LONG.packed, Q, QD, TAU, F, blocks) == 0
    np.testing.assert_array_equal(blocks, one)
    wrong = np.empty((N, n - 1))
    assert k.forward_dynamics(LONG.packed, Q, QD, TAU, F, wrong) == BAD_SHAPE
    assert k.forward_dynamics_blocks(LONG.packed, Q, QD, TAU, F, wrong) == BAD_SHAPE


def test_wrench_payload_and_options_as_the_equations_of_motion():
    """``qdd = D^-1 (tau - h)`` with D from ``mass_matrix`` and h from ``inverse_dynamics``
    (qdd = 0), for an end-effector wrench (exerted or applied), a payload on a link, and
    friction or armature left out."""
    n = LONG.n
    rng = np.random.default_rng(4)
    q, qd, tau = LONG.random_q(seed=4), rng.normal(size=n), rng.normal(size=n)
    wrench = rng.normal(size=6)
    payload = armkit.Payload(1.5, link=20, point=[0.1, -0.2, 0.05])
    cases = [
        dict(wrench=wrench),
        dict(wrench=wrench, applied=True),
        dict(payload=payload),
        dict(payload=2.0, wrench=wrench),
        dict(friction=False),
        dict(armature=False),
    ]
    for kw in cases:
        qdd = armkit.forward_dynamics(LONG, q, qd, tau, **kw)
        D = armkit.mass_matrix(LONG, q, payload=kw.get("payload"),
                               armature=kw.get("armature", True))  # fmt: skip
        h = armkit.inverse_dynamics(LONG, q, qd, np.zeros(n), **kw)
        expected = np.linalg.solve(D, tau - h)
        assert relative(qdd, expected) < RTOL, kw


def massless_tip(n: int) -> armkit.Robot:
    """A chain whose last two links carry nothing and whose joints have no armature: D(q)
    is singular at every configuration."""
    robot = random_chain(5, n=n)
    links = list(robot.links)
    for i in (n - 2, n - 1):
        links[i] = links[i].replace(mass=0.0, com=[0.0, 0.0, 0.0], inertia=np.zeros((3, 3)))
    return robot.replace(links=tuple(links))


def test_a_singular_mass_matrix_is_refused_as_by_the_composite_path():
    robot = massless_tip(30)
    Q = robot.random_q(3, seed=1)
    QD, TAU = np.ones((3, 30)), np.ones((3, 30))
    *_, sa, sc = kernel_paths(robot, Q, QD, TAU)
    assert sa == sc != 0  # the first row
    # in lanes: a block whose pivots are doubtful goes to the one-at-a-time kernel
    Q10 = robot.random_q(10, seed=2)
    out = np.empty((10, 30))
    status = kernels().aba.forward_dynamics_blocks(robot.packed, Q10, QD[:1], TAU[:1],
                                                   NO_WRENCH, out)  # fmt: skip
    assert status == sc
    with pytest.raises(armkit.SingularityError, match=r"joint\(s\) \[29, 30\] move no inertia"):
        armkit.forward_dynamics(robot, Q[1], QD[1], TAU[1])
    with pytest.raises(armkit.SingularityError, match=r"at configuration \(0,\)"):
        armkit.forward_dynamics(robot, Q, QD, TAU)


@pytest.mark.parametrize("articulated", [True, None])
def test_held_joints_as_the_mass_matrix_over_the_free_ones(articulated):
    """The integrators' held-joint dynamics (``integrate.held_dynamics``) on a long chain,
    by the articulated bodies (the plant's ``articulated`` True) and by the composite
    inertias (None): ``D_ff qdd_f = (tau - h)_f``, ``qdd = 0`` on the held joints, and
    ``lam = D qdd + h - tau`` there, the torques their stops supply."""
    n = LONG.n
    rng = np.random.default_rng(6)
    q, qd, tau = LONG.random_q(seed=6), rng.normal(size=n), rng.normal(size=n)
    lock = np.zeros(n)
    lock[[0, 7, 8, 29]] = [1.0, -1.0, 1.0, -1.0]
    qd[lock != 0] = 0.0
    qdd, lam = np.full((1, n), np.nan), np.full(n, np.nan)
    ok = kernels().integrate.held_dynamics(LONG.packed, q[None], qd[None], tau[None],
                                           NO_WRENCH.copy(), lock, qdd, lam,
                                           articulated)  # fmt: skip
    assert ok
    D = armkit.mass_matrix(LONG, q)
    h = armkit.inverse_dynamics(LONG, q, qd, np.zeros(n))
    free = lock == 0
    expected = np.zeros(n)
    expected[free] = np.linalg.solve(D[np.ix_(free, free)], (tau - h)[free])
    assert relative(qdd[0], expected) < RTOL
    assert (qdd[0, ~free] == 0).all() and (lam[free] == 0).all()
    stops = (D @ expected + h - tau)[~free]
    assert relative(lam[~free], stops) < RTOL


def rk4(f, y, h, steps):
    """Classic RK4 in Python, in the integrator's order of operations."""
    for _ in range(steps):
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + 1.0 * h * k3)
        y = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y


def test_a_100_joint_chain_simulates_as_a_loop_of_forward_dynamics():
    """RK4 of a 100-joint chain (viscous friction and armature) for 20 steps: the compiled
    integrator (articulated bodies) equals RK4 in Python over ``forward_dynamics`` and over
    the composite-rigid-body kernel."""
    robot = rough_chain(8, 100)
    robot = robot.replace(links=tuple(lk.replace(coulomb=0.0) for lk in robot.links))
    n, h, steps = robot.n, 1e-3, 20
    q0 = robot.random_q(seed=8)
    qd0 = np.random.default_rng(8).normal(size=n)
    tr = armkit.simulate(robot, q0, qd0, duration=h * steps, method="rk4", dt=h,
                         joint_limits="ignore", progress=False)  # fmt: skip
    zero = np.zeros(n)

    def by_api(y):
        return np.concatenate([y[n:], armkit.forward_dynamics(robot, y[:n], y[n:], zero)])

    def by_composite(y):
        qdd = np.empty((1, n))
        status = kernels().dynamics.forward_dynamics(robot.packed, y[None, :n], y[None, n:],
                                                     zero[None], NO_WRENCH, qdd)  # fmt: skip
        assert status == 0
        return np.concatenate([y[n:], qdd[0]])

    y0 = np.concatenate([q0, qd0])
    final = np.concatenate([tr.q[-1], tr.qd[-1]])
    np.testing.assert_allclose(final, rk4(by_api, y0, h, steps), rtol=0, atol=1e-12)
    np.testing.assert_allclose(final, rk4(by_composite, y0, h, steps), rtol=0, atol=1e-10)
    # the samples' accelerations and energies, from the same walk
    np.testing.assert_allclose(tr.qdd[0], armkit.forward_dynamics(robot, q0, qd0, zero),
                               rtol=0, atol=1e-12 * np.abs(tr.qdd[0]).max())  # fmt: skip
    E0 = armkit.kinetic_energy(robot, q0, qd0) + armkit.potential_energy(robot, q0)
    assert tr.energy[0] == pytest.approx(E0, rel=1e-12, abs=1e-12)
    assert tr.energy_balance.ok


def test_only_a_long_chains_runs_carry_the_articulated_path():
    """The integrators take the articulated bodies by the plant's type: ``articulated`` is
    True from ``ARTICULATED_FROM`` joints on and None below, so an arm's runs are compiled
    without that path (and a chain's with it: the 100-joint run above equals the API)."""
    from armkit.simulation.sources import System

    first = ARTICULATED_FROM
    for n, want in ((6, None), (first - 1, None), (first, True), (100, True)):
        with System(rough_chain(3, n), None) as system:
            assert system.plant.articulated is want, n


def test_a_batch_of_long_chain_runs_in_lanes_equals_its_runs_one_at_a_time():
    """Eight runs of a chain of ``ARTICULATED_FROM`` joints step together in lanes, with the
    articulated bodies in lanes (the plant's type chooses them for the block too): each run
    gets the bits it gets alone."""
    robot = rough_chain(5, ARTICULATED_FROM)
    robot = robot.replace(links=tuple(lk.replace(coulomb=0.0) for lk in robot.links))
    Q0 = robot.random_q(8, seed=5)
    options = dict(duration=0.01, method="rk4", dt=1e-3, joint_limits="ignore", progress=False)
    batch = armkit.simulate(robot, Q0, **options)
    for b in (0, 3, 7):
        alone = armkit.simulate(robot, Q0[b], **options)
        np.testing.assert_array_equal(batch.q[b], alone.q)
        np.testing.assert_array_equal(batch.qd[b], alone.qd)
    assert np.isfinite(batch.q).all() and np.abs(batch.q[:, -1] - Q0).max() > 0
    from numba import types

    blocks = kernels().integrate.run_blocks.signatures  # (the plant's type first)
    assert any(sig[0].types[-1] == types.boolean for sig in blocks)  # lanes, long-chain path
