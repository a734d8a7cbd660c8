"""Dynamics (notes §5): D(q) qdd + C(q, qd) qd + g(q) = tau against Pinocchio, Spong's closed
forms, the identities of the Euler-Lagrange equations, hand-computed extras, batching and
bad input."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import armkit
from armkit import InputError, ModelError, Payload, SingularityError, Wrench
from clirun import assert_user_error, run, run_json
from conftest import make_robot
from pin_dh import build

REL = 1e-9  # the acceptance tolerance, relative to the size of the quantity


def assert_rel(actual, expected, rel=REL):
    """``max |actual - expected| <= rel * max |expected|`` (a relative error)."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape
    scale = max(float(np.abs(expected).max()), 1e-12)
    err = float(np.abs(actual - expected).max())
    assert err <= rel * scale, f"relative error {err / scale:.2e} > {rel:g}"


def motion(robot, count, seed):
    """Configurations, velocities and accelerations (batches of ``count``)."""
    rng = np.random.default_rng(seed)
    return (
        robot.random_q(count, seed=seed),
        rng.normal(size=(count, robot.n)),
        rng.normal(size=(count, robot.n)),
    )


def pin_mass_matrix(model, data, q):
    M = pin.crba(model, data, q).copy()  # Pinocchio fills the upper triangle
    return np.triu(M) + np.triu(M, 1).T


def with_armature(robot, seed=5):
    rng = np.random.default_rng(seed)
    links = tuple(lk.replace(armature=rng.uniform(0.01, 0.5)) for lk in robot.links)
    return robot.replace(links=links)


# ------------------------------------------------------------------ against Pinocchio
def check_against_pinocchio(robot, count=8, seed=3):
    model, data, _, _ = build(robot)
    Q, QD, QDD = motion(robot, count, seed)
    D = armkit.mass_matrix(robot, Q)
    C = armkit.coriolis_matrix(robot, Q, QD)
    G = armkit.gravity_torques(robot, Q)
    TAU = armkit.inverse_dynamics(robot, Q, QD, QDD, friction=False)  # Pinocchio has none
    ACC = armkit.forward_dynamics(robot, Q, QD, TAU + 1.0, friction=False)
    for b in range(count):
        q, qd, qdd = Q[b], QD[b], QDD[b]
        g_pin = pin.computeGeneralizedGravity(model, data, q)
        assert_rel(D[b], pin_mass_matrix(model, data, q))
        assert_rel(C[b], pin.computeCoriolisMatrix(model, data, q, qd))
        assert_rel(C[b] @ qd, pin.nonLinearEffects(model, data, q, qd) - g_pin)
        assert_rel(G[b], g_pin)
        assert_rel(TAU[b], pin.rnea(model, data, q, qd, qdd))
        assert_rel(ACC[b], pin.aba(model, data, q, qd, TAU[b] + 1.0))


def test_terms_match_pinocchio(robot):
    """D, C, C qd, g, tau and qdd on the PUMA 560 (with its armature), the Stanford arm,
    the Panda and random mixed chains with base, tool and random inertias."""
    check_against_pinocchio(robot)


def test_armature_matches_pinocchio():
    check_against_pinocchio(with_armature(make_robot("random-modified")), count=4)


def test_mass_matrix_is_the_lagrangian_sum(robot):
    """D = sum_i [m_i J_vci^T J_vci + J_wi^T R_i I_i R_i^T J_wi] + diag(armature), with the
    Jacobians of the centres of mass (notes §3 for a point of link i); and K = 1/2 qd^T D qd."""
    rng = np.random.default_rng(0)
    for q in robot.random_q(4, seed=8):
        frames = armkit.fk_all(robot, q)
        D = np.diag([lk.armature for lk in robot.links])
        for i, lk in enumerate(robot.links, start=1):
            J = armkit.jacobian(robot, q, link=i, point=lk.com)
            R = frames[i][:3, :3]
            D += lk.mass * J[:3].T @ J[:3] + J[3:].T @ R @ lk.inertia @ R.T @ J[3:]
        assert_rel(armkit.mass_matrix(robot, q), D, 1e-12)
        qd = rng.normal(size=robot.n)
        assert_rel(armkit.kinetic_energy(robot, q, qd), 0.5 * qd @ D @ qd, 1e-12)


