"""The linear model (issue 23): ``linearize`` against central differences of the equations of
motion and against Pinocchio's ABA derivatives, equilibria, poles, controllability, the LQR
gain and its errors, the LQR and resolved-acceleration controllers in a simulation, and
the symbolic A and B."""

from __future__ import annotations

import numpy as np
import pytest

import armkit
from armkit import InputError, SingularityError
from conftest import random_chain

UP = np.array([np.pi / 2, 0.0])  # planar-2r upright (gravity -y)


def state_rate(robot, x, tau):
    n = robot.n
    return np.concatenate([x[n:], armkit.forward_dynamics(robot, x[:n], x[n:], tau)])


def test_a_and_b_are_the_derivatives_of_the_equations_of_motion():
    """A = d/dx [qd; FD(q, qd, tau)], B = d/dtau, by central differences, on a 5-joint
    chain with prismatic joints and friction, about a moving state and a given torque."""
    robot = random_chain(8, n=5).replace(
        links=tuple(lk.replace(viscous=0.2 * i) for i, lk in enumerate(random_chain(8, n=5).links))
    )
    rng = np.random.default_rng(1)
    q, qd, tau = robot.random_q(seed=2), rng.normal(size=5), rng.normal(size=5)
    lin = armkit.linearize(robot, q, qd, tau)
    x = np.concatenate([q, qd])
    h = 1e-6
    A = np.stack([(state_rate(robot, x + h * e, tau) - state_rate(robot, x - h * e, tau)) / (2 * h)
                  for e in np.eye(10)], axis=1)  # fmt: skip
    B = np.stack([(state_rate(robot, x, tau + h * e) - state_rate(robot, x, tau - h * e)) / (2 * h)
                  for e in np.eye(5)], axis=1)  # fmt: skip
    np.testing.assert_allclose(lin.A, A, rtol=0, atol=1e-6 * np.abs(A).max())
    np.testing.assert_allclose(lin.B, B, rtol=0, atol=1e-6 * np.abs(B).max())
    assert not lin.is_equilibrium  # it moves
    np.testing.assert_allclose(lin.xdot0, state_rate(robot, x, tau), rtol=1e-12)


def test_the_default_torque_holds_the_state():
    robot = armkit.load("panda")
    q = robot.random_q(seed=3)
    lin = armkit.linearize(robot, q)
    np.testing.assert_array_equal(lin.tau0, armkit.inverse_dynamics(robot, q, np.zeros(7),
                                                                    np.zeros(7)))  # fmt: skip
    assert lin.is_equilibrium
    assert np.abs(lin.qdd0).max() < 1e-9
    # the same model as with that torque given (qdd = 0 up to rounding there)
    given = armkit.linearize(robot, q, tau0=lin.tau0)
    np.testing.assert_allclose(given.A, lin.A, rtol=0, atol=1e-9 * np.abs(lin.A).max())
    np.testing.assert_allclose(given.B, lin.B, rtol=0, atol=1e-12 * np.abs(lin.B).max())
    # a torque that does not hold it: not an equilibrium
    assert not armkit.linearize(robot, q, tau0=lin.tau0 + 1.0).is_equilibrium


def test_every_path_gives_the_same_model():
    """The fast path (one float64 array), the general one (lists) and the options' path
    (friction=True given) agree bit for bit."""
    robot = armkit.load("puma560")
    q, qd = robot.random_q(seed=4), np.full(6, 0.3)
    fast = armkit.linearize(robot, q, qd)
    for other in (armkit.linearize(robot, list(q), list(qd)),
                  armkit.linearize(robot, q, qd, friction=True, armature=True)):  # fmt: skip
        np.testing.assert_array_equal(fast.A, other.A)
        np.testing.assert_array_equal(fast.B, other.B)
        np.testing.assert_array_equal(fast.tau0, other.tau0)


def test_the_upright_two_link_arm():
    """Upright, both links straight up: an equilibrium with no holding torque, A's lower
    left block -D^-1 dg/dq, one pole in the right half-plane (it falls), controllable."""
    robot = armkit.load("planar-2r")
    lin = armkit.linearize(robot, UP)
    assert lin.is_equilibrium
    np.testing.assert_allclose(lin.tau0, 0.0, atol=1e-12)
    D = armkit.mass_matrix(robot, UP)
    h = 1e-6
    dg = np.stack([(armkit.gravity_torques(robot, UP + h * e)
                    - armkit.gravity_torques(robot, UP - h * e)) / (2 * h)
                   for e in np.eye(2)], axis=1)  # fmt: skip
    np.testing.assert_allclose(lin.A[2:, :2], -np.linalg.solve(D, dg), atol=1e-7)
    np.testing.assert_allclose(lin.A[:2, 2:], np.eye(2))
    np.testing.assert_allclose(lin.B[2:], np.linalg.inv(D), atol=1e-12)
    assert lin.eigenvalues[0].real > 1.0 and not lin.stable
    assert lin.controllable and lin.controllability_rank == 4
    # hanging straight down: stable in the sense that no pole grows (no damping: on the axis)
    down = armkit.linearize(robot, -UP)
    assert np.all(np.abs(down.eigenvalues.real) < 1e-9)


