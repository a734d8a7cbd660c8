"""The derivatives of the dynamics and of the Jacobian (issue 23) against Pinocchio's
computeRNEADerivatives, computeABADerivatives and getFrameJacobianTimeVariation, against
central differences of inverse_dynamics, forward_dynamics and jacobian, along a simulated
trajectory, batched against looped, and on bad input."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armkit
from armkit import InputError, Payload, SingularityError
from armkit.urdf import read_urdf_file
from conftest import make_robot, random_chain
from pin_dh import add_point_frame, build
from test_dynamics import assert_rel as relative_error_at_most
from urdf_cases import DATA

REL = 1e-10  # the acceptance tolerance, relative to the size of the quantity


def assert_rel(actual, expected, rel=REL):
    """``max |actual - expected| <= rel * max |expected|``."""
    relative_error_at_most(actual, expected, rel)


def states(robot, count, seed):
    rng = np.random.default_rng(seed)
    q = robot.random_q(count, seed=seed)
    return q, rng.normal(size=(count, robot.n)), rng.normal(size=(count, robot.n))


# ------------------------------------------------------------------ against Pinocchio
def check_pinocchio(robot, model, data, to_pin, count=4, seed=7):
    """armkit's derivatives (friction and armature off: Pinocchio has neither in RNEA's
    derivatives) against Pinocchio's at ``count`` states; ``to_pin(q)`` is Pinocchio's q."""
    Q, QD, QDD = states(robot, count, seed)
    dq, dqd = armkit.inverse_dynamics_derivatives(robot, Q, QD, QDD, friction=False,
                                                  armature=False)  # fmt: skip
    TAU = armkit.inverse_dynamics(robot, Q, QD, QDD, friction=False, armature=False) + 0.5
    fq, fqd, Minv = armkit.forward_dynamics_derivatives(robot, Q, QD, TAU, friction=False,
                                                        armature=False)  # fmt: skip
    for b in range(count):
        q = to_pin(Q[b])
        pin.computeRNEADerivatives(model, data, q, QD[b], QDD[b])
        assert_rel(dq[b], data.dtau_dq)
        assert_rel(dqd[b], data.dtau_dv)
        pin.computeABADerivatives(model, data, q, QD[b], TAU[b])
        assert_rel(fq[b], data.ddq_dq)
        assert_rel(fqd[b], data.ddq_dv)
        assert_rel(Minv[b], np.triu(data.Minv) + np.triu(data.Minv, 1).T)


def without_armature(robot):
    return robot.replace(links=tuple(lk.replace(armature=0.0) for lk in robot.links))


def test_against_pinocchio(robot):
    """The built-in arms of the acceptance set and random standard and modified DH chains
    with prismatic joints, a base and a tool."""
    robot = without_armature(robot)
    model, data, _, _ = build(robot)
    check_pinocchio(robot, model, data, lambda q: q)


@pytest.mark.parametrize("name", ["ur5", "planar-2r", "cylindrical", "planar-3r"])
def test_against_pinocchio_other_builtins(name):
    robot = without_armature(armkit.load(name))
    model, data, _, _ = build(robot)
    check_pinocchio(robot, model, data, lambda q: q, count=2)


@pytest.mark.parametrize(
    ("name", "tip", "lock"),
    [("ur5_robot.urdf", "tool0", ()),
     ("panda.urdf", "panda_hand_tcp", ("panda_finger_joint1", "panda_finger_joint2"))],
)  # fmt: skip
def test_against_pinocchio_on_urdf_files(name, tip, lock):
    """Pinocchio reading the URDF file itself, armkit reading it with its own reader."""
    robot = read_urdf_file(DATA / name, tip=tip).robot
    model = pin.buildModelFromUrdf(str(DATA / name))
    if lock:
        ids = [model.getJointId(j) for j in lock]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    model.gravity = pin.Motion(np.array(robot.gravity), np.zeros(3))
    assert model.nv == robot.n and model.nq == robot.n  # no continuous joints here
    check_pinocchio(without_armature(robot), model, model.createData(), lambda q: q, count=2)


# ----------------------------------------------------------------- central differences
def assert_central(exact, f, x, rel=1e-7, h=1e-6):
    """``exact`` is ``df/dx`` by central differences (column k for ``x_k``): to ``rel`` of its
    size, plus the differences' own rounding, about ``1e-16 |f| / h``."""
    cols = []
    for k in range(x.shape[0]):
        e = np.zeros_like(x)
        e[k] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    fd = np.stack(cols, axis=-1)
    rounding = 1e-8 * float(np.abs(f(x)).max())  # 100 eps |f| / h
    err = float(np.abs(exact - fd).max())
    assert err <= rel * float(np.abs(fd).max()) + rounding, (err, np.abs(fd).max(), rounding)


