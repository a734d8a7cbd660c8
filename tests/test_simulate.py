"""armkit.simulate against independent integrations and the textbook (issue 12's acceptance):
Pinocchio's ABA in scipy's DOP853 at 1e-12 on 7-joint chains with prismatic joints
(standard and modified DH), a rod pendulum's elliptic-integral period, Spong's closed-form
elbow arm, energy drift, controllers with closed-form errors, joint limits."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp
from scipy.special import ellipk

import armkit
from armkit.interop import to_pinocchio
from conftest import random_chain

DURATION = 0.4


def pinocchio_reference(robot, q0, qd0, duration, tau=None, t_eval=None):
    """Pinocchio's ABA integrated by scipy's DOP853 at rtol = atol = 1e-12 (written here,
    independent of armkit's integrators)."""
    pm = to_pinocchio(robot)
    n = robot.n
    zero = np.zeros(n)

    def f(t, y):
        q, v = y[:n], y[n:]
        u = zero if tau is None else tau(t, q, v)
        return np.concatenate([v, pin.aba(pm.model, pm.data, q, v, u)])

    sol = solve_ivp(f, (0, duration), np.concatenate([q0, qd0]), method="DOP853",
                    rtol=1e-12, atol=1e-12, t_eval=t_eval)  # fmt: skip
    assert sol.success
    return sol.y.T


def start(robot, seed):
    rng = np.random.default_rng(seed)
    lim = robot.qlim
    q0 = lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.uniform(0.3, 0.7, robot.n)
    return q0, rng.uniform(-0.5, 0.5, robot.n)


@pytest.fixture(scope="module", params=["standard", "modified"])
def chain(request):
    """A 7-joint chain R P R R P R R with base, tool and random inertias; its start and
    Pinocchio's final state."""
    robot = random_chain(21 if request.param == "standard" else 22, n=7, convention=request.param)
    assert {"prismatic", "revolute"} <= set(robot.joint_types) and robot.n == 7
    q0, qd0 = start(robot, 5)
    ref = pinocchio_reference(robot, q0, qd0, DURATION)
    return robot, q0, qd0, ref[-1]


def test_adaptive_matches_pinocchio_to_1e_7(chain):
    robot, q0, qd0, final = chain
    for method in ("DOP853", "RK45"):
        tr = armkit.simulate(robot, q0, qd0, duration=DURATION, method=method, rtol=1e-11,
                             atol=1e-11, joint_limits="ignore")  # fmt: skip
        assert tr.completed and tr.t[-1] == DURATION
        err = np.abs(np.concatenate([tr.q[-1], tr.qd[-1]]) - final).max()
        assert err < 1e-7, (method, err)
        assert np.abs(final).max() > 0.1  # it moved


def test_rk4_at_1ms_matches_pinocchio_to_1e_6(chain):
    robot, q0, qd0, final = chain
    tr = armkit.simulate(robot, q0, qd0, duration=DURATION, method="rk4", dt=1e-3,
                         joint_limits="ignore")  # fmt: skip
    assert tr.completed and len(tr.t) == 401 and tr.t[-1] == DURATION
    assert np.abs(np.concatenate([tr.q[-1], tr.qd[-1]]) - final).max() < 1e-6
    # qdd at the samples (from the integrator, or after it) is forward_dynamics's, to the bit
    qdd = armkit.forward_dynamics(robot, tr.q, tr.qd, np.zeros(7))
    assert np.array_equal(tr.qdd, qdd)
    # and it is a fourth-order method: halving dt divides the error by about 16
    e1 = np.abs(tr.q[-1] - final[:7]).max()
    tr2 = armkit.simulate(robot, q0, qd0, duration=DURATION, method="rk4", dt=2e-3,
                          joint_limits="ignore")  # fmt: skip
    e2 = np.abs(tr2.q[-1] - final[:7]).max()
    assert 8 < e2 / e1 < 32


def test_samples_and_accelerations_follow_pinocchio(chain):
    robot, q0, qd0, _ = chain
    T = np.linspace(0, DURATION, 9)
    ref = pinocchio_reference(robot, q0, qd0, DURATION, t_eval=T)
    tr = armkit.simulate(robot, q0, qd0, duration=DURATION, t_eval=T[1:], rtol=1e-11,
                         atol=1e-11, method="DOP853", joint_limits="ignore")  # fmt: skip
    assert np.array_equal(tr.t, T[1:])
    assert np.abs(tr.q - ref[1:, :7]).max() < 1e-7
    pm = to_pinocchio(robot)
    for i in (0, 4, 7):
        a = pin.aba(pm.model, pm.data, tr.q[i], tr.qd[i], np.zeros(7))
        assert np.allclose(tr.qdd[i], a, rtol=1e-9, atol=1e-9)


# ------------------------------------------------------------------------- the textbook
def rod(theta0_from_bottom=2.0, L=0.8, m=1.3):
    """A uniform rod pivoting at one end in the x-y plane (gravity -y), q from the x axis."""
    row = dict(joint="revolute", a=L, alpha=0.0, d=0.0, theta=0.0, mass=m, com=[-L / 2, 0, 0],
               inertia=np.diag([0.0, m * L * L / 12, m * L * L / 12]))  # fmt: skip
    robot = armkit.Robot.from_dh([row], convention="standard", name="rod", gravity=[0, -9.81, 0])
    omega0 = np.sqrt(3 * 9.81 / (2 * L))  # m g (L/2) / (m L^2 / 3)
    period = 4 * ellipk(np.sin(theta0_from_bottom / 2) ** 2) / omega0  # scipy's K(m), m = k^2
    return robot, period


def test_rod_swing_has_the_elliptic_integral_period():
    theta0 = (
        2.0  # rad from hanging straight down: a large swing, far from the small-angle 2 pi / omega
    )
    robot, period = rod(theta0)
    q0 = np.array([-np.pi / 2 + theta0])
    tr = armkit.simulate(robot, q0, duration=period, t_eval=[period / 4, period / 2],
                         rtol=1e-12, atol=1e-12, method="DOP853")  # fmt: skip
    bottom, other_side, back = tr.q[:, 0]
    assert abs(bottom + np.pi / 2) < 1e-8  # at the bottom after a quarter period
    assert abs(other_side - (-np.pi / 2 - theta0)) < 1e-8  # at the other extreme after half
    assert abs(back - q0[0]) < 1e-8 and abs(tr.qd[-1, 0]) < 1e-7  # back, at rest
    # speed at the bottom from energy: 1/2 I w^2 = m g (L/2) (1 - cos theta0)
    w = np.sqrt(2 * 1.3 * 9.81 * 0.4 * (1 - np.cos(theta0)) / (1.3 * 0.8**2 / 3))
    assert abs(abs(tr.qd[0, 0]) - w) < 1e-7
    assert tr.energy_balance.passive and tr.energy_balance.relative < 1e-9


def spong_elbow(t, y, tau=(0.0, 0.0)):
    """Spong's closed-form equations of the planar elbow arm of unit rods (Sec. 6.4)."""
    q1, q2, d1, d2 = y
    m1 = m2 = l1 = 1.0
    lc1 = lc2 = 0.5
    I1 = I2 = 1.0 / 12
    g = 9.81
    d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * np.cos(q2)) + I1 + I2
    d12 = m2 * (lc2**2 + l1 * lc2 * np.cos(q2)) + I2
    d22 = m2 * lc2**2 + I2
    h = -m2 * l1 * lc2 * np.sin(q2)
    phi1 = (m1 * lc1 + m2 * l1) * g * np.cos(q1) + m2 * lc2 * g * np.cos(q1 + q2)
    phi2 = m2 * lc2 * g * np.cos(q1 + q2)
    rhs = np.array([tau[0] - (2 * h * d1 * d2 + h * d2 * d2) - phi1, tau[1] + h * d1 * d1 - phi2])
    qdd = np.linalg.solve([[d11, d12], [d12, d22]], rhs)
    return [d1, d2, qdd[0], qdd[1]]


