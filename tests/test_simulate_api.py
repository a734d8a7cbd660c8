"""armkit.simulate as an API: its errors, its samples, the Trajectory's output (repr, CSV,
.npz, plot), progress, and hypothesis fuzzing of the function and of ``armkit simulate``."""

from __future__ import annotations

import contextlib
import io
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armkit
from armkit.cli import main

ROBOT = armkit.load("planar-2r")
Q0 = np.array([0.3, 0.9])


def sim(**kw):
    opts = dict(duration=0.1, method="rk4", joint_limits="ignore")
    opts.update(kw)
    return armkit.simulate(ROBOT, opts.pop("q0", Q0), opts.pop("qd0", None), **opts)


@pytest.mark.parametrize(
    ("kw", "fragment"),
    [
        ({"q0": [0.1, 0.2, 0.3]}, "q0 must have shape (2,)"),
        ({"q0": np.zeros((2, 2, 2))}, "q0 must have shape (2,) or (B, 2)"),
        ({"qd0": [1.0]}, "qd0 must have shape (2,)"),
        ({"qd0": np.zeros((3, 2)), "q0": np.zeros((2, 2))}, "qd0 must have shape (2,) or (2, 2)"),
        ({"q0": [np.nan, 0]}, "q0 must be finite"),
        ({"tau": [1.0, 2.0, 3.0]}, "got shape (3,)"),
        ({"tau": [1.0, np.inf]}, "tau must be finite"),
        ({"tau": ([0.0, 1.0], [[1.0, 2.0]])}, "samples (t_i, tau_i) must have shapes"),
        ({"tau": ([1.0, 0.0], [[1.0, 2.0], [0.0, 0.0]])}, "must not decrease"),
        ({"duration": -1.0}, "duration must be a finite number > 0"),
        ({"duration": 0}, "duration must be a finite number > 0"),
        ({"duration": "1"}, "duration must be a number"),
        ({"dt": -1e-3}, "dt must be a finite number > 0"),
        ({"dt": 0.5}, "dt = 0.5 s is longer than the duration"),
        ({"method": "euler"}, "unknown method 'euler'"),
        ({"method": "rk4", "t_eval": [0.05]}, "t_eval is for the adaptive methods"),
        ({"method": "RK45", "t_eval": [0.05, 0.01]}, "t_eval must increase strictly"),
        ({"method": "RK45", "t_eval": [0.5]}, "within [0, duration"),
        ({"joint_limits": "bounce"}, "joint_limits must be one of"),
        ({"substeps": 0}, "substeps must be an integer >= 1"),
        ({"rtol": 0.0, "method": "RK45"}, "rtol must be a finite number > 0"),
        ({"friction": "yes"}, "friction must be True or False"),
        ({"dt": 1e-9, "max_steps": 1000}, "more than max_steps=1,000"),
        ({"tau": armkit.PD(kp=[1, 2, 3], kd=1, target=[0, 0])}, "PD kp must be a number or 2"),
        ({"tau": armkit.PD(kp=-1, kd=1, target=[0, 0])}, "PD kp must be numbers >= 0"),
        ({"tau": armkit.PD(kp=1, kd=1, target=None)}, "the controller needs a target"),
        ({"tau": armkit.PD(kp=1, kd=1, target=[0, 0, 0])}, "target must be a set point of 2"),
        ({"tau": armkit.PD(kp=1, kd=1, target=[0, 0], tau_max=0)}, "tau_max must be > 0"),
        ({"tau": armkit.PD(1, 1, [0, 0], robot=armkit.load("puma560"))}, "has 6 joints"),
    ],
)
def test_bad_input_gets_a_clear_error(kw, fragment):
    with pytest.raises(armkit.InputError) as e:
        sim(**kw)
    assert fragment in str(e.value)


def test_q0_outside_the_limits_and_a_robot_without_masses():
    with pytest.raises(armkit.InputError, match=r"q0\[0\] = 4 is outside joint 1's limits"):
        armkit.simulate(ROBOT, [4.0, 0.0], duration=0.1)
    with pytest.raises(armkit.ModelError, match="inertial parameters"):
        armkit.simulate(_massless(), [0.0], duration=0.1)
    with pytest.raises(armkit.InputError, match=r"must be an armkit\.Robot"):
        armkit.simulate("planar-2r", Q0, duration=0.1)


def rod(qlim):
    """A uniform rod of 1 m, 1 kg pivoting at one end in the x-y plane (gravity -y)."""
    return armkit.Robot.from_dh(
        [dict(joint="revolute", a=1.0, alpha=0, d=0, theta=0, mass=1.0, com=[-0.5, 0, 0],
              inertia=np.diag([0, 1 / 12, 1 / 12]), qlim=qlim)],
        convention="standard", gravity=[0, -9.81, 0], name="arm",
    )  # fmt: skip