def test_far_from_the_world_origin_nothing_is_lost():
    """D, tau and qdd do not depend on where the robot stands. The kernels take their
    spatial vectors at a point on the robot (frame {n}'s origin), not at the world origin:
    100 m away, a rigid PUMA's wrist (inertias of 1e-5 kg m^2 under links of 1e4 kg m^2
    about that origin) would otherwise lose its digits."""
    near = armkit.load("puma560")
    near = near.replace(links=tuple(lk.replace(armature=0.0) for lk in near.links))
    far = near.replace(base=armkit.transforms.transform(p=[100.0, -50.0, 20.0]))
    Q, QD, QDD = motion(near, 5, 4)
    assert_rel(armkit.mass_matrix(far, Q), armkit.mass_matrix(near, Q), 1e-12)
    assert_rel(armkit.coriolis_matrix(far, Q, QD), armkit.coriolis_matrix(near, Q, QD), 1e-12)
    tau = armkit.inverse_dynamics(near, Q, QD, QDD)
    assert_rel(armkit.inverse_dynamics(far, Q, QD, QDD), tau, 1e-12)
    assert_rel(
        armkit.forward_dynamics(far, Q, QD, tau + 1.0),
        armkit.forward_dynamics(near, Q, QD, tau + 1.0),
        1e-10,
    )
    check_against_pinocchio(far, count=3)


# ------------------------------------------------------ Spong's two-link planar elbow arm
def spong_arm(m1, m2, l1, l2, lc1, lc2, I1, I2, g0=9.81):
    """The planar elbow arm of Spong et al. (Sec. 6.4 of the 2nd ed.): links of length l_i,
    centres of mass lc_i from joint i, moments I_i about them, gravity along -y."""
    rows = [
        dict(joint="revolute", a=l, mass=m, com=[lc - l, 0, 0], inertia=np.diag([0.1 * I, I, I]))
        for m, l, lc, I in ((m1, l1, lc1, I1), (m2, l2, lc2, I2))
    ]
    return armkit.Robot.from_dh(rows, convention="standard", gravity=[0, -g0, 0])


def spong_closed_forms(p, q, qd):
    """D, the Christoffel symbols c[i, j, k] = c_ijk, g, K and P, as in the textbook."""
    m1, m2, l1, _, lc1, lc2, I1, I2, g0 = p
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2
    d12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    d22 = m2 * lc2**2 + I2
    D = np.array([[d11, d12], [d12, d22]])
    h = -m2 * l1 * lc2 * s2
    c = np.zeros((2, 2, 2))  # indices from 0: c[i, j, k] = c_{i+1, j+1, k+1}
    c[0, 1, 0] = c[1, 0, 0] = h  # c_121 = c_211 = h
    c[1, 1, 0] = h  # c_221 = h
    c[0, 0, 1] = -h  # c_112 = -h; c_111 = c_122 = c_212 = c_222 = 0
    phi1 = (m1 * lc1 + m2 * l1) * g0 * np.cos(q[0]) + m2 * lc2 * g0 * np.cos(q[0] + q[1])
    phi2 = m2 * lc2 * g0 * np.cos(q[0] + q[1])
    P = m1 * g0 * lc1 * np.sin(q[0]) + m2 * g0 * (l1 * np.sin(q[0]) + lc2 * np.sin(q[0] + q[1]))
    return D, c, np.array([phi1, phi2]), 0.5 * qd @ D @ qd, P


