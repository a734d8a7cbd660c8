"""Issue 11, item by item: textbook and published inertias (against Pinocchio), the default
convention, IK on robots without limits and for a point of a link, the singularity report
of a short arm, what the answers say, Ctrl-C, and robots tampered with."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import armkit
from armkit import FileFormatError, InputError, ModelError, PhysicallyImplausibleWarning
from armkit.cli import main
from armkit.interop import to_pinocchio
from armkit.transforms import transl

PUBLISHED = Path(__file__).parent / "data" / "published"

#: The links whose published inertia breaks the triangle inequality.
IMPLAUSIBLE = {
    "rtb_puma560.yaml": [(1, "link1", "0, 0, 0.35"), (3, "link3", "0.0125, 0.066, 0.086")],
    "rtb_stanford.yaml": [(5, "link5", "0, 0.0004, 0.003")],
    "textbook_planar_2r.yaml": [(1, "upper", "0, 0, 0.2"), (2, "fore", "0, 0, 0.05")],
}
MODELS = [*armkit.robots.names(), *IMPLAUSIBLE]


def load_model(name: str) -> tuple[armkit.Robot, list[warnings.WarningMessage]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # an object another test left open may be collected here and warn; it is not load's
        warnings.simplefilter("ignore", ResourceWarning)
        robot = armkit.load(PUBLISHED / name if name.endswith(".yaml") else name)
    return robot, list(caught)


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-12))


@pytest.mark.parametrize("name", MODELS)
def test_every_model_loads_and_its_dynamics_equal_pinocchios(name):
    """Item 9: the 8 built-in robots, the Robotics Toolbox's PUMA 560 and Stanford arm and a
    textbook arm load (with a PhysicallyImplausibleWarning exactly where a tensor breaks
    the triangle inequality, naming the link and its moments), and D, C, g, tau (RNEA, with
    armature, without friction) and qdd (ABA) equal Pinocchio's to 1e-9."""
    robot, caught = load_model(name)
    expected = IMPLAUSIBLE.get(name, [])
    assert len(caught) == len(expected), [str(w.message) for w in caught]
    for w, (i, link, moments) in zip(caught, expected, strict=True):
        assert w.category is PhysicallyImplausibleWarning
        text = str(w.message)
        assert f"link {i} ('{link}'): inertia is not that of a real body" in text
        assert f"principal moments {moments} break the triangle inequality" in text
        assert (
            "warnings.filterwarnings('ignore', category=armkit.PhysicallyImplausibleWarning)"
            in text
        )
        assert Path(w.filename).name == "test_reliability.py"  # the user's line, not armkit's
    if not robot.has_inertia:
        return
    pm = to_pinocchio(robot)
    model, data = pm.model, pm.data
    rng = np.random.default_rng(7)
    for q in robot.random_q(4, seed=11):
        qd, qdd = rng.normal(size=robot.n), rng.normal(size=robot.n)
        M = pin.crba(model, data, q).copy()
        assert rel_err(armkit.mass_matrix(robot, q), np.triu(M) + np.triu(M, 1).T) < 1e-9
        assert (
            rel_err(
                armkit.coriolis_matrix(robot, q, qd), pin.computeCoriolisMatrix(model, data, q, qd)
            )
            < 1e-9
        )
        assert (
            rel_err(armkit.gravity_torques(robot, q), pin.computeGeneralizedGravity(model, data, q))
            < 1e-9
        )
        tau = armkit.inverse_dynamics(robot, q, qd, qdd, friction=False)
        assert rel_err(tau, pin.rnea(model, data, q, qd, qdd)) < 1e-9
        qdd_fd = armkit.forward_dynamics(robot, q, qd, tau + 1.0, friction=False)
        assert rel_err(qdd_fd, pin.aba(model, data, q, qd, tau + 1.0)) < 1e-9


@pytest.mark.parametrize("name", list(IMPLAUSIBLE))
def test_strict_loading_refuses_what_no_body_has(name, tmp_path):
    i, link, _ = IMPLAUSIBLE[name][0]
    words = rf"link {i} \('{link}'\): inertia is not that of a real body.*strict mode refuses it"
    with pytest.raises(FileFormatError, match=words):
        armkit.load(PUBLISHED / name, strict=True)
    strict = tmp_path / name
    strict.write_text("strict: true\n" + (PUBLISHED / name).read_text())
    with pytest.raises(FileFormatError, match=words):
        armkit.load(strict)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PhysicallyImplausibleWarning)  # Python's own way
        with pytest.raises(PhysicallyImplausibleWarning):
            armkit.load(PUBLISHED / name)


