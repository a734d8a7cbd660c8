"""Forward kinematics and Jacobians (notes §1-§3): Pinocchio, finite differences,
textbook closed forms, the "important fact", batching and bad input."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st

import armkit
from armkit.errors import InputError, SingularityError
from armkit.transforms import matrix_from_rpy, rpy_from_matrix, transform, zyz_from_matrix
from conftest import make_robot, random_chain
from pin_dh import add_point_frame, build

TOL = 1e-10


def configurations(robot: armkit.Robot, count: int = 20, seed: int = 0) -> np.ndarray:
    return robot.random_q(count, seed=seed)


# ------------------------------------------------------------------ against Pinocchio
def test_fk_matches_pinocchio(robot):
    model, data, ee, fids = build(robot)
    for q in configurations(robot):
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(armkit.fk(robot, q), data.oMf[ee].homogeneous, atol=TOL)
        frames = armkit.fk_all(robot, q)
        np.testing.assert_allclose(frames[0], robot.base, atol=TOL)
        for k, fid in enumerate(fids, start=1):
            np.testing.assert_allclose(frames[k], data.oMf[fid].homogeneous, atol=TOL)


@pytest.mark.parametrize("frame, ref", [("world", pin.LOCAL_WORLD_ALIGNED), ("ee", pin.LOCAL)])
def test_jacobian_matches_pinocchio(robot, frame, ref):
    model, data, ee, _ = build(robot)
    for q in configurations(robot):
        J_pin = pin.computeFrameJacobian(model, data, q, ee, ref)
        np.testing.assert_allclose(armkit.jacobian(robot, q, frame=frame), J_pin, atol=TOL)


@pytest.mark.parametrize("k", [1, 3, 5])
def test_link_point_jacobian_matches_pinocchio(robot, k):
    model, _, _, fids = build(robot)
    point = np.array([0.1, -0.2, 0.3])
    fid = add_point_frame(model, robot, k, point, fids)
    data = model.createData()
    for q in configurations(robot, 10):
        J = armkit.jacobian(robot, q, link=k, point=point)
        np.testing.assert_allclose(
            J, pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED), atol=TOL
        )
        assert np.all(J[:, k:] == 0)  # later joints do not move link k
        J_local = armkit.jacobian(robot, q, link=k, point=point, frame="local")
        np.testing.assert_allclose(
            J_local, pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL), atol=TOL
        )


# --------------------------------------------------------- the notes' identities
@given(
    seed=st.integers(0, 2**32 - 1),
    name=st.sampled_from(
        ["puma560", "stanford", "panda", "random-standard", "random-modified", "scara"]
    ),
)
def test_geometric_equals_direct_differentiation(seed, name):
    robot = make_robot(name)
    q = robot.random_q(seed=seed)
    np.testing.assert_allclose(
        armkit.jacobian(robot, q), armkit.jacobian_numeric(robot, q), atol=1e-8
    )
    k = robot.n - 1
    p = [0.05, 0.1, -0.1]
    np.testing.assert_allclose(
        armkit.jacobian(robot, q, link=k, point=p, frame="ee"),
        armkit.jacobian_numeric(robot, q, link=k, point=p, frame="ee"),
        atol=1e-8,
    )


def test_near_singular_configurations_differentiate_too():
    robot = armkit.load("puma560")
    q = np.array([0.3, 0.2, -np.pi / 2 + 1e-7, 0.4, 1e-9, 0.1])  # stretched, wrist aligned
    np.testing.assert_allclose(
        armkit.jacobian(robot, q), armkit.jacobian_numeric(robot, q), atol=1e-8
    )


def test_column_i_is_the_velocity_of_joint_i_alone(robot):
    """The notes' important fact: moving joint i at unit speed, all others still, gives
    the end-effector velocity J[:, i]."""
    q = robot.random_q(seed=3)
    J = armkit.jacobian(robot, q)
    h = 1e-6
    for i in range(robot.n):
        dq = np.zeros(robot.n)
        dq[i] = h  # unit speed for a time h
        Tp, Tm, T = armkit.fk(robot, q + dq), armkit.fk(robot, q - dq), armkit.fk(robot, q)
        v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        omega_hat = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T[:3, :3].T
        omega = np.array([omega_hat[2, 1], omega_hat[0, 2], omega_hat[1, 0]])
        np.testing.assert_allclose(v, J[:3, i], atol=1e-8)
        np.testing.assert_allclose(omega, J[3:, i], atol=1e-8)
        # and xdot = J qdot for that qdot
        np.testing.assert_allclose(J @ (dq / h), J[:, i], atol=1e-12)


def test_prismatic_column_has_no_angular_part():
    robot = armkit.load("stanford")
    J = armkit.jacobian(robot, robot.random_q(seed=1))
    assert np.all(J[3:, 2] == 0)
    np.testing.assert_allclose(np.linalg.norm(J[:3, 2]), 1.0)


def test_world_and_ee_jacobians_are_related_by_the_rotation(robot):
    q = robot.random_q(seed=5)
    R = armkit.fk(robot, q)[:3, :3]
    J_w, J_e = armkit.jacobian(robot, q), armkit.jacobian(robot, q, frame="ee")
    np.testing.assert_allclose(J_e[:3], R.T @ J_w[:3], atol=1e-12)
    np.testing.assert_allclose(J_e[3:], R.T @ J_w[3:], atol=1e-12)
    # "local" at the end effector is the end-effector frame
    np.testing.assert_allclose(armkit.jacobian(robot, q, frame="local"), J_e, atol=0)


def test_point_on_the_end_effector_moves_with_omega_cross_r(robot):
    """v_P = v_ee + omega x (p_P - p_ee) (notes §2: v = omega x p)."""
    q = robot.random_q(seed=6)
    r_ee = np.array([0.0, 0.1, 0.2])
    T = armkit.fk(robot, q)
    J, J_p = armkit.jacobian(robot, q), armkit.jacobian(robot, q, point=r_ee)
    r_world = T[:3, :3] @ r_ee
    for i in range(robot.n):
        np.testing.assert_allclose(J_p[:3, i], J[:3, i] + np.cross(J[3:, i], r_world), atol=1e-12)
    np.testing.assert_allclose(J_p[3:], J[3:], atol=0)


def test_link_n_origin_plus_tool_is_the_end_effector(robot):
    q = robot.random_q(seed=7)
    p_tool = robot.tool[:3, 3]
    np.testing.assert_allclose(
        armkit.jacobian(robot, q, link=robot.n, point=p_tool),
        armkit.jacobian(robot, q),
        atol=1e-12,
    )
    np.testing.assert_allclose(
        armkit.fk_all(robot, q)[-1] @ robot.tool, armkit.fk(robot, q), atol=1e-12
    )


def test_link_zero_is_the_base_and_does_not_move():
    robot = armkit.load("puma560")
    assert np.all(armkit.jacobian(robot, robot.random_q(seed=0), link=0) == 0)


def test_link_by_name():
    robot = armkit.load("puma560")
    q = robot.random_q(seed=0)
    np.testing.assert_array_equal(
        armkit.jacobian(robot, q, link="elbow"), armkit.jacobian(robot, q, link=3)
    )


# ------------------------------------------------------------ textbook closed forms
def test_planar_3r_closed_form():
    robot = armkit.load("planar-3r")
    l1, l2, l3 = (lk.a for lk in robot.links)
    for q in configurations(robot):
        t1, t12, t123 = q[0], q[0] + q[1], q.sum()
        x = l1 * np.cos(t1) + l2 * np.cos(t12) + l3 * np.cos(t123)
        y = l1 * np.sin(t1) + l2 * np.sin(t12) + l3 * np.sin(t123)
        T = armkit.fk(robot, q)
        np.testing.assert_allclose(T[:2, 3], [x, y], atol=1e-12)
        s = [l1 * np.sin(t1), l2 * np.sin(t12), l3 * np.sin(t123)]
        c = [l1 * np.cos(t1), l2 * np.cos(t12), l3 * np.cos(t123)]
        J_expected = np.array(
            [
                [-(s[0] + s[1] + s[2]), -(s[1] + s[2]), -s[2]],
                [c[0] + c[1] + c[2], c[1] + c[2], c[2]],
                [0, 0, 0],
                [0, 0, 0],
                [0, 0, 0],
                [1, 1, 1],
            ]
        )
        np.testing.assert_allclose(armkit.jacobian(robot, q), J_expected, atol=1e-12)


def test_scara_closed_form():
    """Spong's SCARA Jacobian (RRPR, alpha_2 = pi)."""
    robot = armkit.load("scara")
    a1, a2 = robot.links[0].a, robot.links[1].a
    for q in configurations(robot):
        t1, t12 = q[0], q[0] + q[1]
        J_expected = np.array(
            [
                [-a1 * np.sin(t1) - a2 * np.sin(t12), -a2 * np.sin(t12), 0, 0],
                [a1 * np.cos(t1) + a2 * np.cos(t12), a2 * np.cos(t12), 0, 0],
                [0, 0, -1, 0],
                [0, 0, 0, 0],
                [0, 0, 0, 0],
                [1, 1, 0, -1],
            ]
        )
        np.testing.assert_allclose(armkit.jacobian(robot, q), J_expected, atol=1e-12)
        T = armkit.fk(robot, q)
        np.testing.assert_allclose(
            T[:3, 3],
            [
                a1 * np.cos(t1) + a2 * np.cos(t12),
                a1 * np.sin(t1) + a2 * np.sin(t12),
                robot.links[0].d - q[2],
            ],
            atol=1e-12,
        )


