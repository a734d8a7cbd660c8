"""Base parameters (armkit.base_parameters) and identification from data (armkit.identify):
counts against Pinocchio's regressor, a planar 2R worked by hand, noise-free recovery,
the physically consistent set, and the data's checks."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armkit
from armkit import FileFormatError, InputError
from conftest import make_robot
from pin_dh import build


def pin_rank(robot: armkit.Robot, count: int = 60, seed: int = 9) -> int:
    """The rank of Pinocchio's joint-torque regressor stacked over random states."""
    model, data, _, _ = build(robot)
    rng = np.random.default_rng(seed)
    q = robot.random_q(count, seed=rng)
    qd, qdd = rng.normal(size=q.shape), rng.normal(size=q.shape)
    Y = np.vstack([pin.computeJointTorqueRegressor(model, data, q[b], qd[b], qdd[b]).copy()
                   for b in range(count)])  # fmt: skip
    s = np.linalg.svd(Y, compute_uv=False)
    return int((s > s[0] * max(Y.shape) * np.finfo(float).eps).sum())


@pytest.mark.parametrize("name", ["puma560", "stanford", "panda", "random-standard"])
def test_the_count_is_the_rank_of_pinocchios_regressor(name):
    robot = make_robot(name)
    base = armkit.base_parameters(robot)
    assert base.count == pin_rank(robot)
    assert base.gap > 1e6  # the count is not a matter of the tolerance
    assert base.matrix.shape == (base.count, 10 * robot.n)


def test_the_puma_has_its_published_count():
    """36 base inertial parameters (Khalil and Dombre, Modeling, Identification and Control
    of Robots, 2002, for the PUMA 560's geometry), + 2 friction parameters per joint; the
    armature of joint 1 (a fixed axis) joins the inertia about that axis, and so does joint
    2's (perpendicular to joint 1: Khalil's rule), the other four are base parameters."""
    puma = armkit.load("puma560")
    assert armkit.base_parameters(puma).count == 36
    assert armkit.base_parameters(puma, friction=True).count == 48
    base = armkit.base_parameters(puma, friction=True, armature=True)
    assert base.count == 48 + 4
    assert {"Ia3", "Ia4", "Ia5", "Ia6"} < set(base.names)
    text = dict(zip(base.names, base.expressions(), strict=True))
    assert text["I1_yyR"].startswith("I1_yy + Ia1 ") and " + Ia2 " in text["I2_zzR"]


def test_standard_and_modified_forms_of_one_arm_agree():
    panda = armkit.load("panda")  # modified DH
    standard = panda.to_dh()
    assert panda.convention == "modified" and standard.convention == "standard"
    assert armkit.base_parameters(panda).count == armkit.base_parameters(standard).count


def test_the_base_regressor_gives_the_torques_at_new_states():
    robot = make_robot("random-modified")
    base = armkit.base_parameters(robot, friction=True, armature=True)
    rng = np.random.default_rng(7)
    q = robot.random_q(20, seed=rng)
    qd, qdd = rng.normal(size=q.shape), rng.normal(size=q.shape)
    Y = armkit.regressor(robot, q, qd, qdd, friction=True, armature=True)
    np.testing.assert_allclose(base.regressor(Y) @ base.matrix, Y, rtol=0,
                               atol=1e-9 * np.abs(Y).max())  # fmt: skip
    pi = armkit.inertial_parameters(robot, friction=True, armature=True)
    tau = armkit.inverse_dynamics(robot, q, qd, qdd)
    np.testing.assert_allclose(base.regressor(Y) @ base.values(pi), tau, rtol=0,
                               atol=1e-9 * np.abs(tau).max())  # fmt: skip


def planar_2r(a1: float, a2: float) -> armkit.Robot:
    return armkit.Robot.from_dh(
        [dict(a=a1, mass=1.3, com=[-a1 / 2, 0.05, 0], inertia=[0.01, 0.02, 0.03]),
         dict(a=a2, mass=0.8, com=[-a2 / 2, -0.02, 0], inertia=[0.01, 0.015, 0.02])],
        convention="standard", gravity=[0, -9.81, 0],
    )  # fmt: skip