def test_the_textbook_arm_is_spongs_closed_form():
    """The planar elbow arm given as a textbook gives it (moments about z only): Spong's D
    and g (Sec. 6.4) with I1 = 0.2, I2 = 0.05."""
    robot, _ = load_model("textbook_planar_2r.yaml")
    m1, m2, l1, lc1, lc2, I1, I2, g = 2.0, 1.0, 1.0, 0.5, 0.4, 0.2, 0.05, 9.81
    for q1, q2 in [(0.3, 0.7), (-1.0, 2.0), (0.0, 0.0)]:
        c2 = np.cos(q2)
        d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2
        d12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
        d22 = m2 * lc2**2 + I2
        D = armkit.mass_matrix(robot, [q1, q2])
        np.testing.assert_allclose(D, [[d11, d12], [d12, d22]], rtol=1e-12, atol=1e-14)
        g1 = (m1 * lc1 + m2 * l1) * g * np.cos(q1) + m2 * lc2 * g * np.cos(q1 + q2)
        g2 = m2 * lc2 * g * np.cos(q1 + q2)
        np.testing.assert_allclose(armkit.gravity_torques(robot, [q1, q2]), [g1, g2], rtol=1e-12)


def test_inertia_by_name_and_what_stays_an_error():
    head = "convention: standard\nlinks:\n  - {joint: revolute, mass: 1, inertia: "
    with pytest.warns(PhysicallyImplausibleWarning):
        robot = armkit.loads(head + "{zz: 0.35}}\n")
    np.testing.assert_array_equal(robot.links[0].inertia, np.diag([0, 0, 0.35]))
    robot = armkit.loads(head + "{ixx: 0.2, iyy: 0.2, izz: 0.3, IXY: 0.01, yz: -0.02}}\n")
    np.testing.assert_array_equal(
        robot.links[0].inertia, [[0.2, 0.01, 0], [0.01, 0.2, -0.02], [0, -0.02, 0.3]]
    )
    for value, words in [
        ("{qq: 1}", "unknown entry 'qq'"),
        ("{zz: -0.1}", "positive semi-definite"),
        ("[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]", "symmetric"),
        ("[0.1, .nan, 0.1]", "expected a finite number"),
        ("{zz: inf}", "expected a finite number"),
    ]:
        with pytest.raises(FileFormatError, match=re.escape(words)):
            armkit.loads(head + value + "}\n")
    # the API: a Link may be given three moments or named entries, and warns in a Robot
    link = armkit.Link(mass=1.0, inertia={"zz": 0.35}, name="waist")
    with pytest.warns(PhysicallyImplausibleWarning, match=r"link 1 \('waist'\).*0, 0, 0.35") as w:
        armkit.Robot((link,), "standard")
    assert Path(w[0].filename).name == "test_reliability.py"
    for bad in (np.diag([-1.0, 1, 1]), [[1, 2, 0], [0, 1, 0], [0, 0, 1]], [np.nan, 1, 1]):
        with pytest.raises(ModelError):
            armkit.Robot((armkit.Link(mass=1.0, inertia=bad),), "standard")


def test_a_robot_file_without_a_convention_is_standard_and_info_says_so(tmp_path, capsys):
    """Item 10."""
    path = tmp_path / "arm.yaml"
    path.write_text(
        "links:\n  - {joint: revolute, a: 1, alpha: pi/2}\n  - {joint: revolute, a: 1}\n"
    )
    robot = armkit.load(path)
    assert robot.convention == "standard"
    table = armkit.Robot.from_dh(robot.links, convention="standard")
    np.testing.assert_array_equal(armkit.fk(robot, [0.3, 0.4]), armkit.fk(table, [0.3, 0.4]))
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "convention: standard DH (the notes, Spong: joint i about z_{i-1}" in out
    assert "(the file gives no convention: standard DH, the default)" in out
    assert main(["info", "puma560"]) == 0
    assert "the file gives no convention" not in capsys.readouterr().out