CHAINS = {name: make_robot(name) for name in ("puma560", "stanford", "random-modified")}
with_friction = random_chain(21, n=5).replace(
    links=tuple(lk.replace(viscous=0.3 + i, coulomb=0.2, armature=0.05 * i)
                for i, lk in enumerate(random_chain(21, n=5).links))
)  # fmt: skip
CHAINS["random-friction"] = with_friction


@settings(max_examples=12)
@given(
    name=st.sampled_from(sorted(CHAINS)),
    seed=st.integers(0, 2**16),
    speed=st.sampled_from([0.0, 1e-3, 1.0, 4.0]),
    near_singular=st.booleans(),
)
def test_inverse_and_forward_derivatives_are_central_differences(name, seed, speed,
                                                                 near_singular):  # fmt: skip
    """Exact derivatives against central differences (1e-6 steps: agreement to about
    1e-7 of the size); states drawn at rest, slow and fast, near-singular ones included
    (the wrist of the PUMA 560 nearly straight). A wrench and a payload ride along."""
    robot = CHAINS[name]
    rng = np.random.default_rng(seed)
    q = robot.random_q(seed=seed)
    if near_singular and name == "puma560":
        q[4] = 1e-7  # wrist axes 4 and 6 in line
    qd = speed * rng.normal(size=robot.n)
    qd[np.abs(qd) < 1e-4] = 1e-2 if speed else 0.0  # Coulomb: stay off its step
    qdd = rng.normal(size=robot.n)
    F = rng.normal(size=6)
    opts = dict(wrench=F, payload=Payload(0.7, point=[0.01, 0.02, 0.03]))
    dq, dqd = armkit.inverse_dynamics_derivatives(robot, q, qd, qdd, **opts)
    assert_central(dq, lambda x: armkit.inverse_dynamics(robot, x, qd, qdd, **opts), q)
    if speed or not robot.links[0].coulomb:  # (Coulomb's step is at qd = 0)
        assert_central(dqd, lambda x: armkit.inverse_dynamics(robot, q, x, qdd, **opts), qd)
    tau = armkit.inverse_dynamics(robot, q, qd, qdd, **opts) + rng.normal(size=robot.n)
    fq, fqd, Dinv = armkit.forward_dynamics_derivatives(robot, q, qd, tau, **opts)
    assert_central(fq, lambda x: armkit.forward_dynamics(robot, x, qd, tau, **opts), q, 1e-6)
    if speed or not robot.links[0].coulomb:
        assert_central(fqd, lambda x: armkit.forward_dynamics(robot, q, x, tau, **opts), qd, 1e-6)
    D = armkit.mass_matrix(robot, q, payload=opts["payload"])
    assert_rel(Dinv @ D, np.eye(robot.n), 1e-10)


def test_friction_gives_the_viscous_term_and_coulomb_nothing():
    robot = with_friction
    q, qd, qdd = (x[0] for x in states(robot, 1, 3))
    _, with_f = armkit.inverse_dynamics_derivatives(robot, q, qd, qdd)
    _, without = armkit.inverse_dynamics_derivatives(robot, q, qd, qdd, friction=False)
    np.testing.assert_allclose(with_f - without, np.diag([lk.viscous for lk in robot.links]),
                               rtol=0, atol=1e-12)  # fmt: skip