@pytest.mark.parametrize(
    "params",
    [
        (1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 1 / 12, 1 / 12, 9.81),  # the built-in planar-2r
        (2.0, 0.7, 1.2, 0.8, 0.5, 0.35, 0.3, 0.05, 9.81),
    ],
)
def test_spong_planar_elbow_closed_forms(params):
    robot = armkit.load("planar-2r") if params[0] == params[1] else spong_arm(*params)
    rng = np.random.default_rng(1)
    for q in robot.random_q(10, seed=2):
        qd, qdd = rng.normal(size=2), rng.normal(size=2)
        D, c, g, K, P = spong_closed_forms(params, q, qd)
        np.testing.assert_allclose(armkit.mass_matrix(robot, q), D, rtol=0, atol=1e-13)
        np.testing.assert_allclose(armkit.christoffel(robot, q), c, rtol=0, atol=1e-13)
        np.testing.assert_allclose(armkit.gravity_torques(robot, q), g, rtol=0, atol=1e-12)
        np.testing.assert_allclose(armkit.kinetic_energy(robot, q, qd), K, rtol=0, atol=1e-13)
        np.testing.assert_allclose(armkit.potential_energy(robot, q), P, rtol=0, atol=1e-12)
        np.testing.assert_allclose(armkit.lagrangian(robot, q, qd), K - P, rtol=0, atol=1e-12)
        C = np.einsum("ijk,i->kj", c, qd)  # C_kj = sum_i c_ijk qd_i
        h = c[0, 1, 0]
        np.testing.assert_allclose(C, [[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0]])
        np.testing.assert_allclose(armkit.coriolis_matrix(robot, q, qd), C, rtol=0, atol=1e-13)
        tau = D @ qdd + C @ qd + g  # Spong's equations of motion
        np.testing.assert_allclose(
            armkit.inverse_dynamics(robot, q, qd, qdd), tau, rtol=0, atol=1e-12
        )


# --------------------------------------------------- identities of the equations of motion
def test_mass_matrix_is_symmetric_positive_definite(robot):
    for D in armkit.mass_matrix(robot, robot.random_q(20, seed=6)):
        np.testing.assert_array_equal(D, D.T)
        assert np.linalg.eigvalsh(D)[0] > 0


def test_Ddot_minus_2C_is_skew_symmetric(robot):
    h = 1e-6
    Q, QD, _ = motion(robot, 5, 7)
    for q, qd in zip(Q, QD, strict=True):
        Ddot = (armkit.mass_matrix(robot, q + h * qd) - armkit.mass_matrix(robot, q - h * qd)) / (
            2 * h
        )  # dD/dt along the motion, by central differences
        N = Ddot - 2 * armkit.coriolis_matrix(robot, q, qd)
        scale = np.abs(Ddot).max()
        assert np.abs(N + N.T).max() <= 1e-7 * scale
        assert np.abs(Ddot).max() > 1e-3  # not trivially zero


def test_christoffel_symbols_from_finite_differences_of_D(robot):
    h = 1e-6
    n = robot.n
    q = robot.random_q(seed=4)
    dD = np.array(
        [(armkit.mass_matrix(robot, q + h * e) - armkit.mass_matrix(robot, q - h * e)) / (2 * h)
         for e in np.eye(n)]
    )  # fmt: skip  # dD[i, k, j] = d d_kj / d q_i
    c_fd = 0.5 * (
        np.einsum("ikj->ijk", dD)  # dd_kj/dq_i
        + np.einsum("jki->ijk", dD)  # dd_ki/dq_j
        - np.einsum("kij->ijk", dD)  # dd_ij/dq_k
    )
    c = armkit.christoffel(robot, q)
    assert_rel(c, c_fd, 1e-7)
    np.testing.assert_array_equal(c, c.transpose(1, 0, 2))  # symmetric in i and j
    qd = np.random.default_rng(0).normal(size=n)
    assert_rel(np.einsum("ijk,i->kj", c, qd), armkit.coriolis_matrix(robot, q, qd), 1e-12)