def _massless():
    return armkit.Robot.from_dh([dict(joint="revolute", a=1.0, alpha=0, d=0, theta=0)],
                                convention="standard")  # fmt: skip


@pytest.mark.parametrize("method", ["rk4", "RK45"])
def test_a_callable_that_fails_says_at_which_t(method):
    def raises(t, q, qd):
        if t > 0.05:
            raise ZeroDivisionError("no")
        return np.zeros(2)

    with pytest.raises(
        armkit.InputError, match=r"tau\(t, q, qd\) raised ZeroDivisionError: no at t = 0\.05"
    ):
        sim(tau=raises, method=method)
    with pytest.raises(
        armkit.InputError, match=r"returned a non-finite value at t = 0\.02\d* s \(\[1\] = nan\)"
    ):
        sim(tau=lambda t, q, qd: np.array([0.0, np.nan if t >= 0.02 else 0.0]), method=method)
    with pytest.raises(
        armkit.InputError, match=r"returned shape \(3,\) at t = 0 s; expected \(2,\)"
    ):
        sim(tau=lambda t, q, qd: np.zeros(3), method=method)
    with pytest.raises(armkit.InputError, match=r"target\(t\) raised KeyError"):
        sim(tau=armkit.PD(1, 1, target=lambda t: {}["x"]), method=method)


def test_the_last_sample_is_the_duration_and_dt_sets_the_samples():
    for method in ("rk4", "semi-implicit-euler", "RK45", "LSODA"):
        tr = sim(duration=0.105, dt=0.01, method=method)
        assert tr.t[-1] == 0.105 and len(tr.t) == 12
        assert np.allclose(np.diff(tr.t[:-1]), 0.01) and tr.t[0] == 0
    tr = sim(method="rk4", dt=0.01, substeps=5)
    assert len(tr.t) == 11 and tr.steps == 50
    own = sim(method="RK45")  # the solver's own steps
    assert own.t[0] == 0 and own.t[-1] == 0.1 and len(own.t) == own.steps + 1


def test_batch_shapes_and_members():
    Q = np.array([[0.3, 0.9], [0.0, 0.1], [-0.5, 0.2]])
    tr = sim(q0=Q, qd0=[0.1, 0.0], duration=0.2)
    assert tr.batch and len(tr) == 3 and tr.q.shape == (3, 201, 2) and tr.t.shape == (201,)
    assert tr.energy.shape == (3, 201) and tr.energy_balance.residual.shape == (3, 201)
    m = tr[1]
    assert m.q.shape == (201, 2) and np.array_equal(m.q, tr.q[1]) and not m.batch
    assert "3 runs of planar-2r" in repr(tr) and "3/3 completed" in repr(tr)
    with pytest.raises(armkit.InputError, match="member must be an integer"):
        tr[3]


def test_a_batch_member_that_stops_early_is_padded_and_said():
    lim = rod(qlim=(-2.0, 1.0))
    tr = armkit.simulate(lim, [[0.5], [-1.5]], duration=1.0, method="rk4")
    assert tr.status[1] == "completed" or tr.status[0] == "joint limit"
    stopped = [b for b, s in enumerate(tr.status) if s == "joint limit"]
    assert stopped and "stopped early" in tr.message
    b = stopped[0]
    k = int(tr.count[b])
    assert np.isnan(tr.q[b, k:]).all() and np.isfinite(tr.q[b, :k]).all()
    assert np.isfinite(tr[b].q).all() and len(tr[b].t) == k


