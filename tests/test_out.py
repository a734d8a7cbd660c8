"""``out=``: the batch functions write into the caller's array, the same numbers as a new
array, and refuse an array that does not fit (naming it, writing nothing)."""

from __future__ import annotations

import numpy as np
import pytest

import armkit
from armkit import InputError, SingularityError

ROBOT = armkit.load("panda")  # 7 joints, modified DH, a tool: every kernel's general case
N = ROBOT.n
RNG = np.random.default_rng(7)
Q = ROBOT.random_q((3, 4), seed=7)
QD = RNG.normal(size=(3, 4, N))
X = RNG.normal(size=(3, 4, N))


def like(q, A):
    """The leading rows of A with q's batch shape."""
    return A[(0,) * (A.ndim - q.ndim)]


# name: (call with out, the result's trailing shape)
CALLS = {
    "fk": (lambda q, out=None: armkit.fk(ROBOT, q, out=out), (4, 4)),
    "fk_all": (lambda q, out=None: armkit.fk_all(ROBOT, q, out=out), (N + 1, 4, 4)),
    "jacobian": (lambda q, out=None: armkit.jacobian(ROBOT, q, out=out), (6, N)),
    "jacobian (ee axes, a point)": (
        lambda q, out=None: armkit.jacobian(ROBOT, q, point=[0, 0, 0.1], frame="ee", out=out),
        (6, N),
    ),
    "mass_matrix": (lambda q, out=None: armkit.mass_matrix(ROBOT, q, out=out), (N, N)),
    "christoffel": (lambda q, out=None: armkit.christoffel(ROBOT, q, out=out), (N, N, N)),
    "coriolis_matrix": (
        lambda q, out=None: armkit.coriolis_matrix(ROBOT, q, like(q, QD), out=out),
        (N, N),
    ),
    "inverse_dynamics": (
        lambda q, out=None: armkit.inverse_dynamics(ROBOT, q, QD, X, out=out),
        (N,),
    ),
    "inverse_dynamics (wrench, payload)": (
        lambda q, out=None: armkit.inverse_dynamics(
            ROBOT, q, QD, X, wrench=[1, 2, 3, 0.1, 0.2, 0.3], payload=1.5, out=out
        ),
        (N,),
    ),
    "forward_dynamics": (
        lambda q, out=None: armkit.forward_dynamics(ROBOT, q, QD, X, out=out),
        (N,),
    ),
}


def batch_shape(name, q):
    # inverse and forward dynamics broadcast q against QD and X, shape (3, 4, n)
    return (3, 4) if "dynamics" in name else q.shape[:-1]


@pytest.mark.parametrize("name", CALLS)
@pytest.mark.parametrize("q", [Q, Q[1], Q[0, 2]], ids=["batch (3, 4)", "batch (4,)", "one"])
def test_out_gets_the_result_and_is_returned(name, q):
    call, tail = CALLS[name]
    expected = call(q)
    out = np.full((*batch_shape(name, q), *tail), np.nan)
    got = call(q, out=out)
    assert got is out
    np.testing.assert_array_equal(out, expected)  # the same kernels: bit for bit


@pytest.mark.parametrize("name", CALLS)
def test_an_out_that_does_not_fit_is_refused_and_left_alone(name):
    call, tail = CALLS[name]
    shape = (*batch_shape(name, Q), *tail)
    read_only = np.zeros(shape)
    read_only.setflags(write=False)
    bad = {
        r"shape \(3, 5,.*expected \(3, 4,": np.zeros((3, 5, *tail)),
        r"dtype float32, expected float64": np.zeros(shape, np.float32),
        r"not C-contiguous": np.zeros((*shape[:-1], 2 * shape[-1]))[..., ::2],
        r"read-only": read_only,
        r"must be a numpy array of shape \(3, 4,.*got list": np.zeros(shape).tolist(),
    }
    for message, out in bad.items():
        before = np.array(out, copy=True)
        with pytest.raises(InputError, match=rf"{name.split()[0]}: out .*{message}"):
            call(Q, out=out)
        np.testing.assert_array_equal(np.asarray(out), before)


def test_an_out_that_overlaps_an_input_is_refused():
    Qc = np.array(Q)
    before = Qc.copy()
    with pytest.raises(InputError, match="inverse_dynamics: out shares memory with an input"):
        armkit.inverse_dynamics(ROBOT, Qc, QD, X, out=Qc)
    with pytest.raises(InputError, match="forward_dynamics: out shares memory"):
        armkit.forward_dynamics(ROBOT, QD, Qc, X, out=Qc)
    np.testing.assert_array_equal(Qc, before)
    buffer = np.zeros(3 * 4 * 6 * N)  # q in the first rows of the Jacobians' memory
    with pytest.raises(InputError, match="jacobian: out shares memory"):
        armkit.jacobian(ROBOT, buffer[: 12 * N].reshape(3, 4, N), out=buffer.reshape(3, 4, 6, N))
    J = np.zeros((3, 4, 6, N))  # a strided view of it is copied on the way in: no overlap
    np.testing.assert_array_equal(
        armkit.jacobian(ROBOT, J[..., 0, :], out=J), armkit.jacobian(ROBOT, np.zeros((3, 4, N)))
    )


def test_out_is_reused_across_calls():
    """A loop that writes into one array sees each call's own numbers."""
    out = np.empty((4, N, N))
    for row in Q:
        assert armkit.mass_matrix(ROBOT, row, out=out) is out
        np.testing.assert_array_equal(out, armkit.mass_matrix(ROBOT, row))


def test_forward_dynamics_into_out_still_reports_a_singular_arm():
    tip = dict(joint="revolute", a=1.0, mass=1.0, inertia=np.zeros((3, 3)))
    robot = armkit.Robot.from_dh([{**tip, "mass": 0.0}, tip], convention="standard")
    Qs = np.array([[0.3, 0.5], [0.3, np.pi]])
    out = np.full((2, 2), np.nan)
    with pytest.raises(SingularityError, match=r"at configuration \(1,\)"):
        armkit.forward_dynamics(robot, Qs, np.zeros(2), np.ones(2), out=out)
    expected = armkit.forward_dynamics(robot, Qs[0], np.zeros(2), np.ones(2))
    np.testing.assert_array_equal(out[0], expected)  # the rows before it, as documented