def test_inverse_dynamics_at_rest_is_gravity(robot):
    Q = robot.random_q(10, seed=5)
    zero = np.zeros(robot.n)
    assert_rel(armkit.inverse_dynamics(robot, Q, zero, zero), armkit.gravity_torques(robot, Q))


def test_forward_dynamics_inverts_inverse_dynamics(robot):
    """With the model's friction and armature, a wrench and a payload."""
    Q, QD, QDD = motion(robot, 10, 9)
    opts = dict(wrench=[1.0, -2.0, 3.0, 0.1, 0.2, -0.3], payload=1.5)
    tau = armkit.inverse_dynamics(robot, Q, QD, QDD, **opts)
    assert_rel(armkit.forward_dynamics(robot, Q, QD, tau, **opts), QDD, 1e-9)
    tau = armkit.inverse_dynamics(robot, Q, QD, QDD)
    assert_rel(armkit.forward_dynamics(robot, Q, QD, tau), QDD, 1e-9)


@pytest.mark.parametrize("name", ["stanford", "random-modified", "puma560"])
def test_power_balance_along_a_motion(name):
    """d/dt (K + P) = qd^T tau along q(t) = q0 + a sin(w t + phase), tau from inverse
    dynamics (no friction: it would take its share), by central differences in time."""
    robot = make_robot(name)
    rng = np.random.default_rng(3)
    q0, a = robot.random_q(seed=1), rng.uniform(0.1, 0.4, robot.n)
    w, ph = rng.uniform(0.5, 2.0, robot.n), rng.uniform(0, 2 * np.pi, robot.n)

    def state(t):
        return (
            q0 + a * np.sin(w * t + ph),
            a * w * np.cos(w * t + ph),
            -a * w**2 * np.sin(w * t + ph),
        )

    def energy(t):
        q, qd, _ = state(t)
        return armkit.kinetic_energy(robot, q, qd) + armkit.potential_energy(robot, q)

    h = 1e-5
    for t in np.linspace(0.0, 3.0, 7):
        q, qd, qdd = state(t)
        power = qd @ armkit.inverse_dynamics(robot, q, qd, qdd, friction=False)
        dE = (energy(t + h) - energy(t - h)) / (2 * h)
        assert abs(dE - power) <= 1e-6 * max(abs(power), 1.0)


# ------------------------------------------------------------ beyond rigid links, by hand
def pendulum(**extra):
    """One revolute link swinging in the vertical x-y plane: frame {1} (where the centre of
    mass is) at distance r from the joint axis."""
    m, r = 2.0, 0.4
    row = dict(joint="revolute", a=r, mass=m, inertia=np.diag([0.01, 0.02, 0.03]), **extra)
    return armkit.Robot.from_dh([row], convention="standard", gravity=[0, -9.81, 0]), m, r


def test_armature_and_friction_of_a_revolute_pendulum_by_hand():
    Ia, b, fc = 0.3, 0.7, 1.1
    robot, m, r = pendulum(armature=Ia, viscous=b, coulomb=fc)
    Izz = 0.03 + m * r**2  # about the joint axis (parallel axes)
    for q, qd, qdd in [(0.3, 1.5, -2.0), (2.0, -0.4, 0.5), (-1.0, 0.0, 3.0)]:
        gravity = m * 9.81 * r * np.cos(q)
        tau = (Izz + Ia) * qdd + gravity + b * qd + fc * np.sign(qd)
        args = (robot, [q], [qd], [qdd])
        np.testing.assert_allclose(armkit.inverse_dynamics(*args), [tau], rtol=1e-13)
        np.testing.assert_allclose(
            armkit.inverse_dynamics(*args, friction=False, armature=False),
            [Izz * qdd + gravity],
            rtol=1e-13,
        )
        np.testing.assert_allclose(
            armkit.forward_dynamics(robot, [q], [qd], [tau]), [qdd], rtol=1e-12, atol=1e-14
        )
        np.testing.assert_allclose(armkit.mass_matrix(robot, [q]), [[Izz + Ia]], rtol=1e-14)
        np.testing.assert_allclose(
            armkit.kinetic_energy(robot, [q], [qd]), 0.5 * (Izz + Ia) * qd**2, rtol=1e-14
        )