# ----------------------------------------------------------------------------- dJ/dt
def test_jacobian_derivative_against_pinocchio():
    """``getFrameJacobianTimeVariation`` in LOCAL_WORLD_ALIGNED (world axes at the frame's
    point), at the end effector and at a point of a middle link."""
    for name in ("puma560", "random-standard", "random-modified"):
        robot = make_robot(name)
        model, data, ee, frame_ids = build(robot)
        point = np.array([0.1, -0.2, 0.05])
        pf = add_point_frame(model, robot, 3, point, frame_ids)
        data = model.createData()
        Q, QD, _ = states(robot, 3, 11)
        Jd = armkit.jacobian_derivative(robot, Q, QD)
        Jd3 = armkit.jacobian_derivative(robot, Q, QD, link=3, point=point)
        for b in range(3):
            pin.computeJointJacobiansTimeVariation(model, data, Q[b], QD[b])
            pin.updateFramePlacements(model, data)
            frame = pin.LOCAL_WORLD_ALIGNED
            assert_rel(Jd[b], pin.getFrameJacobianTimeVariation(model, data, ee, frame))
            assert_rel(Jd3[b], pin.getFrameJacobianTimeVariation(model, data, pf, frame))


@pytest.mark.parametrize("frame", ["world", "local", "ee"])
@pytest.mark.parametrize("where", [{}, {"link": 4, "point": [0.1, 0.0, -0.2]}, {"link": 1}])
def test_jacobian_derivative_is_the_rate_of_the_jacobian(frame, where):
    """``dJ/dt`` against central differences of :func:`armkit.jacobian` along ``q + t qd``,
    for every frame J is expressed in and points of the end effector and of inner links."""
    robot = make_robot("random-modified")
    Q, QD, _ = states(robot, 3, 5)
    Jd = armkit.jacobian_derivative(robot, Q, QD, frame=frame, **where)
    h = 1e-6
    J = [armkit.jacobian(robot, Q + s * h * QD, frame=frame, **where) for s in (1, -1)]
    rate = (J[0] - J[1]) / (2 * h)
    rounding = 1e-8 * float(np.abs(J[0]).max())  # the differences' own, 100 eps |J| / h
    assert float(np.abs(Jd - rate).max()) <= 1e-7 * float(np.abs(rate).max()) + rounding
    bias = armkit.bias_acceleration(robot, Q, QD, frame=frame, **where)
    np.testing.assert_allclose(bias, np.einsum("bij,bj->bi", Jd, QD), rtol=0, atol=1e-13)


def test_jacobian_derivative_along_a_simulated_trajectory():
    """Along a simulated free swing, ``dJ/dt`` is the rate of J and ``J qdd + dJ/dt qd`` the
    rate of ``J qd`` (the end effector's acceleration), by central differences over samples
    0.2 ms apart (to about 1e-6 of the size)."""
    robot = armkit.load("puma560")
    dt = 2e-4
    run = armkit.simulate(robot, robot.random_q(seed=4), np.full(6, 0.5), duration=0.004,
                          method="rk4", dt=dt, substeps=4, friction=False,
                          progress=False)  # fmt: skip
    q, qd = run.q, run.qd
    J = armkit.jacobian(robot, q)
    Jd = armkit.jacobian_derivative(robot, q, qd)
    rate = (J[2:] - J[:-2]) / (2 * dt)
    assert_rel(Jd[1:-1], rate, 1e-5)
    qdd = armkit.forward_dynamics(robot, q, qd, np.zeros(6), friction=False)
    xdd = np.einsum("bij,bj->bi", J, qdd) + armkit.bias_acceleration(robot, q, qd)
    xd = np.einsum("bij,bj->bi", J, qd)
    assert_rel(xdd[1:-1], (xd[2:] - xd[:-2]) / (2 * dt), 1e-5)