def test_stanford_arm_at_the_wrist_centre():
    """Spong: o_c = [c1 s2 d3 - s1 d2, s1 s2 d3 + c1 d2, d1 + c2 d3] and its J_v."""
    robot = armkit.load("stanford")
    d1, d2 = robot.links[0].d, robot.links[1].d
    for q in configurations(robot):
        c1, s1, c2, s2, d3 = np.cos(q[0]), np.sin(q[0]), np.cos(q[1]), np.sin(q[1]), q[2]
        o_c = np.array([c1 * s2 * d3 - s1 * d2, s1 * s2 * d3 + c1 * d2, d1 + c2 * d3])
        np.testing.assert_allclose(armkit.fk_all(robot, q)[3][:3, 3], o_c, atol=1e-12)
        Jv_expected = np.array(
            [
                [-s1 * s2 * d3 - c1 * d2, c1 * c2 * d3, c1 * s2],
                [c1 * s2 * d3 - s1 * d2, s1 * c2 * d3, s1 * s2],
                [0, -s2 * d3, c2],
            ]
        )
        J = armkit.jacobian(robot, q, link=3)  # the wrist centre is the origin of frame {3}
        np.testing.assert_allclose(J[:3, :3], Jv_expected, atol=1e-12)
        np.testing.assert_allclose(J[3:, 0], [0, 0, 1], atol=1e-12)
        np.testing.assert_allclose(J[3:, 1], [-s1, c1, 0], atol=1e-12)
        np.testing.assert_allclose(J[3:, 2], [0, 0, 0], atol=0)