def test_armature_of_a_prismatic_joint_is_a_mass_by_hand():
    robot = armkit.Robot.from_dh(
        [dict(joint="prismatic", mass=3.0, inertia=np.eye(3) * 0.1, armature=0.5, viscous=2.0)],
        convention="standard",
    )  # the joint moves along z_0, up against gravity
    tau = armkit.inverse_dynamics(robot, [0.2], [0.3], [1.5])
    np.testing.assert_allclose(tau, [(3.0 + 0.5) * 1.5 + 3.0 * 9.81 + 2.0 * 0.3], rtol=1e-14)


def test_armature_and_friction_on_the_puma():
    robot = armkit.load("puma560")
    q = robot.random_q(seed=2)
    qd = np.array([0.5, -0.3, 0.0, 1.0, -2.0, 0.0])  # zero speed: no Coulomb term
    qdd = np.linspace(-1, 1, 6)
    arm = np.array([lk.armature for lk in robot.links])
    visc = np.array([lk.viscous for lk in robot.links])
    coul = np.array([lk.coulomb for lk in robot.links])
    np.testing.assert_allclose(
        armkit.mass_matrix(robot, q) - armkit.mass_matrix(robot, q, armature=False),
        np.diag(arm),
        atol=1e-14,
    )
    rigid = armkit.inverse_dynamics(robot, q, qd, qdd, friction=False, armature=False)
    np.testing.assert_allclose(
        armkit.inverse_dynamics(robot, q, qd, qdd),
        rigid + arm * qdd + visc * qd + coul * np.sign(qd),
        rtol=1e-12,
    )
    tau = np.linspace(5, -5, 6)
    tau_f = visc * qd + coul * np.sign(qd)
    np.testing.assert_allclose(
        armkit.forward_dynamics(robot, q, qd, tau),
        armkit.forward_dynamics(robot, q, qd, tau - tau_f, friction=False),
        rtol=1e-12,
    )
    assert qd @ tau_f > 0  # friction takes power out


def test_external_wrench_adds_J_transpose_F(robot):
    """The wrench the robot exerts on its environment costs J^T F on top (as in statics);
    applied to the robot it is -J^T F; a Wrench with a point is moved to the end effector."""
    Q, QD, QDD = motion(robot, 5, 2)
    F = np.array([[3.0, -1.0, 2.0, 0.5, -0.2, 0.1]]) * np.arange(1, 6)[:, None]  # (5, 6)
    free = armkit.inverse_dynamics(robot, Q, QD, QDD)
    JtF = armkit.joint_torques(robot, Q, F)
    assert_rel(armkit.inverse_dynamics(robot, Q, QD, QDD, wrench=F) - free, JtF, 1e-12)
    assert_rel(armkit.inverse_dynamics(robot, Q, QD, QDD, wrench=F, applied=True) - free, -JtF)
    p_ee = armkit.fk(robot, Q[0])[:3, 3]
    w = Wrench(F[0, :3], F[0, 3:], point=p_ee).at(p_ee + np.array([0.1, 0.2, 0.3]))  # same wrench
    assert_rel(armkit.inverse_dynamics(robot, Q[0], QD[0], QDD[0], wrench=w) - free[0], JtF[0])
    # at rest, inverse dynamics is the statics of notes §4
    zero = np.zeros(robot.n)
    assert_rel(
        armkit.inverse_dynamics(robot, Q[0], zero, zero, wrench=F[0]),
        armkit.gravity_torques(robot, Q[0]) + armkit.joint_torques(robot, Q[0], F[0]),
    )


