"""The identities of the notes as hypothesis properties, over drawn robots (built-in, random
standard and modified DH chains, general chains) and drawn states, near-singular ones
included (arms stretched out, wrists aligned, with or without a tiny offset):

- the Jacobian is the derivative of forward kinematics (J_v = dp/dq, [omega] = dR R^T);
- virtual work: ``F . (J dq) = (J^T F) . dq``;
- D is symmetric (to the bit) and positive definite;
- ``dD/dt - 2C`` is skew-symmetric, C is linear in qd, and ``c_ijk`` are D's Christoffel
  symbols;
- the power balance ``qd^T tau = d/dt (K + P)`` (no friction);
- forward dynamics inverts inverse dynamics.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from numba import njit

import armkit
from armkit._kernels import dynamics as dyn
from conftest import random_chain
from test_chains import general_chain

BUILT_IN = armkit.robots.names()
WITH_INERTIA = [name for name in BUILT_IN if armkit.load(name).has_inertia]


@st.composite
def robots(draw, dynamics=True):
    """A robot (with inertial parameters when ``dynamics``)."""
    kind = draw(st.sampled_from(["built-in", "standard", "modified", "general"]))
    if kind == "built-in":
        return armkit.load(draw(st.sampled_from(WITH_INERTIA if dynamics else BUILT_IN)))
    seed, n = draw(st.integers(0, 10_000)), draw(st.integers(1, 7))
    if kind == "general":
        return general_chain(seed, n)
    return random_chain(seed, n=n, convention=kind)


@st.composite
def states(draw, robot):
    """``(q, qd, qdd)``: q random within the limits, or with every revolute joint but the
    first at 0 (a straight arm, a wrist aligned: singular for most arms), maybe moved off
    it by a tiny amount."""
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    q = robot.random_q(seed=seed)
    if draw(st.booleans()):
        lim = robot.qlim
        for i, lk in enumerate(robot.links):
            if i and lk.is_revolute and lim[i, 0] <= 0 <= lim[i, 1]:
                q[i] = draw(st.sampled_from([0.0, 1e-9, -1e-7]))
    return q, rng.normal(size=robot.n), rng.normal(size=robot.n)


def scale_of(*arrays):
    return max(1.0, *(float(np.abs(a).max()) for a in arrays))


@given(robot=robots(dynamics=False), data=st.data())
def test_the_jacobian_is_the_derivative_of_forward_kinematics(robot, data):
    q, _, _ = data.draw(states(robot))
    h = 1e-6
    T0 = armkit.fk(robot, q)
    E = np.eye(robot.n) * h
    Tp, Tm = armkit.fk(robot, q + E), armkit.fk(robot, q - E)  # (n, 4, 4)
    dT = (Tp - Tm) / (2 * h)
    J = armkit.jacobian(robot, q)
    np.testing.assert_allclose(J[:3], dT[:, :3, 3].T, atol=1e-7 * scale_of(T0[:3, 3]))
    W = dT[:, :3, :3] @ T0[:3, :3].T  # [omega_i]x for each joint
    omega = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]])
    np.testing.assert_allclose(J[3:], omega, atol=1e-7)


@given(robot=robots(dynamics=False), data=st.data())
def test_virtual_work(robot, data):
    q, dq, _ = data.draw(states(robot))
    F = np.random.default_rng(robot.n).normal(size=6)
    tau = armkit.joint_torques(robot, q, F)
    dX = armkit.jacobian(robot, q) @ dq
    assert abs(F @ dX - tau @ dq) <= 1e-12 * scale_of(F) * scale_of(dX, dq) * robot.n


@given(robot=robots(), data=st.data())
def test_D_is_symmetric_positive_definite(robot, data):
    q, _, _ = data.draw(states(robot))
    D = armkit.mass_matrix(robot, q)
    np.testing.assert_array_equal(D, D.T)
    assert np.linalg.eigvalsh(D)[0] > 0


@given(robot=robots(), data=st.data())
def test_Ddot_minus_2C_is_skew_and_C_is_made_of_christoffel_symbols(robot, data):
    q, qd, qd2 = data.draw(states(robot))
    h = 1e-6
    Ddot = (armkit.mass_matrix(robot, q + h * qd) - armkit.mass_matrix(robot, q - h * qd)) / (
        2 * h
    )  # dD/dt along qd, by central differences
    C = armkit.coriolis_matrix(robot, q, qd)
    N = Ddot - 2 * C
    s = scale_of(armkit.mass_matrix(robot, q)) * scale_of(qd)
    np.testing.assert_allclose(N + N.T, 0.0, atol=1e-7 * s)
    # C is linear in qd, and C_kj = sum_i c_ijk qd_i
    C2 = armkit.coriolis_matrix(robot, q, qd2)
    np.testing.assert_allclose(
        armkit.coriolis_matrix(robot, q, 2 * qd - 3 * qd2), 2 * C - 3 * C2, atol=1e-12 * s * 10
    )
    c = armkit.christoffel(robot, q)
    np.testing.assert_array_equal(c, c.transpose(1, 0, 2))
    np.testing.assert_allclose(np.einsum("ijk,i->kj", c, qd), C, atol=1e-12 * s * robot.n)
    # and they are D's: c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k)
    E = np.eye(robot.n) * h
    dD = (armkit.mass_matrix(robot, q + E) - armkit.mass_matrix(robot, q - E)) / (2 * h)
    c_fd = 0.5 * (np.einsum("ikj->ijk", dD) + np.einsum("jki->ijk", dD)
                  - np.einsum("kij->ijk", dD))  # fmt: skip
    np.testing.assert_allclose(c, c_fd, atol=1e-7 * scale_of(armkit.mass_matrix(robot, q)))


@given(robot=robots(), data=st.data())
def test_power_balance(robot, data):
    """``qd^T tau = d/dt (K + P)`` along ``q(t) = q + qd t + qdd t^2 / 2`` at t = 0."""
    q, qd, qdd = data.draw(states(robot))
    h = 1e-5

    def energy(t):
        qt, qdt = q + qd * t + 0.5 * qdd * t * t, qd + qdd * t
        return armkit.kinetic_energy(robot, qt, qdt) + armkit.potential_energy(robot, qt)

    power = qd @ armkit.inverse_dynamics(robot, q, qd, qdd, friction=False)
    dE = (energy(h) - energy(-h)) / (2 * h)
    assert abs(dE - power) <= 1e-6 * max(abs(power), abs(energy(0.0)), 1.0)


@given(robot=robots(), data=st.data())
def test_forward_dynamics_inverts_inverse_dynamics(robot, data):
    q, qd, qdd = data.draw(states(robot))
    tau = armkit.inverse_dynamics(robot, q, qd, qdd)
    back = armkit.forward_dynamics(robot, q, qd, tau)
    cond = np.linalg.cond(armkit.mass_matrix(robot, q))
    np.testing.assert_allclose(back, qdd, atol=1e-12 * cond * scale_of(qdd, tau))


@njit(cache=True)
def _walk_energies(model, q, qd):
    """``dynamics.walk_energies`` after ``forward_row``'s walk, as the integrators take it."""
    n = q.shape[1]
    S, M, frames = dyn.scratch_apart(q, n)
    D, L, zero, bias, rhs = dyn.forward_scratch(q, n)
    out, tau, F = np.empty((1, n)), np.zeros((1, n)), np.zeros((1, 6))
    first = np.int64(0)
    _, P = dyn.forward_row(model, q, qd, tau, F, first, out, S, M, frames, D, L, zero, bias, rhs)
    return dyn.walk_energies(model, qd, first, D, M, P)


@given(robot=robots(), data=st.data())
def test_the_walks_energies_are_k_and_p(robot, data):
    """What the integrators take from a forward-dynamics walk, ``K = 1/2 qd^T D qd`` and
    ``P = -g^T (m p + sum_i h_i)`` (the first moments of the link inertias about the walk's
    point p), is the kinetic and potential energy, near-singular states included."""
    q, qd, _ = data.draw(states(robot))
    K, P = _walk_energies(robot.packed, q[None].copy(), qd[None].copy())
    K_ref, P_ref = armkit.kinetic_energy(robot, q, qd), armkit.potential_energy(robot, q)
    assert abs(K - K_ref) <= 1e-12 * scale_of(K_ref)
    reach = 1.0 + np.abs(armkit.fk_all(robot, q)[..., :3, 3]).max()  # centres of mass: nearby
    weight = robot.masses.sum() * np.linalg.norm(robot.gravity) * reach
    assert abs(P - P_ref) <= 1e-12 * scale_of(P_ref, weight)
