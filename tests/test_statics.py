"""Statics (notes §4): wrenches, tau = J^T F, gravity and payload torques."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pinocchio as pin
import pytest

import armkit
from armkit import InputError, ModelError, Wrench
from conftest import make_robot
from pin_dh import build


def test_gravity_torques_match_pinocchio(robot):
    model, data, _, _ = build(robot)
    for q in robot.random_q(20, seed=4):
        np.testing.assert_allclose(
            armkit.gravity_torques(robot, q),
            pin.computeGeneralizedGravity(model, data, q),
            rtol=1e-10,
            atol=1e-10,
        )


@pytest.mark.parametrize("shape", [(), (1,), (5,), (3, 1, 2)])
def test_gravity_batched_equals_looped(shape):
    robot = make_robot("random-modified")
    Q = robot.random_q(shape, seed=2)
    G = armkit.gravity_torques(robot, Q)
    assert G.shape == (*shape, robot.n)
    for idx in np.ndindex(*shape):
        np.testing.assert_array_equal(G[idx], armkit.gravity_torques(robot, Q[idx]))


def test_gravity_is_the_gradient_of_potential_energy(robot):
    """g(q) = dP/dq with P = -sum m_i g . c_i (notes §5)."""
    q = robot.random_q(seed=9)

    def potential(qq):
        frames = armkit.fk_all(robot, qq)[1:]
        c = np.einsum("kij,kj->ki", frames[:, :3, :3], robot.coms) + frames[:, :3, 3]
        return -np.sum(robot.masses * (c @ robot.gravity))

    dP = armkit.jacobian_of(potential, q)[0]
    np.testing.assert_allclose(armkit.gravity_torques(robot, q), dP, atol=1e-7)


def test_joint_torques_are_J_transpose_F(robot):
    q = robot.random_q(seed=1)
    F = np.array([1.0, -2.0, 3.0, 0.1, 0.2, -0.3])
    np.testing.assert_allclose(
        armkit.joint_torques(robot, q, F), armkit.jacobian(robot, q).T @ F, atol=1e-12
    )
    np.testing.assert_allclose(
        armkit.joint_torques(robot, q, F, applied=True), -armkit.jacobian(robot, q).T @ F, atol=0
    )


def test_mass_held_at_the_tip_of_a_planar_arm_by_hand():
    """tau_i = m g times the horizontal lever arm from joint i to the tip."""
    robot = armkit.load("planar-2r")  # gravity along -y, unit links
    q = np.array([0.3, 0.5])
    m, g = 2.0, 9.81
    x1 = np.cos(q[0]) + np.cos(q[0] + q[1])  # tip, horizontally from joint 1
    x2 = np.cos(q[0] + q[1])  # from joint 2
    np.testing.assert_allclose(
        armkit.payload_torques(robot, q, m), [m * g * x1, m * g * x2], atol=1e-12
    )


def test_non_physical_requests_are_rejected():
    with pytest.raises(InputError, match="mass must be a finite number >= 0"):
        armkit.payload_torques(armkit.load("planar-2r"), [0, 0], -1.0)
    with pytest.raises(InputError, match=r"F must be a Wrench or a 6-vector"):
        armkit.joint_torques(armkit.load("planar-2r"), [0, 0], [1, 2, 3])


def test_wrench_moves_along_its_line_of_action():
    f = np.array([0.0, 0.0, -10.0])
    a = Wrench(f, point=[1.0, 0.0, 0.0])
    b = Wrench(f, point=[1.0, 0.0, 5.0])  # same line of action (along z)
    assert a.equivalent(b)
    c = Wrench(f, point=[2.0, 0.0, 0.0])
    assert not a.equivalent(c)
    moved = a.at([0.0, 0.0, 0.0])
    np.testing.assert_allclose(moved.moment, np.cross([1.0, 0, 0], f))


def test_joint_by_joint_derivation_equals_J_transpose_F(robot):
    """Notes §4.2: prismatic tau_i = z_{i-1}^T f; revolute
    tau_i = z_{i-1}^T n + (z_{i-1} x (o_n - o_{i-1}))^T f."""
    q = robot.random_q(seed=10)
    f, n = np.array([3.0, -1.0, 2.0]), np.array([0.5, 0.2, -0.4])
    frames = armkit.fk_all(robot, q)
    pre, _ = robot.joint_placements
    o_n = armkit.fk(robot, q)[:3, 3]
    tau = np.empty(robot.n)
    for i, link in enumerate(robot.links):
        T_axis = frames[i] @ pre[i]  # joint i's frame before it moves
        z_prev, o_prev = T_axis[:3, 2], T_axis[:3, 3]
        if link.joint == "prismatic":
            tau[i] = z_prev @ f
        else:
            tau[i] = z_prev @ n + np.cross(z_prev, o_n - o_prev) @ f
    np.testing.assert_allclose(armkit.joint_torques(robot, q, np.r_[f, n]), tau, atol=1e-12)


def test_virtual_work(robot):
    """F . dX = tau . dq for a small joint displacement dq (notes §4.3)."""
    q = robot.random_q(seed=11)
    F = np.array([2.0, 1.0, -3.0, 0.3, -0.2, 0.1])
    tau = armkit.joint_torques(robot, q, F)
    dq = 1e-6 * np.random.default_rng(0).normal(size=robot.n)
    T0, T1 = armkit.fk(robot, q), armkit.fk(robot, q + dq)
    dp = T1[:3, 3] - T0[:3, 3]
    dR = T1[:3, :3] @ T0[:3, :3].T  # small rotation: I + [dphi]x
    dphi = 0.5 * np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]])
    work_ee, work_joints = F @ np.r_[dp, dphi], tau @ dq
    assert abs(work_ee - work_joints) < 1e-9 * max(1.0, abs(work_joints))
    assert abs(work_joints) > 1e-7  # the check is not vacuous


def test_sliding_a_force_along_its_line_of_action_changes_no_torque(robot):
    q = robot.random_q(seed=12)
    T = armkit.fk(robot, q)
    f = np.array([1.0, -2.0, 0.5])
    p = T[:3, 3] + np.array([0.1, 0.0, 0.2])
    taus = [
        armkit.joint_torques(robot, q, Wrench(f, point=p + t * f)) for t in (-2.0, 0.0, 0.7, 3.0)
    ]
    for tau in taus[1:]:
        np.testing.assert_allclose(tau, taus[0], atol=1e-12)
    # ...but moving it off the line does change them
    off = armkit.joint_torques(robot, q, Wrench(f, point=p + [0.3, 0.0, 0.0]))
    assert np.abs(off - taus[0]).max() > 1e-3


def test_wrench_at_a_point_is_the_moved_six_vector():
    robot = armkit.load("puma560")
    q = robot.random_q(seed=13)
    p_ee = armkit.fk(robot, q)[:3, 3]
    w = Wrench([1.0, 2.0, 3.0], [0.1, 0.0, 0.0], point=p_ee + [0.0, 0.2, 0.0])
    np.testing.assert_allclose(
        armkit.joint_torques(robot, q, w),
        armkit.joint_torques(robot, q, w.at(p_ee).vector),
        atol=1e-12,
    )
    # a wrench without a point acts at the Jacobian's point
    np.testing.assert_allclose(
        armkit.joint_torques(robot, q, Wrench([1.0, 2.0, 3.0], [0.1, 0.0, 0.0])),
        armkit.joint_torques(robot, q, [1.0, 2.0, 3.0, 0.1, 0.0, 0.0]),
        atol=0,
    )


def test_wrench_algebra():
    a = Wrench([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], point=[0.0, 0.0, 0.0])
    b = Wrench([0.0, 2.0, 0.0], point=[0.0, 0.0, 0.0])
    s = a + b
    np.testing.assert_array_equal(s.vector, [1, 2, 0, 0, 0, 1])
    with pytest.raises(InputError, match="same point"):
        a + Wrench([0.0, 1.0, 0.0], point=[1.0, 0.0, 0.0])
    # moving to p0: n = (p1 - p0) x f (the notes' formula)
    f, p1, p0 = np.array([0.0, 0.0, -5.0]), np.array([1.0, 2.0, 0.0]), np.array([0.5, 0.0, 0.0])
    np.testing.assert_allclose(Wrench(f, point=p1).at(p0).moment, np.cross(p1 - p0, f))
    # re-expressing in rotated axes keeps the physical wrench
    R = armkit.transforms.rotz(0.7) @ armkit.transforms.rotx(-0.3)
    e = s.expressed_in(R, "tool")
    np.testing.assert_allclose(e.force, R.T @ s.force)
    assert e.frame == "tool" and e.equivalent(s)
    np.testing.assert_allclose(e.in_world().vector, s.vector, atol=1e-15)
    # moments are free vectors: the same moment about any point
    m = Wrench(np.zeros(3), [0.0, 0.0, 2.0], point=[0.0, 0.0, 0.0])
    np.testing.assert_allclose(m.at([3.0, -1.0, 2.0]).moment, [0, 0, 2])
    np.testing.assert_array_equal(Wrench.from_vector([1, 2, 3, 4, 5, 6]).vector, [1, 2, 3, 4, 5, 6])
    assert "N m" in repr(s)
    with pytest.raises(InputError, match=r"force must have shape \(3,\)"):
        Wrench([1.0, 2.0])
    with pytest.raises(InputError, match="force must be finite"):
        Wrench([1.0, np.nan, 0.0])


@pytest.mark.parametrize("shape", [(), (1,), (5,), (3, 1, 2)])
def test_joint_torques_batched_equals_looped(shape):
    robot = make_robot("random-standard")
    Q = robot.random_q(shape, seed=3)
    F = np.random.default_rng(1).normal(size=(*shape, 6))
    tau = armkit.joint_torques(robot, Q, F, link=4, point=[0.1, 0.0, 0.2])
    assert tau.shape == (*shape, robot.n)
    for idx in np.ndindex(*shape):
        np.testing.assert_allclose(
            tau[idx],
            armkit.joint_torques(robot, Q[idx], F[idx], link=4, point=[0.1, 0.0, 0.2]),
            atol=1e-14,
        )
    # one wrench for a batch of configurations broadcasts
    assert armkit.joint_torques(robot, Q, F[(0,) * len(shape)] if shape else F).shape == (
        *shape,
        robot.n,
    )


def test_payload_capacity_matches_a_brute_force_search():
    robot = armkit.load("ur5")
    for seed in range(3):
        q = robot.random_q(seed=seed)
        cap = armkit.payload_capacity(robot, q)
        lim = np.array([lk.tau_max for lk in robot.links])
        g, per_kg = armkit.gravity_torques(robot, q), armkit.payload_torques(robot, q, 1.0)
        grid = np.linspace(0, 200, 200_001)  # 1 g steps
        ok = np.all(np.abs(g + grid[:, None] * per_kg) <= lim, axis=1)
        best = grid[np.argmin(ok)] - 1e-3 if not ok.all() else np.inf  # last feasible
        assert abs(cap.value - best) <= 1e-3, (cap.value, best)
        assert cap.feasible and 1 <= cap.limiting_joint <= 6
        j = cap.limiting_joint - 1
        assert np.isclose(abs(cap.tau[j]), lim[j])
        assert np.all(np.abs(cap.tau) <= lim * (1 + 1e-12))


def test_force_capacity_and_ellipsoid_on_a_planar_arm():
    robot = armkit.load("planar-2r")
    q = np.array([0.0, np.pi / 2])  # tip at (1, 1)
    # pushing along -y at the tip: joint 1 lever arm 1, joint 2 lever arm 0
    cap = armkit.force_capacity(robot, q, [0, -1, 0], tau_max=[10.0, 5.0])
    assert np.isclose(cap.value, 10.0) and cap.limiting_joint == 1
    # a stretched arm takes any force along itself: no joint feels it
    stretched = armkit.force_capacity(robot, [0.0, 0.0], [1, 0, 0], tau_max=[10.0, 5.0])
    assert stretched.value == np.inf and stretched.limiting_joint is None
    e = armkit.force_ellipsoid(robot, [0.0, 0.0])
    assert e.rank == 1 and np.isinf(e.radii[:2]).all()
    J = armkit.jacobian(robot, q)[:3]
    e = armkit.force_ellipsoid(robot, q)
    finite = np.isfinite(e.radii)
    # on each finite axis, |J^T F| = 1 for F = radius * axis
    for r, ax in zip(e.radii[finite], e.axes[:, finite].T, strict=True):
        assert np.isclose(np.linalg.norm(J.T @ (r * ax)), 1.0)


def test_capacity_needs_limits_and_reports_infeasible():
    robot = armkit.load("planar-2r")
    with pytest.raises(ModelError, match="no torque limit"):
        armkit.payload_capacity(robot, [0.0, 0.0])
    weak = armkit.payload_capacity(robot, [0.0, 0.0], tau_max=[1.0, 1.0])
    assert not weak.feasible and weak.value == 0.0 and "infeasible" in str(weak)
    with pytest.raises(InputError, match="one configuration"):
        armkit.payload_capacity(robot, np.zeros((2, 2)), tau_max=[100, 100])


def test_bad_statics_input():
    robot = armkit.load("puma560")
    q = np.zeros(6)
    with pytest.raises(InputError, match="link must be between 1 and 6"):
        armkit.joint_torques(robot, q, np.zeros(6), link=8)
    with pytest.raises(InputError, match="F must be finite"):
        armkit.joint_torques(robot, q, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(InputError, match="do not broadcast"):
        armkit.joint_torques(robot, np.zeros((4, 6)), np.zeros((3, 6)))
    with pytest.raises(InputError, match=r"q must have shape \(6,\)"):
        armkit.gravity_torques(robot, np.zeros(5))
    with pytest.raises(InputError, match="q must be finite"):
        armkit.gravity_torques(robot, [0, 0, np.inf, 0, 0, 0])
    with pytest.raises(InputError, match="direction must be a nonzero"):
        armkit.force_capacity(robot, q, [0, 0, 0], tau_max=np.ones(6))


def test_inverse_statics_recovers_the_wrench(robot):
    q = robot.random_q(seed=14)
    F = np.array([1.0, 2.0, -3.0, 0.1, 0.2, 0.3])
    sol = armkit.wrench_from_torques(robot, q, armkit.joint_torques(robot, q, F))
    assert bool(sol.exact)
    np.testing.assert_allclose(
        armkit.joint_torques(robot, q, sol.F), armkit.joint_torques(robot, q, F), atol=1e-9
    )
    if robot.n == 6:  # square J^T: the one wrench
        assert sol.method == "inverse"
        np.testing.assert_allclose(sol.F, F, atol=1e-8)


def test_inverse_statics_says_when_no_wrench_makes_the_torques():
    """A redundant arm (7 joints): torques with a null-space part produce no wrench."""
    robot = armkit.load("panda")
    q = robot.random_q(seed=15)
    J = armkit.jacobian(robot, q)
    null = armkit.null_space(J)[:, 0]  # a joint motion that moves nothing
    tau = armkit.joint_torques(robot, q, [0, 0, -5, 0, 0, 0]) + 2.0 * null
    sol = armkit.wrench_from_torques(robot, q, tau)
    assert sol.method == "left_pinv" and not bool(sol.exact)
    np.testing.assert_allclose(sol.residual, 2.0, rtol=1e-9)  # exactly the null-space part
    np.testing.assert_allclose(sol.F, [0, 0, -5, 0, 0, 0], atol=1e-9)  # least squares
    assert "no end-effector wrench produces these torques exactly" in sol.explain()


def test_inverse_statics_with_fewer_joints_gives_the_smallest_wrench():
    robot = armkit.load("planar-2r")
    q = np.array([0.3, 0.5])
    sol = armkit.wrench_from_torques(robot, q, [1.0, 0.5])
    assert sol.method == "right_pinv" and bool(sol.exact)
    # the structure carries f_z, n_x, n_y: they stay zero in the smallest wrench
    np.testing.assert_allclose(sol.F[[2, 3, 4]], 0, atol=1e-12)
    forces_only = armkit.wrench_from_torques(robot, q, [1.0, 0.5], rows="x,y")
    assert forces_only.method == "inverse" and forces_only.rows == (0, 1)
    np.testing.assert_allclose(
        armkit.joint_torques(robot, q, forces_only.F), [1.0, 0.5], atol=1e-12
    )
    # any other wrench with the same torques is larger
    rng = np.random.default_rng(0)
    J = armkit.jacobian(robot, q)
    N = armkit.null_space(J.T)
    for _ in range(50):
        other = sol.F + N @ rng.normal(size=N.shape[1])
        np.testing.assert_allclose(J.T @ other, [1.0, 0.5], atol=1e-12)
        assert np.linalg.norm(other) >= np.linalg.norm(sol.F) - 1e-12


@pytest.mark.parametrize("shape", [(), (1,), (5,), (3, 1, 2)])
def test_inverse_statics_batched_equals_looped(shape):
    robot = armkit.load("puma560")
    Q = robot.random_q(shape, seed=16)
    tau = np.random.default_rng(2).normal(size=(*shape, 6))
    sol = armkit.wrench_from_torques(robot, Q, tau)
    assert sol.F.shape == (*shape, 6)
    for idx in np.ndindex(*shape):
        one = armkit.wrench_from_torques(robot, Q[idx], tau[idx])
        np.testing.assert_allclose(sol.F[idx], one.F, atol=1e-10)
        assert np.asarray(sol.exact)[idx] == one.exact


def test_inverse_statics_bad_input():
    robot = armkit.load("puma560")
    with pytest.raises(InputError, match=r"tau must have shape \(6,\)"):
        armkit.wrench_from_torques(robot, np.zeros(6), np.zeros(5))
    with pytest.raises(InputError, match="tau must be finite"):
        armkit.wrench_from_torques(robot, np.zeros(6), [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(InputError, match="rows"):
        armkit.wrench_from_torques(robot, np.zeros(6), np.zeros(6), rows="x,q")


def test_gravity_large_batches_take_the_parallel_path_and_still_equal_the_loop():
    robot = make_robot("random-standard")
    Q = robot.random_q(130, seed=5)  # above the kernels' one-thread threshold
    G = armkit.gravity_torques(robot, Q)
    for i in range(0, 130, 13):
        np.testing.assert_array_equal(G[i], armkit.gravity_torques(robot, Q[i]))


# ------------------------------------------- issue 21: a textbook statics problem as typed
def vertical_arm(**kw):
    """Three massless links of 1, 1 and 0.5 m in the x-y plane (DH), as a student types a
    vertical-plane problem: no masses, the default gravity."""
    return armkit.Robot.from_dh(
        [dict(a=1.0), dict(a=1.0), dict(a=0.5)], convention="standard", name="vertical", **kw
    )


Q3 = np.array([0.3, 0.4, 0.2])


def held_by_hand(q, m, g=9.81):
    """tau_i = m g times the horizontal distance from joint i to the hand (gravity -y)."""
    angles = np.cumsum(q)
    x = np.array([1.0, 1.0, 0.5]) * np.cos(angles)
    return m * g * np.array([x.sum(), x[1:].sum(), x[2]])


def test_gravity_along_every_joint_axis_is_warned_once_and_names_the_fix():
    """Item 2: the default gravity -z of an arm in the x-y plane does no work on any joint;
    a gravity-dependent quantity says so once (naming gravity= and replace) instead of
    returning zeros without a word."""
    arm = vertical_arm()
    assert arm.idle_gravity and not arm.gravity_given
    with pytest.warns(armkit.ModelWarning) as caught:
        tau = armkit.payload_torques(arm, Q3, 2.0)
    np.testing.assert_array_equal(tau, 0.0)
    (w,) = caught
    text = str(w.message)
    assert "lies along every joint axis" in text and "payload_torques is 0 at every q" in text
    assert "gravity=[0, -9.81, 0]" in text and "robot.replace(gravity=[0, -9.81, 0])" in text
    assert w.filename == __file__  # the warning points at the caller's line
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # said once per robot: silent now
        armkit.payload_torques(arm, Q3, 2.0)
        armkit.payload_capacity(arm, Q3, tau_max=20, include_gravity=False)
    for robot in (vertical_arm(gravity=[0, 0, -9.81]), armkit.load("planar-2r")):
        assert not robot.idle_gravity  # given explicitly: a horizontal arm, or vertical
    assert not any(armkit.load(name).idle_gravity for name in armkit.robots.names())
    assert arm.replace(name="other").idle_gravity  # still the default
    assert not arm.replace(gravity=[0, -9.81, 0]).idle_gravity


def test_assigning_gravity_points_to_replace():
    arm = vertical_arm()
    with pytest.raises(dataclasses.FrozenInstanceError, match=r"robot = robot.replace\(gravity="):
        arm.gravity = [0, -9.81, 0]
    with pytest.raises(AttributeError, match=r"robot.replace\(links=\.\.\.\)"):
        arm.links = ()
    with pytest.raises(AttributeError, match=r"link = link.replace\(mass=\.\.\.\)"):
        arm.links[0].mass = 1.0
    np.testing.assert_array_equal(arm.gravity, [0, 0, -9.81])  # nothing changed


def test_massless_links_hold_a_mass_in_a_vertical_plane():
    """Item 4: links without inertial parameters are massless in statics (said once, in a
    note); the numbers are the hand computation m g x_i; the capacity is tau_max over the
    largest lever arm."""
    arm = vertical_arm(gravity=[0, -9.81, 0])
    np.testing.assert_allclose(armkit.payload_torques(arm, Q3, 2.0), held_by_hand(Q3, 2.0),
                               rtol=1e-12)  # fmt: skip
    with pytest.warns(armkit.ModelWarning, match=r"links 1 \('link1'\), 2 .* and 3 .* massless"):
        g = armkit.gravity_torques(arm, Q3)
    np.testing.assert_array_equal(g, 0.0)
    cap = armkit.payload_capacity(arm, Q3, tau_max=20)  # include_gravity: the default
    per_kg = held_by_hand(Q3, 1.0)
    assert cap.value == pytest.approx(20 / per_kg[0], rel=1e-12) and cap.limiting_joint == 1
    assert "massless" in cap.note and "massless" in str(cap)
    np.testing.assert_allclose(cap.tau, cap.value * per_kg, rtol=1e-12)
    full = vertical_arm(gravity=[0, -9.81, 0]).with_massless_links()
    assert full.has_inertia and all(lk.mass == 0.0 for lk in full.links)
    assert armkit.payload_capacity(full, Q3, tau_max=20).note == ""
    with pytest.raises(ModelError) as e:
        armkit.mass_matrix(arm, Q3)
    text = str(e.value)
    assert "include_gravity" not in text and "links 1 ('link1'), 2 ('link2') and 3" in text
    assert "give each a mass (kg), com" in text and "mass=0.0 makes a link massless" in text


def test_one_torque_limit_for_every_joint():
    """Item 7: tau_max=20 is 20 N m at every joint (as the controllers take it)."""
    arm = vertical_arm(gravity=[0, -9.81, 0]).with_massless_links()
    for f, args in ((armkit.payload_capacity, ()), (armkit.force_capacity, ([0, -1, 0],))):
        one = f(arm, Q3, *args, tau_max=20)
        each = f(arm, Q3, *args, tau_max=[20, 20, 20])
        assert one.value == each.value and np.array_equal(one.tau_max, [20.0] * 3)
        assert f(arm, Q3, *args, tau_max=np.float32(20)).value == pytest.approx(one.value)
        with pytest.raises(InputError, match=r"one number for every joint or one per joint"):
            f(arm, Q3, *args, tau_max=[20, 20])