def test_planar_2r_base_parameters_by_hand():
    """With frame {i} at link i's tip (x_i along the link) and gravity in the plane, the
    torques are those of six numbers (worked out from K and P, see
    docs/identification.md): each link's inertia about its frame's z and first moment
    (x, y), the masses regrouped into them:

        I1_zz - a1^2 (m1 + m2),  mc1_x + a1 (m1 + m2),  mc1_y,
        I2_zz - a2^2 m2,         mc2_x + a2 m2,          mc2_y
    """
    a1, a2 = 0.7, 0.4
    base = armkit.base_parameters(planar_2r(a1, a2))
    names = armkit.inertial_parameters(planar_2r(a1, a2)).names
    col = {k: i for i, k in enumerate(names)}

    def row(**coefficients):
        r = np.zeros(len(names))
        for k, v in coefficients.items():
            r[col[k]] = v
        return r

    hand = {
        "mc1_xR": row(mc1_x=1, m1=a1, m2=a1),
        "mc1_y": row(mc1_y=1),
        "I1_zzR": row(I1_zz=1, m1=-(a1**2), m2=-(a1**2)),
        "mc2_xR": row(mc2_x=1, m2=a2),
        "mc2_y": row(mc2_y=1),
        "I2_zzR": row(I2_zz=1, m2=-(a2**2)),
    }
    assert base.count == 6 and set(base.names) == set(hand)
    for name, r in zip(base.names, base.matrix, strict=True):
        np.testing.assert_allclose(r, hand[name], rtol=0, atol=1e-12)
    assert "I1_zzR = I1_zz - 0.49 m1 - 0.49 m2" in str(base)