def test_repr_csv_npz_and_plot(tmp_path):
    tr = sim(duration=0.2, tau=[0.5, -0.2])
    text = repr(tr)
    assert text.startswith("Trajectory(planar-2r, rk4 dt=0.001, 201 samples over 0.2 s: completed")
    assert "final q=" in text and "energy balance" in text and "(ok)" in text
    path = tr.to_csv(tmp_path / "run.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "q1", "q2"] and header[-3:] == ["energy", "work", "dissipated"]
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (201, 1 + 8 + 3)
    assert np.array_equal(data[:, 1:3], tr.q) and np.array_equal(data[:, 7:9], tr.tau)
    back = armkit.Trajectory.load(tr.save(tmp_path / "run.npz"))
    for f in ("t", "q", "qd", "qdd", "tau", "energy", "work", "dissipated"):
        assert np.array_equal(getattr(back, f), getattr(tr, f)), f
    assert back.status == tr.status and back.energy_balance.drift == tr.energy_balance.drift
    assert back.robot is not None and back.robot.name == "planar-2r"
    assert np.allclose(armkit.fk(back.robot, back.q[-1]), armkit.fk(ROBOT, tr.q[-1]))
    with pytest.raises(armkit.InputError, match=r"writes a \.npz file"):
        tr.save(tmp_path / "run.txt")
    (tmp_path / "bad.npz").write_bytes(b"nope")
    with pytest.raises(armkit.InputError, match="is not a Trajectory file"):
        armkit.Trajectory.load(tmp_path / "bad.npz")
    fig = tr.plot()
    gids = {line.get_gid() for ax in fig.axes for line in ax.get_lines()}
    assert gids == {"q", "qd", "tau", "energy"}
    passive = sim(duration=0.05).plot()  # tau = 0 throughout: a word, not a flat panel
    gids = {line.get_gid() for ax in passive.axes for line in ax.get_lines()}
    assert gids == {"q", "qd", "energy"} and "tau = 0 throughout" in passive.texts[0].get_text()
    batch = sim(q0=np.array([Q0, Q0 + 0.1]), duration=0.05)
    rows = np.loadtxt(batch.to_csv(tmp_path / "b.csv"), delimiter=",", skiprows=1)
    assert rows.shape == (2 * 51, 13) and set(rows[:, 0]) == {0.0, 1.0}


def test_events_and_explain():
    lim = rod(qlim=(-1.0, 1.0))
    tr = armkit.simulate(lim, [0.5], duration=1.0, method="rk4")
    assert "joint 1 stopped at its lower limit" in tr.explain()
    assert tr.status == ("joint limit",) and str(tr.events[0]).startswith("t = ")


def test_progress_bar_for_long_runs(monkeypatch):
    import armkit.simulation.progress as module
    import armkit.simulation.runners as runners

    monkeypatch.setattr(module, "PROGRESS_AFTER", 0.0)
    monkeypatch.setattr(runners, "SEGMENT_SECONDS", 0.01)

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    for stream, progress, shown in ((Terminal(), True, True), (Terminal(), False, False),
                                    (io.StringIO(), True, False)):  # fmt: skip
        with contextlib.redirect_stderr(stream):
            sim(duration=20.0, method="rk4", dt=1e-4, max_steps=10**6, progress=progress)
        assert ("armkit simulate" in stream.getvalue()) == shown
        assert shown or stream.getvalue() == ""


def test_the_last_sample_is_at_the_duration_exactly():
    """The compiled RK45's last step ends at the duration itself, as scipy's does (``t + (T -
    t)`` can round past T: 0.02 became 0.020000000000000004), and so does every method's
    last sample, for durations that are not sums of the steps."""
    for duration in (0.02, 0.1, 1 / 3, 0.7):
        for method, extra in (("RK45", {}), ("DOP853", {}), ("rk4", {"dt": 0.003}),
                              ("semi-implicit-euler", {"dt": 0.007})):  # fmt: skip
            tr = armkit.simulate(ROBOT, Q0, duration=duration, method=method,
                                 joint_limits="ignore", **extra)  # fmt: skip
            assert tr.t[-1] == duration and np.all(np.diff(tr.t) > 0), (duration, method)


# ----------------------------------------------------------------------------- fuzzing
values = st.one_of(
    st.none(), st.floats(allow_nan=True, allow_infinity=True), st.integers(-3, 3),
    st.text(max_size=4), st.lists(st.floats(-10, 10), max_size=4),
    st.sampled_from(["rk4", "RK45", "semi-implicit-euler", "stop", "clamp", "Radau"]),
)  # fmt: skip
KEYS = ["duration", "dt", "method", "tau", "rtol", "atol", "joint_limits", "substeps",
        "max_speed", "coulomb_speed", "energy_tol", "q0", "qd0", "t_eval"]  # fmt: skip


@settings(max_examples=60, deadline=None)
@given(st.dictionaries(st.sampled_from(KEYS), values, max_size=5))
def test_fuzz_simulate_raises_only_armkit_errors(kw):
    opts = dict(duration=0.02, method="rk4", joint_limits="ignore", max_time=5.0)
    opts.update(kw)
    q0, qd0 = opts.pop("q0", Q0), opts.pop("qd0", None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", armkit.SimulationWarning)
        try:
            tr = armkit.simulate(ROBOT, q0, qd0, **opts)
        except armkit.ArmkitError:
            return
    assert np.isfinite(tr.q).all() and tr.t[-1] <= opts["duration"]


cli_args = st.lists(
    st.sampled_from(["--q0", "0,0", "--duration", "0.01", "-1", "x", "--dt", "1e-3", "1",
                     "--method", "rk4", "nope", "--tau", "t,qd1", "sin(", "__import__('os')",
                     "--controller", "pd", "--target", "0.1,0.2", "--kp", "--limits", "clamp",
                     "--json", "--qd0", "1,2,3", "--coulomb-speed", "--tau-max"]),
    max_size=9,
)  # fmt: skip


@settings(max_examples=60, deadline=None)
@given(cli_args)
def test_fuzz_the_command_line_exits_cleanly(argv):
    out, err = io.StringIO(), io.StringIO()
    with (
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
        warnings.catch_warnings(),
    ):
        warnings.simplefilter("ignore")
        try:
            code = main(["simulate", "planar-2r", *argv])
        except SystemExit as e:  # argparse's --help
            code = e.code
    assert code in (0, 1, 2)
    if code == 2:
        assert err.getvalue().startswith("armkit: error: ") and "Traceback" not in err.getvalue()


# ------------------------------------------------------------ a run that ends early (issue 21)
def test_a_run_that_ends_at_a_joint_limit_warns_once_with_the_joint_and_the_time():
    """planar-2r released near the top stops at its joint limit at 1.04 s of 3 s: the call
    says so (a StoppedEarlyWarning, a UserWarning), once, with the joint and the time."""
    robot = armkit.load("planar-2r")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        tr = armkit.simulate(robot, [np.pi / 2 - 0.1, 0], duration=3)
    assert tr.status == ("joint limit",) and 1.0 < tr.t[-1] < 1.1
    assert [w.category for w in caught] == [armkit.StoppedEarlyWarning]
    assert issubclass(armkit.StoppedEarlyWarning, UserWarning)
    text = str(caught[0].message)
    event = tr.events[0]
    assert f"stopped at t = {tr.t[-1]:.6g} s" in text and "before the duration of 3 s" in text
    assert f"joint {event.joint} at its {event.side} limit" in text and "'clamp'" in text
    assert caught[0].filename == __file__  # it points at the call
    # a batch: one warning for the call; none for a run that completes or is clamped
    Q0 = np.array([[np.pi / 2 - 0.1, 0], [0.3, 0.2], [np.pi / 2 - 0.2, 0]])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        batch = armkit.simulate(robot, Q0, duration=3, method="rk4")
        armkit.simulate(robot, [0.3, 0.2], duration=0.5)
        armkit.simulate(robot, [np.pi / 2 - 0.1, 0], duration=3, method="rk4",
                        joint_limits="clamp")  # fmt: skip
    stopped = sum(s == "joint limit" for s in batch.status)
    assert stopped >= 2 and [w.category for w in caught] == [armkit.StoppedEarlyWarning]
    assert f"{stopped} of 3 runs stopped early" in str(caught[0].message)


def test_the_command_line_says_on_stderr_that_a_run_ended_early():
    from clirun import run

    proc = run("simulate", "planar-2r", "--q0", "1.4707963267948966,0", "--duration", "3")
    tr = armkit.simulate(armkit.load("planar-2r"), [np.pi / 2 - 0.1, 0], duration=3)
    line = [s for s in proc.stderr.splitlines() if s.startswith("armkit: warning: ")]
    assert len(line) == 1 and f"the run stopped at t = {tr.t[-1]:.6g} s" in line[0]
    assert "before --duration 3" in line[0] and "--limits clamp" in line[0]
    assert proc.returncode == 0 and "stopped at t = " in proc.stdout
    quiet = run("simulate", "planar-2r", "--q0", "0.3,0.2", "--duration", "0.2")
    assert quiet.stderr == ""


# ----------------------------------------------------------------- a first compile (issue 21)
def test_a_first_compile_is_announced_and_a_long_run_is_not(monkeypatch):
    """The kernels a call needs are compiled (or loaded) first, on no work, inside
    ``_dispatch.announce``: a compile of more than ANNOUNCE_AFTER says so on stderr, once
    per process; the run itself, however long, says nothing. The compile is a stub here
    (the kernel's first call sleeps): a real one with an empty cache takes a minute, too
    long for the suite."""
    import time

    from armkit import _dispatch
    from armkit._kernels import integrate
    from armkit.simulation import runners

    real = integrate.run
    calls = []

    def slow_first(*args):
        calls.append(args[8])  # `until`: 0 for the compile on no work
        time.sleep(0.5 if len(calls) == 1 else 0.0)
        return real(*args)

    def slow_steps(*args):
        time.sleep(0.5 if args[8] > 0 else 0.0)
        return real(*args)

    monkeypatch.delenv("ARMKIT_QUIET", raising=False)
    monkeypatch.setattr(_dispatch, "ANNOUNCE_AFTER", 0.1)
    for stub, announced in ((slow_first, True), (slow_steps, False)):
        monkeypatch.setattr(_dispatch, "_compiled", set())
        monkeypatch.setattr(runners, "PREPARED", set())  # as in a fresh process
        monkeypatch.setattr(integrate, "run", stub)
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            sim(duration=0.05)
            sim(duration=0.05)  # compiled now: silent
        text = err.getvalue()
        assert ("armkit: compiling simulate (rk4)" in text) == announced, text
        assert ("armkit: simulate (rk4) ready after" in text) == announced, text
        assert text.count("compiling") <= 1
    assert calls[0] == 0