def test_elbow_arm_free_swing_matches_spongs_equations():
    robot = armkit.load("planar-2r")
    q0, T = np.array([0.3, 0.9]), np.linspace(0, 2, 21)
    ref = solve_ivp(spong_elbow, (0, 2), [*q0, 0, 0], method="DOP853", rtol=1e-12,
                    atol=1e-12, t_eval=T).y.T  # fmt: skip
    tr = armkit.simulate(robot, q0, duration=2.0, dt=0.1, rtol=1e-11, atol=1e-11,
                         joint_limits="ignore")  # fmt: skip
    assert np.allclose(tr.t, T, rtol=0, atol=1e-15)
    assert np.abs(tr.q - ref[:, :2]).max() < 1e-7
    assert np.abs(tr.qd - ref[:, 2:]).max() < 1e-7
    assert np.ptp(tr.q[:, 0]) > 2  # a real swing


def test_passive_energy_drift_below_1e_8_at_tight_tolerances():
    robot = armkit.load("puma560")
    q0 = np.array([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0])
    tr = armkit.simulate(robot, q0, np.full(6, 0.5), duration=1.0, method="DOP853",
                         rtol=1e-12, atol=1e-12, friction=False, joint_limits="ignore")  # fmt: skip
    bal = tr.energy_balance
    assert bal.passive and bal.ok
    assert bal.relative <= 1e-8
    assert bal.scale > 10  # joules did move between K and P
    # recomputed from the samples: K + P stays at its start
    E = armkit.kinetic_energy(robot, tr.q, tr.qd) + armkit.potential_energy(robot, tr.q)
    assert np.abs(E - E[0]).max() <= 1e-8 * bal.scale
    assert np.allclose(E, tr.energy, rtol=0, atol=1e-12)