# ------------------------------------------------------------------------ identification
def excitation(robot: armkit.Robot, count: int, seed: int = 0, duration: float = 10.0):
    """A smooth motion through many states: a few random harmonics per joint, and its
    exact derivatives."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, duration, count)
    w = 2 * np.pi * rng.uniform(0.1, 0.6, (3, robot.n))
    a, ph = rng.uniform(0.2, 0.7, (3, robot.n)), rng.uniform(0, 2 * np.pi, (3, robot.n))
    arg = t[:, None, None] * w + ph
    q = (a * np.sin(arg)).sum(axis=1)
    qd = (a * w * np.cos(arg)).sum(axis=1)
    qdd = -(a * w * w * np.sin(arg)).sum(axis=1)
    return t, q, qd, qdd


def with_friction(robot: armkit.Robot) -> armkit.Robot:
    links = [lk.replace(viscous=0.5 + 0.1 * i, coulomb=0.3 + 0.05 * i)
             for i, lk in enumerate(robot.links)]  # fmt: skip
    return robot.replace(links=tuple(links))


def test_noise_free_data_give_the_base_parameters_to_1e_8():
    robot = with_friction(armkit.load("puma560"))
    t, q, qd, qdd = excitation(robot, 3000)
    tau = armkit.inverse_dynamics(robot, q, qd, qdd)
    data = {"t": t, "q": q, "qd": qd, "qdd": qdd, "tau": tau}
    found = armkit.identify(robot, data, armature=True, physical=False)  # the PUMA's motors
    truth = found.base.values(armkit.inertial_parameters(robot, friction=True, armature=True))
    assert found.base.count == 52
    np.testing.assert_allclose(found.beta, truth, rtol=0, atol=1e-8 * np.abs(truth).max())
    assert found.residual_rms.max() < 1e-9 * np.abs(tau).max()
    np.testing.assert_allclose(found.predict(q[:50], qd[:50], qdd[:50]), tau[:50], rtol=0,
                               atol=1e-8 * np.abs(tau).max())  # fmt: skip
    assert found.cutoff is None and found.condition > 1


def noisy(robot, count=4000, seed=3, level=0.01):
    t, q, qd, qdd = excitation(robot, count, seed)
    tau = armkit.inverse_dynamics(robot, q, qd, qdd)
    rng = np.random.default_rng(seed)
    sigma = level * np.abs(tau).max(axis=0)
    return t, q, qd, qdd, tau + rng.normal(size=tau.shape) * sigma, sigma


def test_wls_and_standard_deviations_on_noisy_data():
    robot = with_friction(armkit.load("planar-2r"))
    t, q, qd, qdd, tau, sigma = noisy(robot)
    data = {"t": t, "q": q, "qd": qd, "qdd": qdd, "tau": tau}
    ols = armkit.identify(robot, data, physical=False)
    wls = armkit.identify(robot, data, method="wls", physical=False)
    truth = ols.base.values(armkit.inertial_parameters(robot, friction=True))
    for found in (ols, wls):
        # the residuals are the noise; the estimates within a few standard deviations
        np.testing.assert_allclose(found.residual_rms, sigma, rtol=0.1)
        assert np.all(np.abs(found.beta - truth) < 5 * found.std)
        assert np.all(found.std > 0)
    assert "std %" in wls.table() and "WLS on 4000 samples" in wls.table()


def test_the_physical_set_is_real_bodies_and_loads_strictly():
    robot = with_friction(armkit.load("puma560"))
    t, q, qd, qdd, tau, sigma = noisy(robot, count=3000)
    data = {"t": t, "q": q, "qd": qd, "qdd": qdd, "tau": tau}
    found = armkit.identify(robot, data, armature=True)
    identified = found.robot
    text = armkit.dumps(identified)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no implausible-inertia warning either
        again = armkit.loads(text, strict=True)
    for lk in again.links:
        assert lk.mass > 0 and lk.viscous >= 0 and lk.coulomb >= 0
        moments = np.linalg.eigvalsh(lk.inertia)
        # (the file's link 1, [0, 0.35, 0], breaks the triangle inequality: the fit puts it
        # on the boundary, to the tolerance strict loading allows)
        assert moments[0] > 0 and moments[0] + moments[1] >= moments[2] * (1 - 1e-9)
    # and it predicts the torques as the least-squares set does, within the noise
    assert np.all(found.physical_rms < sigma)
    tau_model = armkit.inverse_dynamics(identified, q, qd, qdd)
    rms = np.sqrt(np.mean((tau_model - tau) ** 2, axis=0))
    assert np.all(rms < 2 * sigma)


def test_velocities_and_accelerations_derived_from_q(tmp_path):
    robot = with_friction(armkit.load("planar-2r"))
    t, q, qd, qdd = excitation(robot, 2001, duration=20.0)  # 100 Hz
    tau = armkit.inverse_dynamics(robot, q, qd, qdd)
    path = tmp_path / "log.csv"
    header = "t,q1,q2,tau1,tau2"
    np.savetxt(path, np.column_stack([t, q, tau]), delimiter=",", header=header, comments="")
    found = armkit.identify(robot, path, physical=False, cutoff=5.0)
    assert found.cutoff == 5.0 and "low-pass at 5 Hz" in found.table()
    truth = found.base.values(armkit.inertial_parameters(robot, friction=True))
    # differentiated, not exact: within a per cent of the largest parameter
    np.testing.assert_allclose(found.beta, truth, rtol=0, atol=0.01 * np.abs(truth).max())
    default = armkit.identify(robot, {"t": t, "q": q, "tau": tau}, physical=False)
    assert default.cutoff == pytest.approx(5.0)  # a tenth of the Nyquist frequency


def test_a_trajectory_is_data():
    # viscous friction only: simulate's Coulomb friction is coulomb tanh(qd / coulomb_speed)
    # (smooth near rest), which the regressor's sign(qd) does not describe there
    planar = armkit.load("planar-2r")
    robot = planar.replace(links=tuple(lk.replace(viscous=0.4) for lk in planar.links))
    tr = armkit.simulate(robot, [0.3, -0.2], duration=2.0, method="rk4", dt=1e-3,
                         tau=lambda t, q, qd: np.array([3 * np.sin(3 * t), np.cos(5 * t)]),
                         progress=False)  # fmt: skip
    found = armkit.identify(robot, tr, physical=False)
    truth = found.base.values(armkit.inertial_parameters(robot, friction=True))
    np.testing.assert_allclose(found.beta, truth, rtol=0, atol=1e-6 * np.abs(truth).max())


def write(tmp_path, text):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    return path


def test_bad_data_names_the_row_or_column(tmp_path):
    robot = armkit.load("planar-2r")
    t, q, qd, qdd = excitation(robot, 50)
    tau = armkit.inverse_dynamics(robot, q, qd, qdd)
    good = {"t": t, "q": q, "qd": qd, "qdd": qdd, "tau": tau}
    back = t.copy()
    back[17] = back[16]
    with pytest.raises(InputError, match="t must increase; row 17"):
        armkit.identify(robot, dict(good, t=back))
    nan = q.copy()
    nan[23, 1] = np.nan
    with pytest.raises(InputError, match=r"row 23 .*column q2 is nan"):
        armkit.identify(robot, dict(good, q=nan))
    with pytest.raises(InputError, match="no tau"):
        armkit.identify(robot, {"t": t, "q": q})
    with pytest.raises(InputError, match=r"qd must have shape \(50, 2\)"):
        armkit.identify(robot, dict(good, qd=qd[:, :1]))
    with pytest.raises(InputError, match="2 samples of 2 joints give 4 equations for"):
        armkit.identify(robot, {k: v[:2] for k, v in good.items()}, friction=False)
    with pytest.raises(InputError, match="unknown key"):
        armkit.identify(robot, dict(good, torque=tau))
    with pytest.raises(InputError, match="method must be 'ols' or 'wls'"):
        armkit.identify(robot, good, method="ml")
    with pytest.raises(FileFormatError, match=r"line 1: column\(s\) \['tau2'\] missing"):
        armkit.identify(robot, write(tmp_path, "t,q1,q2,tau1\n0,0,0,0\n"))
    with pytest.raises(FileFormatError, match="line 3, column q2: 'x' is not a number"):
        armkit.identify(robot, write(tmp_path, "t,q1,q2,tau1,tau2\n0,0,0,0,0\n1,0,x,0,0\n"))
    with pytest.raises(FileFormatError, match="cannot read it"):
        armkit.identify(robot, tmp_path / "missing.csv")
    still = dict(good, q=np.zeros_like(q), qd=np.zeros_like(q), qdd=np.zeros_like(q))
    with pytest.raises(InputError, match="do not excite every base parameter"):
        armkit.identify(robot, still, friction=False)


# ------------------------------------------------------------------ excitation trajectory
def test_an_excitation_trajectory_within_the_limits_that_simulate_tracks():
    planar = with_friction(armkit.load("planar-2r"))
    robot = planar.replace(links=tuple(
        lk.replace(qlim=(-1.5, 1.2), qd_max=2.0, tau_max=30.0) for lk in planar.links
    ))  # fmt: skip
    e = armkit.excitation_trajectory(robot, duration=4.0, harmonics=3, iterations=15)
    assert e.condition <= e.start_condition and e.condition < 200
    _, q, qd, qdd = e.sampled(0.001)
    span = 0.1 * 2.7  # the margin: a tenth of each range
    assert q.min() >= -1.5 + span - 1e-6 and q.max() <= 1.2 - span + 1e-6
    assert np.abs(qd).max() <= 2.0 + 1e-6  # (checked at the design's points: nearly so)
    np.testing.assert_allclose(qd[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(qdd[0], 0.0, atol=1e-12)
    np.testing.assert_allclose([q[0], qd[0]], [q[-1], qd[-1]], atol=1e-9)  # periodic
    tau = armkit.inverse_dynamics(robot, q, qd, qdd)
    assert np.abs(tau).max() <= 30.0 * 1.05
    tr = armkit.simulate(robot, e.q0, duration=e.duration, tau=e.controller(), method="rk4",
                         dt=1e-3, progress=False)  # fmt: skip
    np.testing.assert_allclose(tr.q, e.at(tr.t)[0], rtol=0, atol=1e-4)
    found = armkit.identify(robot, tr, physical=False)
    assert found.condition < 1e4


def test_a_vertical_rpr_base_parameters_by_hand():
    """Joint 1 about the vertical z0, frame {1} at a1 from it; joint 2 slides vertically
    (frame {2} is frame {1} raised by q2); joint 3 about the vertical through o2, frame {3}
    at a3 from it; gravity down. Link 1 and 2 turn about z0 at a1 (their inertias about it
    ``I_zz + 2 a1 mc_x + a1^2 m``); link 3 is a 2R's second link on a first of length a1
    (D11 gains ``J3 + a1^2 m3 + 2 a1 (G_x cos q3 - G_y sin q3)``, ``J3 = I3_zz + 2 a3 mc3_x +
    a3^2 m3``, ``G = (mc3_x + a3 m3, mc3_y)``); joint 2 carries ``(m2 + m3) (qdd2 + g)``.
    With the columns kept (I1_zz, m2, I3_zz, mc3_x, mc3_y) the five base parameters are

        I1_zz + 2 a1 mc1_x + a1^2 m1 + I2_zz + 2 a1 mc2_x,   m2 + m3,
        I3_zz - a3^2 m3,   mc3_x + a3 m3,   mc3_y
    """
    a1, d1, a3 = 0.5, 0.3, 0.25
    robot = vertical_rpr(a1, d1, a3)
    base = armkit.base_parameters(robot)
    col = {k: i for i, k in enumerate(armkit.inertial_parameters(robot).names)}

    def row(**coefficients):
        r = np.zeros(len(col))
        for k, v in coefficients.items():
            r[col[k]] = v
        return r

    hand = {
        "I1_zzR": row(I1_zz=1, mc1_x=2 * a1, m1=a1**2, I2_zz=1, mc2_x=2 * a1),
        "m2R": row(m2=1, m3=1),
        "I3_zzR": row(I3_zz=1, m3=-(a3**2)),
        "mc3_xR": row(mc3_x=1, m3=a3),
        "mc3_y": row(mc3_y=1),
    }
    assert base.count == 5 and set(base.names) == set(hand)
    for name, r in zip(base.names, base.matrix, strict=True):
        np.testing.assert_allclose(r, hand[name], rtol=0, atol=1e-12)


def vertical_rpr(a1: float, d1: float, a3: float) -> armkit.Robot:
    rng = np.random.default_rng(2)
    inertial = [dict(mass=rng.uniform(0.5, 2), com=rng.uniform(-0.1, 0.1, 3),
                     inertia=[0.01, 0.02, 0.015]) for _ in range(3)]  # fmt: skip
    return armkit.Robot.from_dh(
        [dict(joint="revolute", a=a1, d=d1, **inertial[0]),
         dict(joint="prismatic", **inertial[1]),
         dict(joint="revolute", a=a3, **inertial[2])],
        convention="standard", name="vertical-rpr",
    )  # fmt: skip


CELLS = st.sampled_from(["0", "1.5", "-2", "nan", "inf", "", "x", "1e308", "0x10", " 3 ", "1,2"])


@settings(max_examples=30)
@given(
    header=st.lists(st.sampled_from(["t", "q1", "q2", "tau1", "tau2", "qd1", "qd2", "qdd1",
                                     "extra", "T", ""]), min_size=0, max_size=8),
    rows=st.lists(st.lists(CELLS, min_size=0, max_size=8), min_size=0, max_size=12),
)  # fmt: skip
def test_any_csv_file_is_read_or_refused_in_one_line(tmp_path_factory, header, rows):
    """Whatever a CSV file holds, identify reads it or refuses it with a one-line
    ArmkitError (never an error of csv, numpy or scipy)."""
    path = tmp_path_factory.mktemp("fuzz") / "log.csv"
    path.write_text("\n".join([",".join(header), *(",".join(r) for r in rows)]) + "\n")
    robot = armkit.load("planar-2r")
    try:
        found = armkit.identify(robot, path, physical=False, friction=False)
    except armkit.ArmkitError as e:
        assert "\n" not in str(e) and len(str(e)) < 600
        return
    assert np.all(np.isfinite(found.beta))