def test_lqr_stabilises_the_linear_arm():
    lin = armkit.linearize(armkit.load("planar-2r"), UP)
    K = lin.lqr(np.diag([100.0, 100.0, 1.0, 1.0]), np.eye(2))
    assert K.shape == (2, 4)
    closed = lin.closed_loop_eigenvalues(K)
    assert np.all(closed.real < 0)
    # the Riccati equation holds: K = R^-1 B^T P with A^T P + P A - P B R^-1 B^T P + Q = 0
    from scipy.linalg import solve_continuous_are

    P = solve_continuous_are(lin.A, lin.B, np.diag([100.0, 100, 1, 1]), np.eye(2))
    np.testing.assert_allclose(K, lin.B.T @ P, rtol=1e-10)
    np.testing.assert_array_equal(lin.lqr([100.0, 100, 1, 1], [1.0, 1.0]), K)  # diagonals


@pytest.mark.parametrize(
    ("Q", "R", "message"),
    [
        (np.eye(3), np.eye(2), r"Q must have shape \(4, 4\)"),
        (np.eye(4), np.eye(3), r"R must have shape \(2, 2\)"),
        (np.triu(np.ones((4, 4))), np.eye(2), "Q must be symmetric"),
        (-np.eye(4), np.eye(2), "Q must be positive semi-definite"),
        (np.eye(4), np.diag([1.0, 0.0]), "R must be positive definite"),
        (np.eye(4), [[1.0, 2.0], [2.0, 1.0]], "R must be positive definite"),
        (np.full((4, 4), np.nan), np.eye(2), "Q must be finite"),
        ("x", np.eye(2), "Q must be numeric"),
    ],
)
def test_lqr_refuses_bad_weights(Q, R, message):
    lin = armkit.linearize(armkit.load("planar-2r"), UP)
    with pytest.raises(InputError, match=message):
        lin.lqr(Q, R)


def test_lqr_refuses_an_uncontrollable_pair():
    """The two-link arm in space (no gravity) with its elbow motor dead: the one torque
    moves the arm along one direction of D^-1 only, so half the state is out of reach
    (the arm with both motors, or upright under gravity with one, is controllable)."""
    robot = armkit.load("planar-2r").replace(gravity=[0.0, 0.0, 0.0])
    lin = armkit.linearize(robot, np.array([0.3, 0.5]))
    assert lin.controllable
    dead = armkit.LinearModel(lin.A, lin.B * [[1.0, 0.0]], lin.q0, lin.qd0, lin.tau0, robot)
    assert not dead.controllable and dead.controllability_rank == 2
    with pytest.raises(InputError, match=r"not controllable .*rank 2 of 4"):
        dead.lqr(np.eye(4), np.eye(2))
    up = armkit.linearize(armkit.load("planar-2r"), UP)
    assert armkit.LinearModel(up.A, up.B * [[1.0, 0.0]], up.q0, up.qd0, up.tau0,
                              up.robot).controllable  # fmt: skip