def test_payload_joins_the_link_that_holds_it(robot):
    q = robot.random_q(seed=3)
    m = 2.5
    zero = np.zeros(robot.n)
    held = armkit.inverse_dynamics(robot, q, zero, zero, payload=m)
    assert_rel(held, armkit.gravity_torques(robot, q) + armkit.payload_torques(robot, q, m))
    Jv = armkit.jacobian(robot, q)[:3]  # a point mass at the end effector: + m J_v^T J_v
    assert_rel(
        armkit.mass_matrix(robot, q, payload=m), armkit.mass_matrix(robot, q) + m * Jv.T @ Jv
    )
    k, p = robot.n - 1, np.array([0.05, -0.1, 0.2])
    Jk = armkit.jacobian(robot, q, link=k, point=p)[:3]
    assert_rel(
        armkit.mass_matrix(robot, q, payload=Payload(m, link=k, point=p)),
        armkit.mass_matrix(robot, q) + m * Jk.T @ Jk,
    )
    assert_rel(
        armkit.potential_energy(robot, q, payload=Payload(m, link=k, point=p))
        - armkit.potential_energy(robot, q),
        -m * robot.gravity @ armkit.fk_all(robot, q)[k][:3] @ [*p, 1.0],
    )


# ------------------------------------------------------------------------------ batches
@pytest.mark.parametrize("shape", [(), (1,), (5,), (3, 1, 2)])
def test_batched_equals_looped(shape):
    robot = make_robot("random-standard")
    n = robot.n
    rng = np.random.default_rng(0)
    Q = robot.random_q(shape, seed=1)
    QD, X = rng.normal(size=(*shape, n)), rng.normal(size=(*shape, n))
    F = np.array([1.0, 2.0, -1.0, 0.0, 0.3, 0.1])
    calls = {
        "mass_matrix": (lambda i: armkit.mass_matrix(robot, Q[i]), (n, n)),
        "christoffel": (lambda i: armkit.christoffel(robot, Q[i]), (n, n, n)),
        "coriolis_matrix": (lambda i: armkit.coriolis_matrix(robot, Q[i], QD[i]), (n, n)),
        "inverse": (lambda i: armkit.inverse_dynamics(robot, Q[i], QD[i], X[i]), (n,)),
        "inverse+": (
            lambda i: armkit.inverse_dynamics(robot, Q[i], QD[i], X[i], wrench=F, payload=1.0),
            (n,),
        ),
        "forward": (lambda i: armkit.forward_dynamics(robot, Q[i], QD[i], X[i]), (n,)),
        "forward+": (
            lambda i: armkit.forward_dynamics(robot, Q[i], QD[i], X[i], wrench=F, payload=1.0),
            (n,),
        ),
        "kinetic": (lambda i: armkit.kinetic_energy(robot, Q[i], QD[i]), ()),
        "potential": (lambda i: armkit.potential_energy(robot, Q[i]), ()),
    }
    for name, (call, tail) in calls.items():
        batch = call(Ellipsis)
        assert np.shape(batch) == (*shape, *tail), name
        for idx in np.ndindex(*shape):
            np.testing.assert_array_equal(batch[idx], call(idx), err_msg=name)


def test_inputs_broadcast_together():
    robot = make_robot("random-modified")
    n = robot.n
    Q = robot.random_q((3, 1, 2), seed=2)
    qd = np.linspace(-1, 1, 2 * n).reshape(2, n)
    qdd = np.linspace(1, -1, n)
    tau = armkit.inverse_dynamics(robot, Q, qd, qdd)
    assert tau.shape == (3, 1, 2, n)
    for idx in np.ndindex(3, 1, 2):
        np.testing.assert_array_equal(
            tau[idx], armkit.inverse_dynamics(robot, Q[idx], qd[idx[-1]], qdd)
        )
    F = np.ones((4, 1, 1, 1, 6))  # a batch of wrenches widens the batch
    assert armkit.inverse_dynamics(robot, Q, qd, qdd, wrench=F).shape == (4, 3, 1, 2, n)