def test_info_in_degrees_shows_the_table_in_degrees(capsys):
    """Item 7: ``info --deg`` printed the DH table in radians and the limits in degrees."""
    assert main(["info", "puma560", "--deg"]) == 0
    out = capsys.readouterr().out
    assert "alpha_i (deg)" in out and "[-160, 160]" in out and "1.5708" not in out
    waist = next(line for line in out.splitlines() if line.strip().startswith("1  waist"))
    assert waist.split()[6] == "90"  # alpha_1, the column after theta, d and a


def test_ik_without_limits_is_quiet_and_solves():
    """Item 11: no "invalid value encountered" from the middle of an infinite range."""
    base = armkit.load("planar-3r")
    free = base.replace(links=tuple(lk.replace(qlim=None) for lk in base.links))
    target = armkit.fk(free, [0.3, -0.4, 0.5])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = armkit.ik(free, target, rows="x,y,wz")
        g = armkit.joint_limit_gradient(free, [0.3, 0.2, 0.1])
    assert res.success and res.error < 1e-10
    np.testing.assert_array_equal(g, 0.0)


def test_ik_for_a_point_of_a_link():
    """Item 11, the tee-ball problem: put the middle of link 3 of a 3R arm at a point (only
    joints 1..3 move it; the others keep q0); and a point of the PUMA's link 3."""
    arm = armkit.Robot.from_dh(
        [{"joint": "revolute", "a": 1.0}] * 3 + [{"joint": "revolute", "a": 0.5}],
        convention="standard",
        name="4r",
    )
    middle = [-0.5, 0.0, 0.0]  # frame {3} is at the end of link 3, x along it
    goal = np.array([1.2, 1.1, 0.0])
    q0 = np.array([0.1, 0.2, 0.3, 0.7])
    res = armkit.ik(arm, transl(*goal), link=3, point=middle, rows="x,y", q0=q0)
    assert res.success and res.q.shape == (4,) and res.q[3] == 0.7
    reached = armkit.fk_all(arm, res.q)[3] @ np.array([*middle, 1.0])
    np.testing.assert_allclose(reached[:3], goal, atol=1e-9)
    puma = armkit.load("puma560")
    q_true = np.array([0.2, 0.5, -1.0, 0.3, 0.4, 0.5])
    point = [0.0, 0.0, 0.1]
    T_goal = armkit.fk_all(puma, q_true)[3] @ transl(*point)
    res = armkit.ik(puma, T_goal, link="elbow", point=point, rows="position")
    assert res.success
    np.testing.assert_allclose(
        (armkit.fk_all(puma, res.q)[3] @ transl(*point))[:3, 3], T_goal[:3, 3], atol=1e-9
    )
    mid = puma.qlim.mean(axis=1)
    np.testing.assert_allclose(res.q[3:], mid[3:])  # untouched: the middle of their ranges
    batch = armkit.ik(puma, np.stack([T_goal, T_goal]), link=3, point=point, rows="position")
    assert batch.q.shape == (2, 6) and batch.success.all()
    with pytest.raises(InputError, match="link 0 is the base frame"):
        armkit.ik(puma, T_goal, link=0)


def test_the_singularity_report_of_a_short_arm_says_what_it_judged():
    """Item 12: a 3-joint arm stretched out: J (6 x 3) has rank 3, but J_v is singular; the
    text shows both parts and says which rows were judged."""
    arm = armkit.Robot.from_dh(
        [
            {"joint": "revolute", "alpha": np.pi / 2},
            {"joint": "revolute", "a": 1.0},
            {"joint": "revolute", "a": 1.0},
        ],
        convention="standard",
        name="elbow",
    )
    rep = armkit.singularity(arm, [0.2, 0.4, 0.0])  # q3 = 0: the elbow straight
    text = rep.explain()
    assert text.startswith("rank 3 of 3 (not singular)")
    assert rep.linear.rank == 2 and rep.linear.is_singular
    assert "with 3 joints the arm moves in at most 3 of the 6 task directions" in text
    assert 'singularity(robot, q, rows="position")' in text
    assert "J_v (linear rows vx, vy, vz):\n  rank 2 of 3 (SINGULAR)" in text
    assert "J_w (angular rows wx, wy, wz):" in text and str(rep) == text
    assert armkit.singularity(arm, [0.2, 0.4, 0.0], rows="position").is_singular
    six = armkit.singularity(armkit.load("puma560"), np.zeros(6)).explain()
    assert "J_v (linear rows" in six and "task directions, so rank" not in six


