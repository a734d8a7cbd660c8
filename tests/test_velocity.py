"""Solving xdot = J qdot (notes §1): the three cases, exactness, rank deficiency, damping,
null space and secondary objectives, task rows, batching and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import armkit
from armkit.errors import InputError, SingularityError
from conftest import make_robot


# ----------------------------------------------------------------- the notes' three cases
def test_square_invertible_is_the_inverse():
    J = np.array([[2.0, 1.0, 0.0], [0.0, 1.0, 3.0], [1.0, 0.0, 1.0]])
    xdot = np.array([1.0, -2.0, 0.5])
    sol = armkit.solve_velocity(J, xdot)
    assert sol.method == "inverse" and sol.exact and sol.rank == 3
    np.testing.assert_allclose(sol.qdot, np.linalg.inv(J) @ xdot, atol=1e-14)
    assert sol.residual < 1e-14
    assert sol.condition == pytest.approx(np.linalg.cond(J), rel=1e-12)
    assert sol.damping == 0.0


def test_tall_with_a_solution_gives_it_and_says_exact():
    J = np.array([[1.0, 0.0], [0.0, 2.0], [1.0, 1.0]])
    qdot_true = np.array([0.3, -0.7])
    sol = armkit.solve_velocity(J, J @ qdot_true)
    assert sol.method == "left_pinv" and sol.exact
    np.testing.assert_allclose(sol.qdot, qdot_true, atol=1e-14)
    # The notes' check xdot = J J_left xdot holds.
    xdot = J @ qdot_true
    np.testing.assert_allclose(J @ armkit.left_pinv(J) @ xdot, xdot, atol=1e-14)


def test_tall_without_a_solution_is_wrong_and_says_so():
    """ "That equation will always give an answer, but it might not be the correct answer":
    no qdot gives this xdot; exact is False and the residual is the least-squares one."""
    J = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    xdot = np.array([1.0, 1.0, 0.0])  # x + y would have to be 0 and 2 at once
    sol = armkit.solve_velocity(J, xdot)
    assert sol.method == "left_pinv"
    assert sol.exact is False
    # By hand: J^T J = [[2, 1], [1, 2]], J^T xdot = [1, 1] -> qdot = [1/3, 1/3].
    np.testing.assert_allclose(sol.qdot, [1 / 3, 1 / 3], atol=1e-14)
    np.testing.assert_allclose(J @ sol.qdot - xdot, [-2 / 3, -2 / 3, 2 / 3], atol=1e-14)
    assert sol.residual == pytest.approx(2 / np.sqrt(3), rel=1e-12)
    assert not np.allclose(J @ armkit.left_pinv(J) @ xdot, xdot)  # the notes' check fails
    rng = np.random.default_rng(0)
    others = sol.qdot + rng.normal(scale=0.3, size=(2000, 2))
    assert np.all(np.linalg.norm(others @ J.T - xdot, axis=1) > sol.residual)
    assert "NOT a solution" in sol.explain() and "least squares" in sol.explain()


def test_fat_right_pinv_is_shorter_than_every_other_solution():
    rng = np.random.default_rng(3)
    J = rng.normal(size=(3, 7))
    xdot = rng.normal(size=3)
    sol = armkit.solve_velocity(J, xdot)
    assert sol.method == "right_pinv" and sol.exact
    np.testing.assert_allclose(sol.qdot, J.T @ np.linalg.solve(J @ J.T, xdot), atol=1e-13)
    N = armkit.null_space(J)
    assert N.shape == (7, 4)
    np.testing.assert_allclose(J @ N, 0.0, atol=1e-13)
    np.testing.assert_allclose(N.T @ N, np.eye(4), atol=1e-13)
    others = sol.qdot + rng.normal(size=(500, 4)) @ N.T  # every other solution
    np.testing.assert_allclose(others @ J.T, np.broadcast_to(xdot, (500, 3)), atol=1e-12)
    assert np.all(np.linalg.norm(others, axis=1) > np.linalg.norm(sol.qdot))


@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 7), n=st.integers(1, 7))
def test_notes_formulas_agree_with_the_svd_path(seed, m, n):
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(m, n))
    xdot = rng.normal(size=m)
    sol = armkit.solve_velocity(J, xdot)
    # the notes' formulas form J^T J (or J J^T): their error grows with the condition
    # number squared, as left_pinv's docstring says (a random 3 x 3 reaches cond 2e4)
    tol = 1e-9 + 100 * np.linalg.cond(J) ** 2 * np.finfo(float).eps
    if m >= n:
        np.testing.assert_allclose(armkit.left_pinv(J) @ xdot, sol.qdot, atol=tol)
        np.testing.assert_allclose(armkit.left_pinv(J) @ J, np.eye(n), atol=tol)
    if m <= n:
        np.testing.assert_allclose(armkit.right_pinv(J) @ xdot, sol.qdot, atol=tol)
        np.testing.assert_allclose(J @ armkit.right_pinv(J), np.eye(m), atol=tol)
        assert sol.exact
    np.testing.assert_allclose(sol.qdot, np.linalg.pinv(J) @ xdot, atol=1e-9)
    # J J^+ J = J
    P = np.stack([armkit.solve_velocity(J, e).qdot for e in np.eye(m)], axis=1)
    np.testing.assert_allclose(J @ P @ J, J, atol=1e-9)


def test_notes_formulas_refuse_singular_and_wrong_shapes():
    J = np.array([[1.0, 2.0], [2.0, 4.0], [0.0, 0.0]])  # dependent columns
    with pytest.raises(SingularityError, match="J\\^T J is singular"):
        armkit.left_pinv(J)
    with pytest.raises(SingularityError, match="J J\\^T is singular"):
        armkit.right_pinv(J.T)
    with pytest.raises(InputError, match="left_pinv needs J tall"):
        armkit.left_pinv(np.ones((2, 3)))
    with pytest.raises(InputError, match="right_pinv needs J fat"):
        armkit.right_pinv(np.ones((3, 2)))
    with pytest.raises(SingularityError, match="rank 1 < 2"):
        armkit.solve_velocity(J, [1.0, 2.0, 0.0], method="left_pinv")
    with pytest.raises(InputError, match="method 'inverse' needs J square"):
        armkit.solve_velocity(np.eye(3)[:2], [1.0, 2.0], method="inverse")


# ------------------------------------------------------------ rank deficiency and damping
def test_rank_deficient_uses_truncated_svd_and_states_the_tolerance():
    J = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0]])  # rank 1, fat
    sol = armkit.solve_velocity(J, [1.0, 1.0])
    assert sol.method == "svd" and sol.rank == 1 and sol.exact
    np.testing.assert_allclose(sol.qdot, [0.5, 0.5, 0.0], atol=1e-15)
    assert sol.tolerance == pytest.approx(3 * np.finfo(float).eps * 2.0)
    assert sol.condition == pytest.approx(1 / np.finfo(float).eps)  # the cap
    off = armkit.solve_velocity(J, [1.0, 0.0])  # not in the range of J
    assert off.method == "svd" and not off.exact
    np.testing.assert_allclose(off.qdot, [0.25, 0.25, 0.0], atol=1e-15)
    assert off.residual == pytest.approx(np.sqrt(0.5))
    zero = armkit.solve_velocity(np.zeros((2, 2)), [1.0, 0.0])
    assert zero.rank == 0 and np.all(zero.qdot == 0) and not zero.exact
    assert np.isfinite(zero.condition)


def test_damped_least_squares_on_request_and_near_singular():
    J = np.diag([1.0, 1e-9])
    xdot = np.array([1.0, 1.0])
    auto = armkit.solve_velocity(J, xdot)  # condition 1e9 > 1e8: damped automatically
    assert auto.method == "damped" and auto.damping == pytest.approx(1e-3)
    assert not auto.exact and np.all(np.abs(auto.qdot) < 1e3)
    lam = 0.1
    sol = armkit.solve_velocity(J, xdot, damping=lam)
    assert sol.method == "damped" and sol.damping == lam
    expect = J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(2), xdot)
    np.testing.assert_allclose(sol.qdot, expect, atol=1e-15)
    assert sol.residual == pytest.approx(np.linalg.norm(J @ sol.qdot - xdot))
    exact = armkit.solve_velocity(J, xdot, method="svd")  # the exact, huge answer
    np.testing.assert_allclose(exact.qdot, [1.0, 1e9], rtol=1e-12)
    assert exact.exact


# ----------------------------------------------------------------------- null space
def test_null_space_term_moves_no_task_row():
    rng = np.random.default_rng(5)
    J = rng.normal(size=(4, 7))
    xdot, z = rng.normal(size=4), rng.normal(size=7)
    plain = armkit.solve_velocity(J, xdot)
    sol = armkit.solve_velocity(J, xdot, z=z)
    P = armkit.null_space_projector(J)
    np.testing.assert_allclose(P, np.eye(7) - np.linalg.pinv(J) @ J, atol=1e-12)
    np.testing.assert_allclose(sol.qdot_null, P @ z, atol=1e-12)
    np.testing.assert_allclose(sol.qdot, plain.qdot + P @ z, atol=1e-12)
    np.testing.assert_allclose(J @ sol.qdot, xdot, atol=1e-12)
    assert sol.exact


def test_null_space_of_a_stack_with_different_ranks_is_refused():
    J = np.stack([np.eye(2, 3), np.zeros((2, 3))])
    with pytest.raises(InputError, match="different ranks"):
        armkit.null_space(J)
    P = armkit.null_space_projector(J)
    np.testing.assert_allclose(P[1], np.eye(3))
    np.testing.assert_allclose(P[0], np.diag([0.0, 0.0, 1.0]), atol=1e-15)


def test_joint_limit_objective_pulls_joints_to_mid_range_without_moving_the_hand():
    panda = armkit.load("panda")
    q = np.array([2.5, -1.5, 2.0, -0.3, 2.5, 3.5, 2.5])  # near several limits
    g = armkit.joint_limit_gradient(panda, q)
    lim = panda.qlim
    assert np.all(np.sign(g) == -np.sign(q - lim.mean(axis=1)))
    xdot = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0])
    sol = armkit.joint_velocity(panda, q, xdot, secondary="joint_limits", gain=50.0)
    J = armkit.jacobian(panda, q)
    np.testing.assert_allclose(J @ sol.qdot, xdot, atol=1e-12)

    def H(qq):
        return -np.sum(((qq - lim.mean(axis=1)) / (lim[:, 1] - lim[:, 0])) ** 2)

    plain = armkit.joint_velocity(panda, q, xdot)
    dt = 1e-3
    assert H(q + dt * sol.qdot) > H(q + dt * plain.qdot)


def test_manipulability_gradient_matches_differences_and_raises_w():
    panda = armkit.load("panda")
    q = np.array([0.1, -0.3, 0.2, -2.2, 0.1, 2.0, 0.7])
    g = armkit.manipulability_gradient(panda, q)
    h = 1e-5
    for i in (0, 3, 5):
        e = np.zeros(7)
        e[i] = h
        fd = (armkit.manipulability(panda, q + e) - armkit.manipulability(panda, q - e)) / (2 * h)
        assert g[i] == pytest.approx(fd, rel=1e-4, abs=1e-9)
    sol = armkit.joint_velocity(panda, q, np.zeros(6), secondary="manipulability", gain=1.0)
    np.testing.assert_allclose(armkit.jacobian(panda, q) @ sol.qdot, 0.0, atol=1e-12)
    w0 = armkit.manipulability(panda, q)
    assert armkit.manipulability(panda, q + 1e-3 * sol.qdot) > w0


# ------------------------------------------------------------------------ task rows
def test_task_rows_from_a_robot():
    puma = armkit.load("puma560")
    q = np.array([0.1, 0.7, -2.5, 0.3, 0.6, -0.2])
    J = armkit.jacobian(puma, q)
    v = np.array([0.1, -0.05, 0.02])
    for rows in ("x,y,z", "position", ["vx", "vy", "vz"], [0, 1, 2], [True] * 3 + [False] * 3):
        sol = armkit.joint_velocity(puma, q, v, rows=rows)
        assert sol.method == "right_pinv" and sol.exact
        np.testing.assert_allclose(J[:3] @ sol.qdot, v, atol=1e-13)
        np.testing.assert_allclose(
            sol.qdot, armkit.solve_velocity(J[[0, 1, 2]], v).qdot, atol=1e-15
        )
    # A full twist with rows keeps only the selected entries.
    full = armkit.joint_velocity(puma, q, [0.1, -0.05, 0.02, 9.0, 9.0, 9.0], rows="position")
    np.testing.assert_allclose(full.qdot, sol.qdot, atol=1e-15)
    planar = armkit.joint_velocity(
        armkit.load("planar-3r"), [0.1, 0.5, 0.3], [0.2, 0.1], rows="x,y"
    )
    assert planar.method == "right_pinv" and planar.exact
    mixed = armkit.joint_velocity(puma, q, [0.1, 0.2], rows="wz,x")
    np.testing.assert_allclose(J[[5, 0]] @ mixed.qdot, [0.1, 0.2], atol=1e-13)


@pytest.mark.parametrize(
    "rows, match",
    [
        ("x,q", "unknown task row 'q'"),
        ([0, 6], "row index 6 is out of range 0..5"),
        ("x,x", "rows repeated: vx"),
        ("", "no task row selected"),
        ([True, False], "mask must have 6 entries"),
        ([False] * 6, "the mask selects no row"),
        ([0.5], "a row must be a name or an integer index"),
    ],
)
def test_impossible_rows_are_rejected(rows, match):
    puma = armkit.load("puma560")
    with pytest.raises(InputError, match=match):
        armkit.joint_velocity(puma, np.zeros(6), [0.1], rows=rows)


# ------------------------------------------------------------------- batching, inputs
@pytest.mark.parametrize("shape", [(), (1,), (5,), (3, 1, 2), (40,)])  # (40,): parallel path
def test_batched_equals_looped(shape):
    rng = np.random.default_rng(7)
    J = rng.normal(size=(*shape, 4, 6))
    J[..., 3, :] = J[..., 2, :] * 2  # some rank-deficient ones ...
    if shape:
        J.reshape(-1, 4, 6)[0, 3] = rng.normal(size=6)  # ... and one full-rank
    xdot = rng.normal(size=(*shape, 4))
    z = rng.normal(size=6)  # broadcast over the batch
    sol = armkit.solve_velocity(J, xdot, z=z)
    assert sol.qdot.shape == (*shape, 6)
    flatJ, flatx = J.reshape(-1, 4, 6), xdot.reshape(-1, 4)
    for b in range(flatJ.shape[0]):
        one = armkit.solve_velocity(flatJ[b], flatx[b], z=z)
        idx = np.unravel_index(b, shape) if shape else ()
        np.testing.assert_allclose(sol.qdot[idx], one.qdot, atol=1e-12)

        def get(f, idx=idx):
            return getattr(sol, f)[idx] if shape else getattr(sol, f)

        for f in ("method", "exact", "rank"):
            assert get(f) == getattr(one, f), f
        for f in ("residual", "condition", "tolerance"):
            assert get(f) == pytest.approx(getattr(one, f), rel=1e-9, abs=1e-14), f


def test_robot_batch_equals_looped():
    panda = armkit.load("panda")
    Q = panda.random_q((3, 2), seed=4)
    v = np.array([0.1, 0.0, -0.1])
    sol = armkit.joint_velocity(panda, Q, v, rows="position", secondary="joint_limits")
    for i in range(3):
        for j in range(2):
            one = armkit.joint_velocity(
                panda, Q[i, j], v, rows="position", secondary="joint_limits"
            )
            np.testing.assert_allclose(sol.qdot[i, j], one.qdot, atol=1e-13)


def test_any_matrix_statics_style():
    """Not only 6 x n Jacobians: J^T F = tau is a tall/fat system like any other."""
    puma = armkit.load("puma560")
    q = np.array([0.1, 0.7, -2.5, 0.3, 0.6, -0.2])
    J = armkit.jacobian(puma, q)
    F = np.array([1.0, -2.0, 3.0, 0.1, 0.2, -0.3])
    tau = J.T @ F
    sol = armkit.solve_velocity(J.T, tau)  # the wrench that needs these torques
    assert sol.method == "inverse" and sol.exact
    np.testing.assert_allclose(sol.qdot, F, atol=1e-10)
    J3 = armkit.jacobian(armkit.load("planar-3r"), [0.1, 0.5, 0.3])[[0, 1]]
    tall = armkit.solve_velocity(J3.T, [1.0, 0.0, 0.0])  # 3 x 2: most torques need no F
    assert tall.method == "left_pinv" and not tall.exact


@pytest.mark.parametrize(
    "J, xdot, kw, match",
    [
        (np.ones(3), [1.0], {}, r"J must be a matrix of shape \(m, n\)"),
        (np.ones((0, 3)), [], {}, "m, n >= 1"),
        (np.eye(2), [1.0, 2.0, 3.0], {}, r"xdot must have shape \(2,\)"),
        (np.eye(2), 1.0, {}, r"xdot must have shape \(2,\)"),
        ([[1.0, np.nan], [0.0, 1.0]], [1.0, 2.0], {}, r"J must be finite; J\[0, 1\] is nan"),
        (np.eye(2), [1.0, np.inf], {}, r"xdot must be finite; xdot\[1\] is inf"),
        (np.eye(2), [1.0, 2.0], {"method": "qr"}, "method must be one of"),
        (np.eye(2), [1.0, 2.0], {"damping": -1.0}, "damping must be a finite number >= 0"),
        (np.eye(2), [1.0, 2.0], {"damping": 0.1, "method": "svd"}, "damping is used by"),
        (np.eye(2), [1.0, 2.0], {"rcond": 2.0}, r"rcond must be in \[0, 1\)"),
        (np.eye(2), [1.0, 2.0], {"z": [1.0]}, r"z must have shape \(2,\)"),
        (np.ones((3, 2, 2)), np.ones((2, 2)), {}, "batch shapes do not broadcast"),
        ("abc", [1.0], {}, "J must be numeric"),
    ],
)
def test_bad_input_is_rejected(J, xdot, kw, match):
    with pytest.raises(InputError, match=match):
        armkit.solve_velocity(J, xdot, **kw)


def test_robot_convenience_rejects_bad_input():
    puma = make_robot("puma560")
    with pytest.raises(InputError, match="xdot must have 3 entries"):
        armkit.joint_velocity(puma, np.zeros(6), [1.0, 2.0], rows="position")
    with pytest.raises(InputError, match=r"q must have shape \(6,\)"):
        armkit.joint_velocity(puma, np.zeros(5), np.zeros(6))
    with pytest.raises(InputError, match="secondary must be"):
        armkit.joint_velocity(puma, np.zeros(6), np.zeros(6), secondary="comfort")


def test_result_is_frozen_and_documented():
    sol = armkit.solve_velocity(np.eye(2), [1.0, 2.0])
    with pytest.raises(AttributeError):
        sol.qdot = np.zeros(2)  # type: ignore[misc]
    for field in ("qdot", "method", "exact", "residual", "rank", "condition", "damping"):
        assert field in armkit.VelocitySolution.__doc__
    assert isinstance(sol.rank, int) and isinstance(sol.exact, bool)
    assert isinstance(sol.method, str)


@pytest.mark.parametrize("q5, method, exact", [(1e-3, "inverse", True), (1e-10, "damped", False)])
def test_near_the_puma_wrist_singularity(q5, method, exact):
    """Close to q5 = 0 the exact answer needs ever faster joints: below condition 1e8 it is
    given (exact), beyond it damped least squares keeps qdot bounded and says it is not
    exact."""
    puma = armkit.load("puma560")
    q = np.array([0.3, 0.7, -2.5, 0.4, q5, -0.2])
    J = armkit.jacobian(puma, q)
    U, s, _ = np.linalg.svd(J)
    xdot = 0.1 * U[:, -1]  # ask for motion along the weakest direction
    sol = armkit.solve_velocity(J, xdot)
    assert sol.method == method and sol.exact is exact
    assert np.all(np.isfinite(sol.qdot))
    if exact:
        np.testing.assert_allclose(J @ sol.qdot, xdot, atol=1e-12)
        assert np.linalg.norm(sol.qdot) == pytest.approx(0.1 / s[-1], rel=1e-6)
    else:
        assert np.linalg.norm(sol.qdot) <= 0.1 / (2 * sol.damping) + 1e-12  # s/(s^2+l^2) <= 1/2l
        assert sol.damping == pytest.approx(1e-3 * s[0])
        assert sol.residual == pytest.approx(0.1, rel=1e-3)


def test_the_first_solve_says_it_is_compiling():
    """Issue 21, item 6: the first solve of one matrix compiles its kernel (20 s with an
    empty cache) and said nothing; it is announced as every other first compile is. Here
    the announcement's delay is 0, so even loading the cached kernel says so, once."""
    import subprocess
    import sys

    code = (
        "import numpy as np, armkit, armkit._dispatch as d\n"
        "d.ANNOUNCE_AFTER = 0.0\n"
        "J = np.array([[1.0, 2.0], [3.0, 4.0]])\n"
        "for _ in range(3): armkit.solve_velocity(J, np.array([1.0, 0.0]))\n"
    )
    env = {k: v for k, v in __import__("os").environ.items() if k != "ARMKIT_QUIET"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=120)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    said = [x for x in proc.stderr.splitlines() if x.startswith("armkit: compiling solve_velocity")]
    assert len(said) == 1 and said[0].startswith("armkit: compiling solve_velocity (only")