def test_each_samples_energy_is_k_plus_p_at_its_state(chain):
    """The compiled integrators take a sample's K and P from the walk of the step that
    leaves it (``K = 1/2 qd^T D qd`` from its D, ``P`` from its link inertias' first
    moments); the samples no step leaves (the last) get them from kinetic_energy and
    potential_energy. Either way they are K + P at the sample's state: one run, and a batch
    in lanes, on 7-joint chains with prismatic joints, base and tool."""
    from armkit._kernels.lanes import LANES

    robot, q0, qd0, _ = chain
    rng = np.random.default_rng(3)
    for B in (1, LANES + 3):
        Q0 = q0 + rng.uniform(-0.05, 0.05, (B, robot.n))
        QD0 = qd0 + rng.uniform(-0.5, 0.5, (B, robot.n))
        for method in ("rk4", "semi-implicit-euler"):
            tr = armkit.simulate(robot, Q0 if B > 1 else Q0[0], QD0 if B > 1 else QD0[0],
                                 duration=0.05, method=method, dt=1e-3, joint_limits="ignore",
                                 progress=False)  # fmt: skip
            E = armkit.kinetic_energy(robot, tr.q, tr.qd) + armkit.potential_energy(robot, tr.q)
            scale = max(1.0, np.abs(E).max())
            assert np.isfinite(tr.energy).all()
            assert np.abs(tr.energy - E).max() <= 1e-12 * scale, (B, method)


def test_a_loose_integration_is_flagged():
    robot = armkit.load("planar-2r")
    tr = armkit.simulate(robot, [0.3, 0.9], duration=2.0, method="semi-implicit-euler", dt=0.02,
                         joint_limits="ignore", energy_tol=1e-6)  # fmt: skip
    assert tr.completed and not tr.energy_balance.ok
    assert tr.energy_balance.relative > 1e-4
    assert "beyond tolerance" in repr(tr) and "BEYOND TOLERANCE" in tr.energy_balance.explain()