def test_cylindrical_closed_form():
    """Spong's three-link cylindrical arm: o_3 = [-s1 d3, c1 d3, d1 + d2]."""
    robot = armkit.load("cylindrical")
    d1 = robot.links[0].d
    for q in configurations(robot):
        c1, s1, d2, d3 = np.cos(q[0]), np.sin(q[0]), q[1], q[2]
        np.testing.assert_allclose(
            armkit.fk(robot, q)[:3, 3], [-s1 * d3, c1 * d3, d1 + d2], atol=1e-12
        )
        J_expected = np.array(
            [[-c1 * d3, 0, -s1], [-s1 * d3, 0, c1], [0, 1, 0], [0, 0, 0], [0, 0, 0], [1, 0, 0]]
        )
        np.testing.assert_allclose(armkit.jacobian(robot, q), J_expected, atol=1e-12)


def test_puma_zero_pose_by_hand():
    """At q = 0 (Corke's qz): x = a2 + a3, y = -d3, z = d4."""
    robot = armkit.load("puma560")
    T = armkit.fk(robot, np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [0.4318 + 0.0203, -0.15005, 0.4318], atol=1e-12)


# ------------------------------------------------------------ simple case, analytic J
def test_jacobian_of_a_user_function_planar_task():
    """Notes §1: X = f(theta) = (x, y, phi) of a planar 3R arm; df/dtheta equals rows
    vx, vy, wz of the geometric Jacobian."""
    robot = armkit.load("planar-3r")

    def f(theta):
        T = armkit.fk(robot, theta)
        return [T[0, 3], T[1, 3], np.arctan2(T[1, 0], T[0, 0])]

    for q in configurations(robot, 5):
        np.testing.assert_allclose(
            armkit.jacobian_of(f, q), armkit.jacobian(robot, q)[[0, 1, 5]], atol=1e-9
        )
    Q = configurations(robot, 6).reshape(2, 3, 3)
    assert armkit.jacobian_of(f, Q).shape == (2, 3, 3, 3)