def test_inputs_that_are_not_float64_contiguous_arrays():
    """Lists, ints, float32, read-only and strided arrays take the general path: same answer."""
    robot = armkit.load("puma560")
    q = robot.random_q(seed=1)
    qd = np.arange(6.0)
    ro = qd.copy()
    ro.setflags(write=False)
    expected = armkit.inverse_dynamics(robot, q, qd, qd)
    for v in (qd.tolist(), ro, np.arange(12.0)[::2] / 2, qd.astype(np.float32), range(6)):
        np.testing.assert_array_equal(armkit.inverse_dynamics(robot, q, v, v), expected)
    np.testing.assert_array_equal(
        armkit.mass_matrix(robot, q.tolist()), armkit.mass_matrix(robot, q)
    )


# ------------------------------------------------------------------------------ bad input
def test_wrong_shapes_name_the_argument():
    robot = armkit.load("puma560")
    z6, z5 = np.zeros(6), np.zeros(5)
    with pytest.raises(InputError, match=r"qd must have shape \(6,\) or \(\.\.\., 6\).*\(5,\)"):
        armkit.inverse_dynamics(robot, z6, z5, z6)
    with pytest.raises(InputError, match=r"tau must have shape"):
        armkit.forward_dynamics(robot, z6, z6, z5)
    with pytest.raises(InputError, match=r"q must have shape"):
        armkit.mass_matrix(robot, np.zeros((2, 5)))
    with pytest.raises(InputError, match="batch shapes do not broadcast"):
        armkit.coriolis_matrix(robot, np.zeros((3, 6)), np.zeros((2, 6)))
    with pytest.raises(InputError, match=r"F must be a Wrench or a 6-vector"):
        armkit.inverse_dynamics(robot, z6, z6, z6, wrench=[1, 2, 3])
    with pytest.raises(InputError, match="payload mass must be a finite number >= 0"):
        armkit.inverse_dynamics(robot, z6, z6, z6, payload=-1.0)
    with pytest.raises(InputError, match=r"payload must be a mass in kg or an armkit\.Payload"):
        armkit.mass_matrix(robot, z6, payload="heavy")


@pytest.mark.parametrize("bad", ["q", "qd", "qdd"])
def test_nan_and_inf_are_rejected(bad):
    robot = armkit.load("stanford")
    args = {"q": robot.random_q(seed=0), "qd": np.zeros(6), "qdd": np.zeros(6)}
    args[bad] = args[bad].copy()
    args[bad][2] = np.nan if bad != "qd" else np.inf
    with pytest.raises(InputError, match=rf"{bad} must be finite; {bad}\[2\] is (nan|inf)"):
        armkit.inverse_dynamics(robot, **args)
    args["tau"] = args.pop("qdd")
    name = "tau" if bad == "qdd" else bad
    with pytest.raises(InputError, match=rf"{name} must be finite; {name}\[2\] is"):
        armkit.forward_dynamics(robot, **args)
    if bad != "qdd":
        with pytest.raises(InputError, match=rf"{bad} must be finite"):
            armkit.coriolis_matrix(robot, args["q"], args["qd"])


def test_robot_without_inertial_parameters_is_refused():
    scara = armkit.load("scara")
    z = np.zeros(4)
    for call in (
        lambda: armkit.mass_matrix(scara, z),
        lambda: armkit.inverse_dynamics(scara, z, z, z),
        lambda: armkit.forward_dynamics(scara, z, z, z),
        lambda: armkit.coriolis_matrix(scara, z, z),
        lambda: armkit.christoffel(scara, z),
        lambda: armkit.kinetic_energy(scara, z, z),
    ):
        with pytest.raises(
            ModelError,
            match=r"needs the inertial parameters.*'scara'.*links 1 \('inner'\), 2 .*: give "
            r"each a mass \(kg\), com .*mass=0.0 makes a link massless",
        ):
            call()