def test_explanations_and_summaries():
    """Item 13: ill-conditioning is said; a solution prints its explanation once; a path
    scan prints a summary; Link.replace(mass=None) clears com and inertia."""
    sol = armkit.solve_velocity(np.diag([1, 1, 1, 1, 1, 1e-7]), np.ones(6))
    assert sol.method == "inverse" and sol.condition == pytest.approx(1e7)
    assert "ill-conditioned (condition number 1e+07)" in sol.explain()
    assert "ill-conditioned" not in armkit.solve_velocity(np.eye(6), np.ones(6)).explain()
    text = str(sol)
    assert text.count(sol.explain()) == 1 and text.count("J is square") == 1
    assert len(repr(sol)) < 300 and "singular_values" not in repr(sol)
    puma = armkit.load("puma560")
    q = np.array([0.0, 0.8, -2.0, 0.0, 0.6, 0.0])
    scan = armkit.nearest_singularity(puma, np.linspace(q, q * [1, 1, 1, 1, -1, 1], 21))
    assert scan.singular and abs(scan.t - 10) < 1e-3
    summary = str(scan)
    assert summary.startswith("21 path points: the nearest singularity is at")
    assert "passes through a singularity" in summary and len(summary) < 500
    assert "array(" not in repr(scan) and len(repr(scan)) < 200
    link = puma.links[1].replace(mass=None)
    assert link.mass is None and not link.com.any() and not link.inertia.any()
    assert not puma.replace(links=(puma.links[0], link, *puma.links[2:])).has_inertia


def test_the_issues_tracebacks_are_errors_now():
    """Item 6: each of the issue's tracebacks is an ArmkitError that says what was wrong."""
    puma = armkit.load("puma560")
    q = np.zeros(6)
    cases = [
        (lambda: armkit.fk(puma, [10**400] * 6), "too large for a float64"),
        (lambda: armkit.payload_torques(puma, q, "abc"), "mass must be a finite number"),
        (lambda: armkit.force_ellipsoid(puma, q, rows="wx"), None),
        (lambda: armkit.solve_velocity(np.eye(6), np.zeros(6), damping="x"), "damping must be"),
        (lambda: armkit.null_space(np.zeros((0, 6, 6))), "empty stack"),
        (lambda: armkit.ik(puma, np.eye(4), seed="abc"), "seed must be"),
        (lambda: armkit.jacobian_of(3, q), "f must be a function"),
        (lambda: armkit.Wrench([1, 0, 0]).equivalent(5), "compares two Wrench"),
        (lambda: armkit.Link(a="abc"), "a must be a number"),
        (lambda: armkit.Link(com=[1, 2]), "com must have shape (3,)"),
        (lambda: armkit.Robot((armkit.Link(),), "standard", gravity="down"), "gravity must be"),
        (lambda: puma.random_q(-1), "size must be an integer >= 0"),
        (lambda: armkit.load(None), "give a built-in robot's name"),
        (lambda: armkit.loads(5), "text must be the text of a robot file"),
        (lambda: armkit.dumps(None), "dumps needs an armkit.Robot"),
        (lambda: armkit.fk("puma560", q), "use armkit.load('puma560')"),
        (lambda: armkit.jacobian_numeric(puma, q, step=-1), "step must be"),
        (lambda: armkit.jacobian_numeric(puma, q, step=0), "step must be"),
        (lambda: armkit.pose_error(2 * np.eye(4), np.eye(4)), "must be a rigid transform"),
        (
            lambda: armkit.inverse_dynamics(puma, q, q, q, friction="no"),
            "friction must be True or False",
        ),
        (
            lambda: armkit.joint_torques(puma, q, np.ones(6), applied="no"),
            "applied must be True or False",
        ),
        (lambda: armkit.payload_torques(puma, q, True), "mass must be a finite number"),
        (lambda: armkit.fk(puma, np.zeros(6, dtype="datetime64[s]")), "dates"),
        (lambda: armkit.fk(puma, np.ma.masked_array(q, mask=[1, 0, 0, 0, 0, 0])), "masked"),
        (lambda: armkit.fk(puma, q + 1j), "complex"),
        (lambda: armkit.inverse_dynamics(puma, q, q + 1e200, q), "beyond float64's range"),
        (lambda: armkit.joint_torques(puma, q, np.full(6, 1.7e308)), "beyond float64's range"),
    ]
    for f, words in cases:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                out = f()
            except armkit.ArmkitError as e:
                assert words is None or words in str(e), (words, str(e))
                continue
        assert words is None, (words, out)  # rows="wx" is a valid selection now