def test_the_cylindrical_arm_by_hand():
    """The cylindrical arm with its turn at rest, its slides moving: the slides' columns
    ``[z; 0]`` keep their directions, the turn's ``[z_0 x (p - o_0); z_0]`` changes only by
    its moment arm, ``z_0 x pdot`` (pdot = J qd)."""
    robot = armkit.load("cylindrical")
    q, qd, _ = states(robot, 1, 2)
    qd = qd[0] * [0.0, 1.0, 1.0]
    Jd = armkit.jacobian_derivative(robot, q[0], qd)
    J = armkit.jacobian(robot, q[0])
    expected = np.zeros((6, 3))
    expected[:3, 0] = np.cross(J[3:, 0], J[:3] @ qd)
    np.testing.assert_allclose(Jd, expected, rtol=0, atol=1e-15)


# -------------------------------------------------------------- batches and repetition
FUNCTIONS = {
    "inverse_dynamics_derivatives": lambda r, q, qd, x: armkit.inverse_dynamics_derivatives(
        r, q, qd, x),
    "forward_dynamics_derivatives": lambda r, q, qd, x: armkit.forward_dynamics_derivatives(
        r, q, qd, x),
    "jacobian_derivative": lambda r, q, qd, x: (armkit.jacobian_derivative(r, q, qd),),
    "bias_acceleration": lambda r, q, qd, x: (armkit.bias_acceleration(r, q, qd),),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
@pytest.mark.parametrize("shape", [(), (1,), (5,), (3, 1, 2), (3, 7)])  # 21: in lanes
def test_a_batch_equals_a_loop_of_single_calls(name, shape):
    robot = armkit.load("panda")
    count = int(np.prod(shape))
    Q, QD, X = states(robot, max(count, 1), 2)
    Q, QD, X = (a[:count].reshape(*shape, robot.n) for a in (Q, QD, X))
    f = FUNCTIONS[name]
    batch = f(robot, Q, QD, X)
    for idx in np.ndindex(*shape):
        one = f(robot, Q[idx], QD[idx], X[idx])
        for a, b in zip(batch, one, strict=True):
            np.testing.assert_array_equal(a[idx], b)
    if shape == (5,):  # one qd for the whole batch broadcasts
        shared = f(robot, Q, QD[0], X)
        for a, b in zip(shared, f(robot, Q, np.broadcast_to(QD[0], Q.shape), X), strict=True):
            np.testing.assert_array_equal(a, b)


def test_repeated_calls_give_identical_results():
    """Nothing accumulates from call to call (Pinocchio once did: pinocchio#607)."""
    robot = armkit.load("puma560")
    Q, QD, X = states(robot, 3, 9)
    for f in FUNCTIONS.values():
        first = [np.copy(a) for a in f(robot, Q[0], QD[0], X[0])]
        f(robot, Q, QD, X)  # a batch in between
        f(robot, Q[1], QD[1], X[1])
        for a, b in zip(first, f(robot, Q[0], QD[0], X[0]), strict=True):
            np.testing.assert_array_equal(a, b)


# --------------------------------------------------------------------------- bad input
def test_bad_input_is_refused_with_the_field_named():
    robot = armkit.load("puma560")
    q = np.zeros(6)
    with pytest.raises(InputError, match=r"qd must have shape \(6,\)"):
        armkit.inverse_dynamics_derivatives(robot, q, np.zeros(5), q)
    with pytest.raises(InputError, match=r"qdd must be finite; qdd\[2\] is nan"):
        armkit.inverse_dynamics_derivatives(robot, q, q, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(InputError, match=r"tau must have shape"):
        armkit.forward_dynamics_derivatives(robot, q, q, np.zeros((2, 3)))
    with pytest.raises(InputError, match="batch shapes do not broadcast"):
        armkit.forward_dynamics_derivatives(robot, np.zeros((2, 6)), np.zeros((3, 6)), q)
    with pytest.raises(InputError, match=r"frame must be one of"):
        armkit.jacobian_derivative(robot, q, q, frame="tool")
    with pytest.raises(InputError, match=r"qd must be finite"):
        armkit.bias_acceleration(robot, q, [np.inf, 0, 0, 0, 0, 0])
    with pytest.raises(InputError, match="payload mass must be a finite number >= 0"):
        armkit.inverse_dynamics_derivatives(robot, q, q, q, payload=-1.0)
    with pytest.raises(InputError, match=r"beyond float64's range"):
        armkit.inverse_dynamics_derivatives(robot, q, np.full(6, 1e200), q)


def test_a_singular_mass_matrix_is_reported():
    robot = armkit.Robot.from_dh(
        [dict(a=1.0, mass=1.0, com=[-0.5, 0, 0], inertia=np.eye(3) * 0.01),
         dict(a=1.0, mass=0.0, com=[0, 0, 0], inertia=np.zeros((3, 3)))],
        convention="standard", gravity=[0, -9.81, 0],
    )  # fmt: skip
    with pytest.raises(SingularityError, match=r"joint\(s\) \[2\] move no inertia"):
        armkit.forward_dynamics_derivatives(robot, [0.1, 0.2], [0, 0], [0, 0])
    with pytest.raises(SingularityError, match=r"at configuration \(0,\)"):
        armkit.forward_dynamics_derivatives(robot, [[0.1, 0.2]] * 2, [0, 0], [0, 0])
    with pytest.raises(SingularityError, match=r"at configuration \(0,\)"):  # a block in lanes
        armkit.forward_dynamics_derivatives(robot, [[0.1, 0.2]] * 11, [0, 0], [0, 0])


# ----------------------------------------------------------------- the kernels' steps
@pytest.mark.parametrize("k", [1, 2, 6, 7])
def test_the_inverse_from_the_cholesky_factor(k):
    """``cholesky_inverse`` (forward dynamics' ``D^-1``) is the inverse, exactly symmetric,
    also of an ill-conditioned matrix (to its condition number)."""
    from armkit._kernels.linalg import cholesky, cholesky_inverse

    rng = np.random.default_rng(k)
    for spread in (1.0, 1e6):
        U, _ = np.linalg.qr(rng.normal(size=(k, k)))
        A = (U * np.geomspace(1.0, spread, k)) @ U.T
        A = (A + A.T) / 2
        L, Li, X = np.zeros((k, k)), np.zeros((k, k)), np.zeros((k, k))
        assert cholesky(A, k, L)
        cholesky_inverse(L, k, Li, X)
        np.testing.assert_array_equal(X, X.T)
        assert_rel(X, np.linalg.inv(A), 1e-14 * spread)


def test_joint_accelerations_added_to_the_outward_pass():
    """``add_joint_accelerations`` turns ``link_motions`` at ``qdd = 0`` into it at qdd."""
    from numba import njit

    from armkit._kernels import derivatives as kd
    from armkit._kernels.dynamics import chain_at_point, scratch

    @njit
    def both(model, q, qd, qdd):
        n, first = q.shape[1], np.int64(0)
        S, M, frames = scratch(q, n)
        chain_at_point(model, q, first, S, M, frames)
        W, W0 = np.empty((n, kd._WIDTH)), np.empty((n, kd._WIDTH))
        kd.link_motions(model, qd, qdd, first, S, M, W)
        kd.link_motions(model, qd, np.zeros_like(qdd), first, S, M, W0)
        kd.add_joint_accelerations(qdd, S, M, W0)
        return W[:, : kd._P], W0[:, : kd._P]

    robot = armkit.load("panda")
    Q, QD, QDD = states(robot, 3, 4)
    for b in range(3):
        W, W0 = both(robot.packed, Q[b : b + 1], QD[b : b + 1], QDD[b : b + 1])
        assert_rel(W0, W, 1e-13)