def test_singular_mass_matrix_is_reported():
    """A planar 2R arm whose only mass is a point at the tip, with l1 = l2: folded back
    (q2 = pi) the tip sits on joint 1's axis, so joint 1 moves no inertia and its
    acceleration is not determined; forward dynamics says so instead of returning a number."""
    tip = dict(joint="revolute", a=1.0, mass=1.0, inertia=np.zeros((3, 3)))
    robot = armkit.Robot.from_dh([{**tip, "mass": 0.0}, tip], convention="standard")
    Q = np.array([[0.3, 0.5], [0.3, np.pi]])
    with pytest.raises(SingularityError, match=r"not positive definite.*joint\(s\) \[1\]"):
        armkit.forward_dynamics(robot, Q[1], np.zeros(2), np.ones(2))
    with pytest.raises(SingularityError, match=r"at configuration \(1,\)"):
        armkit.forward_dynamics(robot, Q, np.zeros(2), np.ones(2))
    assert np.all(np.isfinite(armkit.forward_dynamics(robot, Q[0], np.zeros(2), np.ones(2))))
    tau = armkit.inverse_dynamics(robot, Q[1], np.zeros(2), np.ones(2))  # still well defined
    assert np.all(np.isfinite(tau))


# ---------------------------------------------------------------------------------- CLI
def test_cli_dynamics_prints_the_terms():
    q, qd, qdd = [0.3, 0.5], [1.0, -2.0], [0.5, 0.25]
    out = run_json("dynamics", "planar-2r", "--q", "0.3,0.5", "--qd=1,-2", "--qdd", "0.5,0.25")
    params = (1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 1 / 12, 1 / 12, 9.81)
    D, c, g, _, _ = spong_closed_forms(params, np.array(q), np.array(qd))
    Cqd = np.einsum("ijk,i,j->k", c, qd, qd)
    np.testing.assert_allclose(out["D"], D, atol=1e-12)
    np.testing.assert_allclose(out["C_qd"], Cqd, atol=1e-12)
    np.testing.assert_allclose(out["g"], g, atol=1e-12)
    np.testing.assert_allclose(out["tau"], D @ qdd + Cqd + g, atol=1e-12)
    out = run_json("dynamics", "puma560", "--q=0,pi/4,-pi,0,pi/4,0", "--qd", "1,1,1,1,1,1",
                   "--tau", "1,2,3,0,0,0", "--payload", "2")  # fmt: skip
    robot = armkit.load("puma560")
    qdd = armkit.forward_dynamics(robot, [0, np.pi / 4, -np.pi, 0, np.pi / 4, 0], np.ones(6),
                                  [1, 2, 3, 0, 0, 0], payload=2.0)  # fmt: skip
    np.testing.assert_allclose(out["qdd"], qdd, rtol=1e-12)


def test_cli_dynamics_text_names_the_terms():
    r = run("dynamics", "puma560", "--q=0,45,-180,0,45,0", "--deg", "--qd=10,0,0,0,0,-5",
            "--tau", "1,2,3,0,0,0", "--wrench", "0,0,10,0,0,0")  # fmt: skip
    expected = [
        "D(q), the mass matrix",
        "C(q, qd) qd",
        "g(q) (gravity)",
        "J^T F (end-effector wrench)",
        "qdd = D^-1 (tau - (C qd + g + friction + J^T F))",
        "(deg/s^2; m/s^2)",
    ]
    for text in expected:
        assert text in r.stdout, text


def test_cli_dynamics_errors_are_one_line():
    assert_user_error(run("dynamics", "scara", "--q", "0,0,0,0", check=False),
                      "inertial parameters", "'scara'")  # fmt: skip
    assert_user_error(
        run("dynamics", "planar-2r", "--q", "0,0", "--qdd", "1,1", "--tau", "1,1", check=False),
        "not allowed with",
    )
    assert_user_error(run("dynamics", "planar-2r", "--q", "0,0", "--qd", "1", check=False),
                      "--qd needs 2 values")  # fmt: skip