def test_scale_does_not_change_the_flags():
    """Item 5, the issue's cases."""
    panda = armkit.load("panda")
    q = panda.random_q(seed=1)
    ref = armkit.wrench_from_torques(panda, q, np.ones(7))
    big = armkit.wrench_from_torques(panda, q, 1e154 * np.ones(7))
    assert big.exact == ref.exact is False and big.residual == pytest.approx(1e154 * ref.residual)
    sol = armkit.solve_velocity(1e-320 * np.eye(6), np.zeros(6))
    assert sol.method == "inverse" and sol.exact and not sol.qdot.any()
    sol = armkit.joint_velocity(armkit.load("planar-2r"), [0.3, 0.4], [1e300, 1e300], rows="x,y")
    assert sol.exact and np.isfinite(sol.residual) and np.all(np.isfinite(sol.qdot))
    with pytest.raises(InputError, match="beyond float64's range"):
        armkit.solve_velocity(1e-300 * np.eye(6), 1e300 * np.ones(6))


def test_byte_swapped_arrays_give_the_right_numbers():
    """A big-endian float64 array passed the C caller's type check and was read as other
    numbers (a wrong answer without a word); now it takes the general path."""
    puma = armkit.load("puma560")
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    for f in (armkit.fk, armkit.jacobian, armkit.mass_matrix, armkit.gravity_torques):
        np.testing.assert_array_equal(f(puma, q.astype(">f8")), f(puma, q))
    np.testing.assert_array_equal(
        armkit.inverse_dynamics(puma, q, q.astype(">f8"), q), armkit.inverse_dynamics(puma, q, q, q)
    )


# ----------------------------------------------------------------------------- Ctrl-C
INTERRUPTED = textwrap.dedent(
    """
    import signal, sys, time, numpy as np, armkit
    # As at a terminal: a runner started in the background (`make test &`) passes SIGINT
    # on ignored, and Python then installs no KeyboardInterrupt handler.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    which = sys.argv[1]
    r = armkit.load("puma560")
    if which == "batch":  # 1e7 configurations, call after call
        Q = np.zeros((10_000_000, 6))
        f = lambda: armkit.potential_energy(r, Q)
    elif which == "ik batch":  # 2e5 targets; the first reachable, the rest not (slow)
        Q = r.random_q(200_000, seed=1)
        T = armkit.fk(r, Q)
        T[64:, 0, 3] += 5.0
        f = lambda: armkit.ik(r, T)
    else:  # one target, 200,000 restarts
        T = armkit.fk(r, r.random_q(seed=1))
        T[0, 3] += 5.0
        f = lambda: armkit.ik(r, T, restarts=200_000)
    if which == "batch":
        armkit.potential_energy(r, Q[:1000])  # compile (or load) the kernel
    else:
        armkit.ik(r, T.reshape(-1, 4, 4)[:40])
    print("ready", flush=True)
    try:
        while True:
            f()
            if which != "batch":
                print("finished", flush=True)
                break
    except KeyboardInterrupt:
        print(repr(time.monotonic()), flush=True)
    """
)


