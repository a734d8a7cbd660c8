"""``armkit simulate``, as a user runs it (clirun.run)."""

from __future__ import annotations

import json

import numpy as np

import armkit
from clirun import assert_user_error, run


def test_text_json_and_csv(tmp_path):
    out = run("simulate", "planar-2r", "--q0", "0.3,0.9", "--duration", "0.5", "--method", "rk4",
              "--limits", "ignore", "--csv", str(tmp_path / "run.csv")).stdout  # fmt: skip
    assert "planar-2r: rk4 (dt = 0.001 s), 501 samples, 500 steps" in out
    assert "completed: 0.5 s" in out and "energy drift (passive run)" in out and ": ok" in out
    tr = armkit.simulate(armkit.load("planar-2r"), [0.3, 0.9], duration=0.5, method="rk4",
                         joint_limits="ignore")  # fmt: skip
    data = np.loadtxt(tmp_path / "run.csv", delimiter=",", skiprows=1)
    assert np.array_equal(data[:, 1:3], tr.q)
    js = json.loads(run("simulate", "planar-2r", "--q0", "0.3,0.9", "--duration", "0.5",
                        "--method", "rk4", "--limits", "ignore", "--json").stdout)  # fmt: skip
    assert js["status"] == "completed" and js["t"] == 0.5 and js["energy_balance"]["ok"]
    assert np.allclose(js["q"], tr.q[-1], rtol=0, atol=1e-15)


def test_expressions_and_controllers():
    js = json.loads(run("simulate", "planar-2r", "--q0", "0.3,0.9", "--duration", "0.3",
                        "--tau", "2*sin(3*t) - 0.5*qd1, -q2", "--limits", "ignore",
                        "--json").stdout)  # fmt: skip
    robot = armkit.load("planar-2r")

    def tau(t, q, qd):
        return np.array([2 * np.sin(3 * t) - 0.5 * qd[0], -q[1]])

    tr = armkit.simulate(robot, [0.3, 0.9], duration=0.3, joint_limits="ignore", tau=tau)
    assert np.allclose(js["q"], tr.q[-1], rtol=0, atol=1e-12) and js["work"] != 0
    js = json.loads(run("simulate", "puma560", "--q0=0,0.78,-3.14,0,0.78,0", "--duration", "1",
                        "--method", "rk4", "--controller", "pd-gravity", "--target",
                        "0.2,0.9,-3,0,0.8,0", "--kp", "400", "--kd", "60",
                        "--json").stdout)  # fmt: skip
    assert js["status"] == "completed"
    puma, q_d = armkit.load("puma560"), [0.2, 0.9, -3, 0, 0.8, 0]
    ctrl = armkit.PDGravity(kp=400, kd=60, target=q_d)
    tr = armkit.simulate(puma, [0, 0.78, -3.14, 0, 0.78, 0], duration=1, method="rk4", tau=ctrl)
    assert np.allclose(js["q"], tr.q[-1], rtol=0, atol=1e-12)
    # Coulomb friction (26 N m at joint 1) holds it off the set point by about coulomb / kp
    assert 0.01 < abs(js["q"][0] - 0.2) < 26.0 / 400


def test_pictures_and_animation(tmp_path):
    run("simulate", "planar-2r", "--q0", "0.3,0.9", "--duration", "0.2", "--method", "rk4",
        "--out", str(tmp_path / "swing.png"))  # fmt: skip
    assert (tmp_path / "swing.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = run("simulate", "planar-2r", "--q0", "0.3,0.9", "--duration", "0.2", "--method", "rk4",
              "--out", str(tmp_path / "swing.gif")).stdout  # fmt: skip
    assert (tmp_path / "swing.gif").read_bytes()[:6] == b"GIF89a" and "animation written" in out


def test_mistakes_are_one_line_and_exit_2():
    cases = [
        (["--q0", "0,0", "--duration", "-1"], "--duration must be a number > 0"),
        (["--q0", "0", "--duration", "1"], "--q0 needs 2 values"),
        (["--q0", "0,0", "--duration", "1", "--tau", "1,2,3"], "--tau needs 2 torques"),
        (["--q0", "0,0", "--duration", "1", "--tau", "__import__('os'), 0"], "is not allowed"),
        (["--q0", "0,0", "--duration", "1", "--tau", "sin t, 0"], "not an arithmetic expression"),
        (["--q0", "0,0", "--duration", "1", "--controller", "pd"], "needs --target"),
        (["--q0", "0,0", "--duration", "1", "--kp", "3"], "--kp goes with --controller"),
        (["--q0", "0,0", "--duration", "0.1", "--dt", "1"], "--dt 1 is longer than --duration"),
        (["--q0", "0,0", "--duration", "1", "--method", "euler"], "invalid choice"),
        (["--q0", "9,0", "--duration", "1"], "outside joint 1's limits"),
        (["--q0", "0,0", "--duration", "1", "--out", "x.bmp"], "x.bmp"),
    ]
    for argv, fragment in cases:
        proc = run("simulate", "planar-2r", *argv, check=False)
        assert proc.returncode == 2, (argv, proc.stderr)
        assert_user_error(proc, fragment)


def test_a_run_that_blows_up_exits_1_and_says_why():
    proc = run("simulate", "planar-2r", "--q0", "0,0", "--duration", "1", "--method", "rk4",
               "--dt", "0.02", "--controller", "pd", "--target", "0.5,0.5", "--kp", "3000",
               "--kd", "0", "--limits", "ignore", check=False)  # fmt: skip
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert "blew up between t = 0.04 and 0.06 s" in proc.stdout