def test_bad_states_are_refused():
    robot = armkit.load("planar-2r")
    with pytest.raises(InputError, match=r"q0 must have shape \(2,\)"):
        armkit.linearize(robot, [1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="a linear model is about one state"):
        armkit.linearize(robot, np.zeros((3, 2)))
    with pytest.raises(InputError, match=r"qd0 must be finite"):
        armkit.linearize(robot, UP, [np.nan, 0.0])
    with pytest.raises(InputError, match=r"tau0 must have shape"):
        armkit.linearize(robot, UP, None, [1.0])
    with pytest.raises(InputError, match="friction must be True or False"):
        armkit.linearize(robot, UP, friction="yes")
    massless = armkit.Robot.from_dh(
        [dict(a=1.0, mass=1.0, com=[-0.5, 0, 0], inertia=np.eye(3) * 0.01),
         dict(a=1.0, mass=0.0, com=[0, 0, 0], inertia=np.zeros((3, 3)))],
        convention="standard", gravity=[0, -9.81, 0],
    )  # fmt: skip
    with pytest.raises(SingularityError, match="not positive definite"):
        armkit.linearize(massless, np.array([0.1, 0.2]))


# ------------------------------------------------------------------------- controllers
def test_lqr_balances_the_arm_and_without_it_the_arm_falls():
    robot = armkit.load("planar-2r")
    lin = armkit.linearize(robot, UP)
    ctrl = armkit.LQR(lin, np.diag([100.0, 100.0, 1.0, 1.0]), np.eye(2))
    np.testing.assert_allclose(ctrl(0.0, UP, np.zeros(2)), lin.tau0, atol=1e-12)
    q0 = UP + [0.1, 0.0]
    held = armkit.simulate(robot, q0, duration=3.0, method="rk4", dt=5e-3, tau=ctrl,
                           joint_limits="ignore", progress=False)  # fmt: skip
    tip = armkit.fk(robot, held.q[-1])[:3, 3]
    assert np.linalg.norm(tip - armkit.fk(robot, UP)[:3, 3]) < 1e-3
    fell = armkit.simulate(robot, q0, duration=3.0, method="rk4", dt=5e-3,
                           joint_limits="ignore", progress=False)  # fmt: skip
    assert np.abs(fell.q - UP).max() > 1.0
    with pytest.raises(InputError, match=r"LQR needs an armkit\.LinearModel"):
        armkit.LQR("model", np.eye(4), np.eye(2))
    limited = armkit.LQR(lin, np.eye(4), np.eye(2), tau_max=0.5)
    assert np.abs(limited(0.0, UP + 1.0, np.ones(2))).max() == 0.5


def test_resolved_acceleration_tracks_a_moving_pose():
    """With the model exact, the pose error obeys e'' + Kd e' + Kp e = 0: from an error at
    rest it falls as a damped oscillator, here checked against the closed form on the
    position rows (critically damped, Kp = w^2, Kd = 2 w)."""
    robot = armkit.load("planar-3r")
    q0 = np.array([0.3, 0.6, -0.4])
    T0 = armkit.fk(robot, q0)
    offset = np.array([0.02, -0.01, 0.0])

    def hold(t):
        T = T0.copy()
        T[:3, 3] += offset
        return T, np.zeros(6), np.zeros(6)

    w = 10.0
    ctrl = armkit.ResolvedAcceleration(robot, hold, kp=w * w, kd=2 * w, rows="x,y,wz")
    run = armkit.simulate(robot, q0, duration=0.5, method="rk4", dt=1e-3, substeps=2,
                          tau=ctrl, friction=False, joint_limits="ignore",
                          progress=False)  # fmt: skip
    p = armkit.fk(robot, run.q)[:, :3, 3]
    e = (T0[:3, 3] + offset) - p
    closed = offset * ((1 + w * run.t) * np.exp(-w * run.t))[:, None]
    assert np.abs(e[:, :2] - closed[:, :2]).max() < 1e-8
    np.testing.assert_allclose(ctrl.error(run.t[-1], run.q[-1])[[0, 1, 5]],
                               e[-1][[0, 1, 2]] * [1, 1, 0], atol=1e-6)  # fmt: skip
    with pytest.raises(InputError, match="path must be a callable"):
        armkit.ResolvedAcceleration(robot, T0)


# ----------------------------------------------------------------------------- symbolic
def test_symbolic_linearize_equals_the_numeric_one():
    import sympy as sp

    import armkit.symbolic as S

    robot = armkit.load("planar-2r")
    A, B = S.linearize(robot)
    q, qd, _ = S.joint_symbols(robot)
    assert A.shape == (4, 4) and B.shape == (4, 2)
    assert B.free_symbols <= set(q)
    fA = sp.lambdify([*q, *qd], A, "numpy")
    fB = sp.lambdify([*q, *qd], B, "numpy")
    for q0, qd0 in ((UP, np.zeros(2)), (np.array([0.3, -1.2]), np.array([0.5, -0.7]))):
        lin = armkit.linearize(robot, q0, qd0)
        np.testing.assert_allclose(np.array(fA(*q0, *qd0), dtype=float), lin.A, atol=1e-12)
        np.testing.assert_allclose(np.array(fB(*q0, *qd0), dtype=float), lin.B, atol=1e-12)


# ---------------------------------------------------------------------------------- CLI
def test_the_command_prints_a_b_the_poles_and_the_verdict():
    from clirun import run, run_json

    out = run("linearize", "planar-2r", "--q=pi/2,0").stdout
    assert "the state is an equilibrium" in out
    assert "2 with a positive real part: unstable about this state" in out
    assert "controllable: True (rank 4 of 4)" in out
    lin = armkit.linearize(armkit.load("planar-2r"), UP)
    data = run_json("linearize", "planar-2r", "--q=pi/2,0")
    np.testing.assert_allclose(data["A"], lin.A, rtol=1e-15)
    np.testing.assert_allclose(data["B"], lin.B, rtol=1e-15)
    lam = np.array([complex(*z) for z in data["eigenvalues"]])
    np.testing.assert_allclose(lam, lin.eigenvalues, rtol=1e-15)
    assert data["equilibrium"] is True and data["controllable"] is True
    moving = run("linearize", "planar-2r", "--q=0,0", "--qd=1,0").stdout
    assert "is NOT an equilibrium (it moves: qd != 0)" in moving
    pushed = run_json("linearize", "planar-2r", "--q=0,0", "--tau=1,1")
    assert pushed["equilibrium"] is False and pushed["tau0"] == [1.0, 1.0]


def test_the_command_says_what_is_wrong_in_one_line():
    from clirun import assert_user_error, run

    assert_user_error(run("linearize", "planar-2r", "--q=1,2,3", check=False),
                      "--q needs 2 values")  # fmt: skip
    assert_user_error(run("linearize", "scara", "--q=0,0,0,0", check=False),
                      "needs the inertial parameters")  # fmt: skip
    assert_user_error(run("linearize", "planar-2r", "--q=0,0", "--qd=nan,0", check=False))