def test_work_done_by_tau_balances_the_energy():
    robot = armkit.load("puma560")
    q0 = np.array([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0])

    def tau(t, q, qd):
        return np.array([20 * np.sin(3 * t), 5.0, -8 * np.cos(2 * t), 1.0, 0.5 * t, -0.2])

    tr = armkit.simulate(robot, q0, duration=1.0, tau=tau, dt=1e-3, rtol=1e-11, atol=1e-11,
                         joint_limits="ignore")  # fmt: skip
    bal = tr.energy_balance
    assert not bal.passive and bal.ok and bal.relative < 1e-8
    assert abs(tr.work[-1]) > 1 and tr.dissipated[-1] > 1  # torques did work, friction took some
    power = np.einsum("kj,kj->k", tr.qd, tr.tau)
    W = np.concatenate([[0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(tr.t))])
    assert np.abs(W - tr.work).max() < 1e-5 * np.abs(tr.work).max()
    assert np.allclose(tr.tau[100], tau(tr.t[100], None, None), rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- controllers
def test_computed_torque_error_follows_its_closed_form():
    """With a perfect model (friction included) e'' + Kd e' + Kp e = 0 exactly: critically
    damped, e(t) = e0 (1 + w t) exp(-w t)."""
    robot = armkit.load("puma560")
    q0 = np.array([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0])
    q_d = q0 + np.array([0.3, -0.2, 0.25, 0.4, -0.3, 0.5])
    w = 6.0
    ctrl = armkit.ComputedTorque(kp=w * w, kd=2 * w, target=q_d)
    tr = armkit.simulate(robot, q0, duration=1.5, tau=ctrl, dt=0.05, rtol=1e-11, atol=1e-11)
    e = (q_d - q0) * ((1 + w * tr.t) * np.exp(-w * tr.t))[:, None]
    assert np.abs((q_d - tr.q) - e).max() < 1e-7
    assert tr.dissipated[-1] > 0  # the friction it compensated
    fast = armkit.simulate(robot, q0, duration=1.5, tau=ctrl, method="rk4", dt=1e-3)
    assert np.abs(fast.q[-1] - tr.q[-1]).max() < 1e-7


def test_pd_steady_state_error_is_gravity_over_kp_and_gravity_compensation_removes_it():
    robot = armkit.load("puma560")
    q0 = np.array([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0])
    q_d = q0 + 0.1
    kp, kd = np.array([400, 400, 400, 50, 50, 50.0]), np.array([60, 60, 60, 8, 8, 8.0])
    pd = armkit.simulate(robot, q0, duration=6, method="rk4", dt=1e-3, tau=armkit.PD(kp, kd, q_d),
                         friction=False)  # fmt: skip
    q_end = pd.q[-1]
    assert np.abs(pd.qd[-1]).max() < 1e-4  # settled
    assert np.allclose(kp * (q_d - q_end), armkit.gravity_torques(robot, q_end), atol=1e-3)
    assert np.abs(q_d - q_end).max() > 0.01  # a real offset
    for i in (0, 17, 6000):  # the torque applied at the samples is the law
        assert np.allclose(pd.tau[i], kp * (q_d - pd.q[i]) - kd * pd.qd[i], rtol=0, atol=1e-9)
    pdg = armkit.simulate(robot, q0, duration=6, method="rk4", dt=1e-3,
                          tau=armkit.PDGravity(kp, kd, q_d), friction=False)  # fmt: skip
    assert np.abs(q_d - pdg.q[-1]).max() < 1e-5


def test_controller_torques_are_the_formulas():
    robot = armkit.load("puma560")
    q, qd = np.array([0.1, 0.7, -2.9, 0.3, 0.6, -0.2]), np.array([0.5, -0.3, 0.2, 1.0, -1.0, 0.4])
    q_d = q + 0.2
    kp, kd = np.arange(1, 7) * 10.0, np.arange(1, 7) * 2.0
    v = kp * (q_d - q) + kd * (0 - qd)
    assert np.allclose(armkit.PD(kp, kd, q_d).torque(robot, 0.3, q, qd), v, atol=1e-12)
    g = armkit.gravity_torques(robot, q)
    assert np.allclose(armkit.PDGravity(kp, kd, q_d).torque(robot, 0.3, q, qd), v + g, atol=1e-11)
    ct = armkit.ComputedTorque(kp, kd, q_d, robot=armkit.load("puma560"))
    want = armkit.inverse_dynamics(robot, q, qd, v, friction=False) + armkit.inverse_dynamics(
        robot, q, qd, np.zeros(6)
    ) - armkit.inverse_dynamics(robot, q, qd, np.zeros(6), friction=False)  # fmt: skip
    # the model's friction with the Coulomb sign smoothed (|qd| >= 0.2 here: tanh(20) = 1)
    assert np.allclose(ct.torque(robot, 0.3, q, qd), want, atol=1e-9)
    sat = armkit.PD(kp * 100, kd, q_d, tau_max=5.0).torque(robot, 0.3, q, qd)
    assert np.allclose(sat, np.clip(100 * kp * (q_d - q) - kd * qd, -5, 5))


def test_tracking_a_sampled_trajectory_and_the_same_as_a_callable():
    robot = armkit.load("planar-2r")
    ts = np.linspace(0, 2, 41)
    qs = np.column_stack([0.5 * np.sin(2 * ts), 0.3 * np.cos(ts)])
    ctrl = armkit.ComputedTorque(kp=100, kd=20, target=(ts, qs))
    tr = armkit.simulate(robot, qs[0], [1.0, 0.0], duration=2, method="rk4", dt=1e-3, tau=ctrl,
                         joint_limits="ignore")  # fmt: skip
    from scipy.interpolate import CubicSpline

    spline = CubicSpline(ts, qs, axis=0)
    assert np.abs(tr.q[-200:] - spline(tr.t[-200:])).max() < 1e-6  # converged onto it

    def target(t):
        return spline(t), spline(t, 1), spline(t, 2)

    py = armkit.simulate(robot, qs[0], [1.0, 0.0], duration=0.2, method="rk4", dt=1e-3,
                         tau=armkit.ComputedTorque(kp=100, kd=20, target=target),
                         joint_limits="ignore")  # fmt: skip
    assert np.abs(py.q - tr.q[:201]).max() < 1e-12


def test_sampled_and_constant_torques():
    robot = armkit.load("planar-2r")
    ts = np.array([0.0, 0.5, 1.0])
    taus = np.array([[0.0, 0.0], [20.0, -4.0], [5.0, 2.0]])
    compiled = armkit.simulate(robot, [0.1, 0.2], duration=1.2, method="rk4", tau=(ts, taus),
                               joint_limits="ignore")  # fmt: skip

    def by_hand(t, q, qd):
        return np.array([np.interp(t, ts, taus[:, j]) for j in range(2)])

    python = armkit.simulate(robot, [0.1, 0.2], duration=1.2, method="rk4", tau=by_hand,
                             joint_limits="ignore")  # fmt: skip
    assert np.abs(compiled.q - python.q).max() < 1e-12
    assert np.allclose(compiled.tau[-1], taus[-1]) and np.allclose(compiled.tau[500], taus[1])
    const = armkit.simulate(robot, [0.1, 0.2], duration=0.3, method="rk4", tau=[1.0, 2.0],
                            joint_limits="ignore")  # fmt: skip
    assert np.allclose(const.tau, [1.0, 2.0])


# ------------------------------------------------------------------------------ batches
def test_a_batch_equals_a_loop_of_single_runs():
    robot = armkit.load("puma560")
    rng = np.random.default_rng(1)
    Q0 = np.array([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0]) + rng.uniform(-0.2, 0.2, (5, 6))
    QD0 = rng.uniform(-0.5, 0.5, (5, 6))
    ctrl = armkit.PDGravity(kp=200, kd=20, target=Q0[0])
    for method, opts in (("rk4", {"dt": 2e-3}), ("RK45", {"dt": 0.05})):
        batch = armkit.simulate(robot, Q0, QD0, duration=0.5, method=method, tau=ctrl, **opts)
        assert batch.q.shape == (5, len(batch.t), 6) and batch.energy.shape == (5, len(batch.t))
        for b in range(5):
            one = armkit.simulate(
                robot, Q0[b], QD0[b], duration=0.5, method=method, tau=ctrl, **opts
            )
            assert np.array_equal(batch.q[b], one.q) and np.array_equal(batch.tau[b], one.tau)
            assert np.array_equal(batch[b].qd, one.qd)

    # a Python torque in a batch: members one at a time, the same numbers
    def tau(t, q, qd):
        return -3.0 * qd + np.sin(t)

    py = armkit.simulate(robot, Q0, QD0, duration=0.2, method="rk4", dt=2e-3, tau=tau)
    for b in (0, 4):
        one = armkit.simulate(robot, Q0[b], QD0[b], duration=0.2, method="rk4", dt=2e-3, tau=tau)
        assert np.array_equal(py.q[b], one.q) and np.array_equal(py.tau[b], one.tau)


def test_a_batch_in_lanes_equals_single_runs_bit_for_bit():
    """A batch of more than LANES runs steps blocks of them together in lanes
    (integrate.run_blocks) while nothing happens, and hands a block to the one-run kernel
    at its first event: every member still gets the single run's numbers to the bit, with
    friction (tanh in lanes), a PD torque, a controller that is not run in lanes
    (PDGravity), a member that stops at a joint limit and one that blows up."""
    from armkit._kernels.lanes import LANES

    robot = armkit.load("puma560")
    rng = np.random.default_rng(7)
    B = 2 * LANES + 3
    Q0 = np.array([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0]) + rng.uniform(-0.2, 0.2, (B, 6))
    QD0 = rng.uniform(-0.5, 0.5, (B, 6))
    QD0[3, 1] = 40.0  # joint 2 of member 3 runs into its limit
    QD0[LANES + 1, 0] = 300.0  # member LANES + 1 past the speed bound at once
    cases = [
        dict(method="rk4", dt=2e-3),
        dict(method="semi-implicit-euler", dt=1e-3, tau=armkit.PD(kp=50, kd=5, target=Q0[0])),
        dict(method="rk4", dt=2e-3, tau=armkit.PDGravity(kp=200, kd=20, target=Q0[0])),
        dict(method="rk4", dt=2e-3, friction=False, joint_limits="ignore"),
    ]
    for opts in cases:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", armkit.SimulationWarning)
            batch = armkit.simulate(robot, Q0, QD0, duration=0.3, max_speed=100.0, **opts)
            for b in range(B):
                one = armkit.simulate(robot, Q0[b], QD0[b], duration=0.3, max_speed=100.0, **opts)
                on_grid = len(one.t) if one.t[-1] in batch.t else len(one.t) - 1
                for name in ("q", "qd", "qdd", "tau", "energy"):
                    np.testing.assert_array_equal(
                        getattr(batch, name)[b][:on_grid], getattr(one, name)[:on_grid],
                        err_msg=f"{opts} member {b}: {name}",
                    )  # fmt: skip
                assert batch.status[b] == one.status[0], (opts, b)
    with pytest.warns(armkit.SimulationWarning, match="2 of 19 runs stopped early"):
        stopped = armkit.simulate(robot, Q0, QD0, duration=0.3, max_speed=100.0, dt=2e-3,
                                  method="rk4")  # fmt: skip
    assert stopped.status[3] != "completed" and stopped.status[0] == "completed"


# --------------------------------------------------------------------------- joint limits
def test_stop_at_a_joint_limit():
    lim_robot = armkit.Robot.from_dh(
        [dict(joint="revolute", a=0.8, alpha=0.0, d=0.0, theta=0.0, mass=1.3,
              com=[-0.4, 0, 0], inertia=np.diag([0.0, 0.0693, 0.0693]), qlim=(-2.5, 0.5))],
        convention="standard", name="rod", gravity=[0, -9.81, 0],
    )  # fmt: skip
    for method in ("rk4", "RK45"):
        tr = armkit.simulate(lim_robot, [0.4], duration=2.0, method=method, dt=1e-3)
        assert tr.status == ("joint limit",) and not tr.completed
        assert tr.q[-1, 0] == -2.5 and tr.t[-1] < 2.0
        assert [(e.joint, e.what, e.side) for e in tr.events] == [(1, "stopped", "lower")]
        assert np.isfinite(tr.q).all() and tr.q.min() >= -2.5
        if method == "rk4":
            t_rk4 = tr.t[-1]
    assert abs(tr.t[-1] - t_rk4) < 1e-7


def test_clamp_holds_then_lets_go_and_counts_the_impact():
    """A pendulum swings up into its stop: it is held (an inelastic impact takes its kinetic
    energy) and, as gravity pulls it back, let go to swing the other way."""
    robot = armkit.Robot.from_dh(
        [dict(joint="revolute", a=0.8, alpha=0.0, d=0.0, theta=0.0, mass=1.3,
              com=[-0.4, 0, 0], inertia=np.diag([0.0, 0.0693, 0.0693]), qlim=(-3.0, -0.8))],
        convention="standard", name="rod", gravity=[0, -9.81, 0],
    )  # fmt: skip
    for method in ("rk4", "RK45"):
        tr = armkit.simulate(robot, [-np.pi / 2 - 1.2], duration=1.5, method=method, dt=1e-3,
                             joint_limits="clamp")  # fmt: skip
        assert tr.completed
        kinds = [(e.what, e.side) for e in tr.events]
        assert kinds[:2] == [("held", "upper"), ("released", "upper")]
        hit = tr.events[0]
        K_hit = 0.5 * (1.3 * 0.8**2 / 3) * np.interp(hit.t - 1e-3, tr.t, tr.qd[:, 0]) ** 2
        assert hit.energy == pytest.approx(K_hit, rel=0.05)
        assert tr.q.max() <= -0.8 + 1e-12
        assert tr.energy_balance.ok and tr.dissipated[-1] == pytest.approx(hit.energy, rel=1e-9)
        after = tr.t > tr.events[1].t + 0.05
        assert tr.q[after, 0].max() < -0.81  # swinging away from the stop again


# --------------------------------------------------------------------------- when it fails
def test_a_blow_up_stops_with_the_samples_so_far():
    robot = armkit.load("planar-2r")
    ctrl = armkit.PD(kp=3e3, kd=0, target=[0.5, 0.5])  # too stiff for rk4 at 20 ms
    with pytest.warns(armkit.SimulationWarning, match="blew up"):
        tr = armkit.simulate(robot, [0.0, 0.0], duration=1.0, method="rk4", dt=2e-2, tau=ctrl,
                             joint_limits="ignore")  # fmt: skip
    assert tr.status == ("blew up",) and "blew up between t = " in tr.message
    assert np.isfinite(tr.q).all() and np.isfinite(tr.qd).all() and tr.t[-1] < 1.0
    assert len(tr.t) == 3 and tr.t[-1] == pytest.approx(0.04)
    with pytest.warns(armkit.SimulationWarning, match="blew up"):  # the same in Python steps
        py = armkit.simulate(robot, [0.0, 0.0], duration=1.0, method="rk4", dt=2e-2,
                             tau=lambda t, q, qd: 3e3 * (0.5 - q),
                             joint_limits="ignore")  # fmt: skip
    assert np.array_equal(py.q, tr.q) and py.status == tr.status


def test_a_singular_mass_matrix_stops_the_run():
    robot = armkit.Robot.from_dh(
        [dict(joint="revolute", a=1.0, alpha=0.0, d=0.0, theta=0.0, mass=1.0, com=[-0.5, 0, 0],
              inertia=np.diag([0, 0.08, 0.08])),
         dict(joint="revolute", a=1.0, alpha=0.0, d=0.0, theta=0.0, mass=0.0, com=[0, 0, 0],
              inertia=np.zeros((3, 3)))],
        convention="standard", name="massless-tip",
    )  # fmt: skip
    for method in ("rk4", "RK45"):
        with pytest.warns(armkit.SimulationWarning, match="not positive definite"):
            tr = armkit.simulate(robot, [0.1, 0.2], duration=0.1, method=method)
        assert tr.status == ("singular",) and len(tr.t) == 1


def test_a_stiff_run_runs_out_of_its_step_budget_and_says_what_to_do():
    robot = armkit.load("planar-2r")
    ctrl = armkit.PD(kp=1e8, kd=1e4, target=[0.5, 0.5])
    with pytest.warns(armkit.SimulationWarning, match="step budget"):
        tr = armkit.simulate(robot, [0.0, 0.0], duration=1.0, tau=ctrl, max_steps=300,
                             joint_limits="ignore")  # fmt: skip
    assert tr.status == ("step budget",) and "Radau" in tr.message and tr.steps == 300
    stiff = armkit.simulate(robot, [0.0, 0.0], duration=1.0, tau=ctrl, method="Radau",
                            rtol=1e-6, atol=1e-8, joint_limits="ignore")  # fmt: skip
    assert stiff.completed and np.abs(stiff.q[-1] - 0.5).max() < 1e-6
    with pytest.warns(armkit.SimulationWarning, match="time budget"):
        slow = armkit.simulate(robot, [0.0, 0.0], duration=1.0, tau=ctrl, max_time=0.05,
                               joint_limits="ignore")  # fmt: skip
    assert slow.status == ("time budget",) and slow.t[-1] < 1.0


def test_coulomb_friction_does_not_make_a_run_crawl():
    """The PUMA's Coulomb friction stops joints; smoothed over coulomb_speed, RK45 takes a
    few hundred steps a second, not the millions a bare sign chatters into."""
    robot = armkit.load("puma560")
    q0 = np.array([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0])
    tr = armkit.simulate(robot, q0, duration=1.0, joint_limits="ignore")
    assert tr.completed and tr.steps < 5000 and tr.energy_balance.ok
    assert tr.dissipated[-1] > 1.0
    assert np.abs(tr.qd[-1, [0, 3, 5]]).max() < 0.05  # the unloaded joints held by friction


def test_compiled_rk45_takes_scipys_steps():
    """ "RK45" with a compiled torque runs scipy's algorithm in the kernel: the same steps
    and, at the samples, the same numbers as scipy's own RK45 (driven through a Python
    torque), and as solve_ivp."""
    robot = armkit.load("puma560")
    q0 = np.array([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0])
    opts = dict(duration=1.0, dt=0.01, friction=False, joint_limits="ignore")
    compiled = armkit.simulate(robot, q0, **opts)
    scipy_run = armkit.simulate(robot, q0, tau=lambda t, q, qd: np.zeros(6), **opts)
    assert compiled.steps == scipy_run.steps > 20
    assert np.abs(compiled.q - scipy_run.q).max() < 1e-12
    assert np.abs(compiled.qd - scipy_run.qd).max() < 1e-12
    n = 6

    def f(t, y):
        dy = np.zeros(2 * n + 2)
        dy[:n] = y[n : 2 * n]
        dy[n : 2 * n] = armkit.forward_dynamics(
            robot, y[:n], y[n : 2 * n], np.zeros(n), friction=False
        )
        return dy

    sol = solve_ivp(f, (0, 1.0), np.concatenate([q0, np.zeros(n + 2)]), rtol=1e-9, atol=1e-9,
                    t_eval=compiled.t)  # fmt: skip
    assert np.abs(sol.y[:n].T - compiled.q).max() < 1e-10


def test_the_energy_balance_pass_equals_numpy_and_keeps_a_nan():
    """integrate.energy_balance (one pass over a result's samples) gives numpy's residual,
    maxima and energies to the bit, per run or per sample, and a NaN makes the drift NaN."""
    from armkit._kernels import integrate

    rng = np.random.default_rng(3)
    B, k = 3, 7
    K, W, Wf = rng.uniform(0, 2, (3, B * k))
    P = rng.normal(size=B * k)
    E0 = rng.normal(size=B)
    E, resid = np.empty(B * k), np.empty(B * k)
    drift, scale, peak = integrate.energy_balance(K, P, W, Wf, E0, k, E, resid)
    gained = (K + P) - np.repeat(E0, k)
    np.testing.assert_array_equal(E, K + P)
    np.testing.assert_array_equal(resid, gained - (W - Wf))
    assert drift == np.abs(resid).max() and peak == np.abs(P).max()
    assert scale == max(np.abs(gained).max(), np.abs(W).max(), np.abs(Wf).max(), K.max())
    per_sample = integrate.energy_balance(K, P, W, Wf, np.repeat(E0, k), -1, E, resid)
    assert per_sample == (drift, scale, peak)
    P[4] = np.nan
    assert np.isnan(integrate.energy_balance(K, P, W, Wf, E0, k, E, resid)[0])


def test_compiled_rk45_on_its_own_steps_takes_scipys_steps_past_its_first_output():
    """Without sample times the compiled RK45 returns its own steps, and makes room for more
    than its first 256 as it goes, without losing or redoing a step: the same steps as
    scipy's RK45 (driven through a Python torque), 362 of them for 1 s of the PUMA with its
    friction."""
    robot = armkit.load("puma560")
    q0 = np.array([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0])
    compiled = armkit.simulate(robot, q0, duration=1.0, joint_limits="ignore")
    scipy_run = armkit.simulate(robot, q0, duration=1.0, joint_limits="ignore",
                                tau=lambda t, q, qd: np.zeros(6))  # fmt: skip
    assert compiled.steps == scipy_run.steps > 256 and len(compiled.t) == compiled.steps + 1
    assert np.abs(compiled.t - scipy_run.t).max() < 1e-9
    assert np.abs(compiled.q - scipy_run.q).max() < 1e-9