@pytest.mark.parametrize("which", ["batch", "ik batch", "ik restarts"])
def test_ctrl_c_is_noticed_within_half_a_second(which):
    """Item 8: SIGINT during a 1e7-configuration batch, a 2e5-target IK batch (most targets
    out of reach, so the chunks cannot be sized from the first rows' time) and one IK call
    of 200,000 restarts raises KeyboardInterrupt within 0.5 s (measured in the process,
    from the signal to the handler; the clocks are the same monotonic clock)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", INTERRUPTED, which],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout.readline().strip() == "ready", proc.stderr.read()
        time.sleep(0.6)  # well inside the work: a batch call takes 0.3-1 s, an IK one seconds
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert "finished" not in out, "the work ended before the signal: make it longer"
    caught = float(out.strip().splitlines()[-1])
    assert caught - sent < 0.5, (which, caught - sent, err[-500:])


# ------------------------------------------------------------------ tampered robots
TAMPER = textwrap.dedent(
    """
    import numpy as np, armkit
    rng = np.random.default_rng(0)
    base = armkit.load("puma560")
    q = np.zeros(6)
    calls = [
        lambda r: armkit.fk(r, q), lambda r: armkit.jacobian(r, q), lambda r: armkit.fk_all(r, q),
        lambda r: armkit.mass_matrix(r, q), lambda r: armkit.christoffel(r, q),
        lambda r: armkit.coriolis_matrix(r, q, q), lambda r: armkit.inverse_dynamics(r, q, q, q),
        lambda r: armkit.forward_dynamics(r, q, q, q), lambda r: armkit.gravity_torques(r, q),
        lambda r: armkit.joint_torques(r, q, np.ones(6)), lambda r: armkit.kinetic_energy(r, q, q),
        lambda r: armkit.potential_energy(r, q), lambda r: armkit.ik(r, np.eye(4), restarts=1),
        lambda r: armkit.fk(r, np.zeros((40, 6))), lambda r: armkit.jacobian(r, q, link=3),
    ]
    done = 0
    for trial in range(40):
        robot = armkit.load("puma560")
        P = robot.packed
        P.setflags(write=True)
        for _ in range(1 + trial % 4):
            i, j = rng.integers(P.shape[0]), rng.integers(P.shape[1])
            P[i, j] = rng.choice([1e6, -1e6, np.nan, np.inf, 0.0, 7.0, -1.0, 1e308, 3.5])
        P.setflags(write=False)  # as it was: the kernels compiled for it (not a new type)
        for f in calls:
            try:
                f(robot)
            except Exception:
                pass
            done += 1
    print("survived", done)
    """
)


def test_a_robot_tampered_with_cannot_crash_the_interpreter():
    """Item 2: writing garbage into a robot's packed array (made writable on purpose) makes
    calls fail or return, and never crashes the process (run in a subprocess)."""
    proc = subprocess.run(
        [sys.executable, "-c", TAMPER], capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])
    assert proc.stdout.strip() == "survived 600"


def test_not_a_robot_is_refused_before_anything_reads_it():
    """Item 2: anything but a Robot is refused first, whatever it looks like."""

    class Fake:
        packed = armkit.load("puma560").packed
        n = 6

    for thing in (Fake(), armkit.load("puma560").packed, "puma560", None, {"n": 6}):
        for f in (armkit.fk, armkit.jacobian, armkit.mass_matrix, armkit.gravity_torques):
            with pytest.raises(InputError, match=r"robot must be an armkit\.Robot"):
                f(thing, np.zeros(6))


def test_a_large_batch_names_the_configuration_that_overflows():
    """Item 4 in batches: every chunk's results are checked, so one row of 20,000 whose
    prismatic joint is at 1e200, or a robot with a link of 1.7e308 kg, is an InputError
    that names where, never NaN among the numbers."""
    stanford = armkit.load("stanford")
    Q = stanford.random_q((4, 5000), seed=2)
    Q[3, 1234, 2] = 1e200  # joint 3 is prismatic: fk finite (1e200 m), m d^2 not
    T = armkit.fk(stanford, Q)
    assert np.all(np.isfinite(T)) and np.abs(T[3, 1234, :3, 3]).max() > 1e199
    where = r"at configuration \(3, 1234\).*\|q\| up to 1e\+200"
    for f in (armkit.mass_matrix, armkit.christoffel):
        with pytest.raises(InputError, match=where):
            f(stanford, Q)
    with pytest.raises(InputError, match=where):
        armkit.kinetic_energy(stanford, Q, np.ones(6))
    Q[3, 1234, 2] = 0.5
    for f in (armkit.fk, armkit.jacobian, armkit.mass_matrix):
        assert np.all(np.isfinite(f(stanford, Q)))
    links = list(stanford.links)
    links[2] = links[2].replace(mass=1.7e308)  # its centre of mass 6.4 m out: m r^2 overflows
    heavy = stanford.replace(links=tuple(links))
    with pytest.raises(InputError, match="beyond float64's range"):
        armkit.mass_matrix(heavy, stanford.random_q(20_000, seed=3))
    with pytest.raises(InputError, match="beyond float64's range"):
        armkit.forward_dynamics(stanford, [0, 0, 1e200, 0, 0, 0], np.zeros(6), np.zeros(6))