def test_jacobian_of_closed_form_and_scalar():
    J = armkit.jacobian_of(lambda x: [x[0] ** 2 * x[1], np.sin(x[1])], [3.0, 0.5])
    np.testing.assert_allclose(J, [[2 * 3 * 0.5, 9.0], [0.0, np.cos(0.5)]], atol=1e-8)
    assert armkit.jacobian_of(lambda x: x @ x, [1.0, 2.0]).shape == (1, 2)


@pytest.mark.parametrize("rep, to_angles", [("rpy", rpy_from_matrix), ("zyz", zyz_from_matrix)])
def test_analytic_jacobian_gives_angle_rates(robot, rep, to_angles):
    q = robot.random_q(seed=8)
    Ja = armkit.analytic_jacobian(robot, q, rep)
    qd = np.random.default_rng(0).normal(size=robot.n)
    h = 1e-6
    a_p = to_angles(armkit.fk(robot, q + h * qd)[:3, :3])
    a_m = to_angles(armkit.fk(robot, q - h * qd)[:3, :3])
    np.testing.assert_allclose(Ja[3:] @ qd, (a_p - a_m) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(Ja[:3], armkit.jacobian(robot, q)[:3], atol=0)
    B = armkit.euler_rate_matrix(to_angles(armkit.fk(robot, q)[:3, :3]), rep)
    np.testing.assert_allclose(B @ Ja[3:], armkit.jacobian(robot, q)[3:], atol=1e-10)


def test_analytic_jacobian_reports_a_representation_singularity():
    robot = armkit.Robot.from_dh(
        [{"joint": "revolute"}],
        convention="standard",
        tool=transform(matrix_from_rpy([0.2, np.pi / 2, 0.1])),
    )
    with pytest.raises(SingularityError, match=r"rpy angles .* singular"):
        armkit.analytic_jacobian(robot, np.zeros(1), "rpy")
    with pytest.raises(SingularityError, match="zyz"):
        armkit.analytic_jacobian(armkit.load("planar-2r"), [0.1, 0.2], "zyz")


# ------------------------------------------------------------------------ batching
@pytest.mark.parametrize("shape", [(), (1,), (5,), (3, 1, 2)])
def test_batched_equals_looped(shape):
    robot = random_chain(21)
    Q = robot.random_q(shape, seed=2)
    cases = [
        (armkit.fk, {}, (4, 4)),
        (armkit.fk_all, {}, (robot.n + 1, 4, 4)),
        (armkit.jacobian, {}, (6, robot.n)),
        (armkit.jacobian, {"frame": "ee"}, (6, robot.n)),
        (armkit.jacobian, {"link": 4, "point": [0.1, 0.2, 0.3], "frame": "local"}, (6, robot.n)),
    ]
    for fn, kw, out_shape in cases:
        batched = fn(robot, Q, **kw)
        assert batched.shape == shape + out_shape
        for idx in np.ndindex(*shape):
            np.testing.assert_array_equal(batched[idx], fn(robot, Q[idx], **kw))
    J = armkit.jacobian_numeric(robot, Q)
    assert J.shape == (*shape, 6, robot.n)
    Ja = armkit.analytic_jacobian(robot, Q)
    assert Ja.shape == (*shape, 6, robot.n)
    for idx in np.ndindex(*shape):
        np.testing.assert_allclose(J[idx], armkit.jacobian_numeric(robot, Q[idx]), atol=1e-12)
        np.testing.assert_allclose(Ja[idx], armkit.analytic_jacobian(robot, Q[idx]), atol=1e-12)


def test_batches_on_one_thread_and_in_chunks_on_many_equal_loops(monkeypatch):
    """A batch runs its first rows on the calling thread, the rest in chunks on several
    threads: every way equals a loop."""
    from armkit import _batch

    monkeypatch.setattr(_batch, "CHUNK_SECONDS", 1e-6)  # many small chunks
    monkeypatch.setenv("ARMKIT_THREADS", "3")
    robot = random_chain(22)
    for N in (_batch.FIRST_ROWS - 1, _batch.FIRST_ROWS + 1, 40 * _batch.FIRST_ROWS + 3):
        Q = robot.random_q(N, seed=N)
        for fn, kw in [
            (armkit.fk, {}),
            (armkit.fk_all, {}),
            (armkit.jacobian, {}),
            (armkit.jacobian, {"link": 3, "point": [0.1, 0.0, 0.2], "frame": "ee"}),
        ]:
            batched = fn(robot, Q, **kw)
            looped = np.stack([fn(robot, q, **kw) for q in Q])
            np.testing.assert_array_equal(batched, looped)


def test_inputs_that_are_not_float64_contiguous_arrays():
    robot = armkit.load("puma560")
    q = robot.random_q(seed=0)
    expected = armkit.jacobian(robot, q)
    np.testing.assert_array_equal(armkit.jacobian(robot, list(q)), expected)
    q32 = q.astype(np.float32)
    np.testing.assert_array_equal(
        armkit.jacobian(robot, q32), armkit.jacobian(robot, q32.astype(float))
    )
    strided = np.repeat(q, 2)[::2]  # non-contiguous
    np.testing.assert_array_equal(armkit.jacobian(robot, strided), expected)
    np.testing.assert_array_equal(armkit.fk(robot, strided), armkit.fk(robot, q))
    np.testing.assert_array_equal(
        armkit.jacobian(robot, np.zeros(6, dtype=int)), armkit.jacobian(robot, np.zeros(6))
    )
    read_only = q.copy()
    read_only.setflags(write=False)
    np.testing.assert_array_equal(armkit.jacobian(robot, read_only), expected)
    np.testing.assert_array_equal(armkit.fk(robot, read_only), armkit.fk(robot, q))
    # one configuration as a batch of one keeps its batch shape
    assert armkit.jacobian(robot, q[None]).shape == (1, 6, 6)
    assert armkit.fk(robot, q[None]).shape == (1, 4, 4)


def test_the_single_configuration_path_still_checks_its_input():
    """After the first call has bound the single-configuration kernels, a NaN or a wrong
    length still gets the general path's message (the kernel refuses, it does not guess)."""
    robot = armkit.load("puma560")
    q = robot.random_q(seed=0)
    armkit.fk(robot, q), armkit.jacobian(robot, q)  # bind the fast paths
    bad = q.copy()
    bad[2] = np.nan
    for fn in (armkit.fk, armkit.jacobian):
        with pytest.raises(InputError, match=r"q must be finite; q\[2\] is nan"):
            fn(robot, bad)
        with pytest.raises(InputError, match=r"q must have shape \(6,\)"):
            fn(robot, np.zeros(5))


# ------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("fn", [armkit.fk, armkit.fk_all, armkit.jacobian, armkit.jacobian_numeric])
def test_wrong_length_of_q(fn):
    robot = armkit.load("puma560")
    with pytest.raises(
        InputError,
        match=r"q must have shape \(6,\) or \(\.\.\., 6\) for robot 'puma560'.*got shape \(5,\)",
    ):
        fn(robot, np.zeros(5))
    with pytest.raises(InputError, match=r"got shape \(\)"):
        fn(robot, 0.0)
    with pytest.raises(InputError, match="q must be numeric"):
        fn(robot, ["a"] * 6)


@pytest.mark.parametrize("fn", [armkit.fk, armkit.fk_all, armkit.jacobian])
def test_nan_and_inf_are_rejected(fn):
    robot = armkit.load("puma560")
    q = np.zeros(6)
    q[2] = np.nan
    with pytest.raises(InputError, match=r"q must be finite; q\[2\] is nan"):
        fn(robot, q)
    Q = np.zeros((4, 6))
    Q[3, 1] = np.inf
    with pytest.raises(InputError, match=r"q\[3, 1\] is inf"):
        fn(robot, Q)


def test_bad_jacobian_options():
    robot = armkit.load("puma560")
    q = np.zeros(6)
    with pytest.raises(InputError, match="frame must be one of"):
        armkit.jacobian(robot, q, frame="tool")
    with pytest.raises(InputError, match="link must be between 1 and 6"):
        armkit.jacobian(robot, q, link=7)
    with pytest.raises(InputError, match="no link named 'hand'"):
        armkit.jacobian(robot, q, link="hand")
    with pytest.raises(InputError, match=r"point must have shape \(3,\)"):
        armkit.jacobian(robot, q, link=2, point=[1, 2])
    with pytest.raises(InputError, match="point must be finite"):
        armkit.jacobian(robot, q, link=2, point=[1, np.nan, 2])
