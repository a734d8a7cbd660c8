"""``armkit identify DATA.csv --robot ROBOT``: the table, --json, --out, and user mistakes
as one line without a traceback."""

from __future__ import annotations

import numpy as np
import pytest

import armkit
from clirun import assert_user_error, run, run_json
from test_identify import excitation, with_friction


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    """A noise-free CSV log of a planar 2R with friction, t, q and tau only (200 Hz)."""
    robot = with_friction(armkit.load("planar-2r"))
    t, q, qd, qdd = excitation(robot, 2001, duration=10.0)
    tau = armkit.inverse_dynamics(robot, q, qd, qdd)
    path = tmp_path_factory.mktemp("log") / "log.csv"
    np.savetxt(path, np.column_stack([t, q, tau]), delimiter=",", header="t,q1,q2,tau1,tau2",
               comments="")  # fmt: skip
    return path, robot


def test_the_table_and_the_identified_robot(log, tmp_path):
    path, robot = log
    out = tmp_path / "identified.yaml"
    text = run("identify", str(path), "--robot", "planar-2r", "--friction", "--out",
               str(out)).stdout  # fmt: skip
    assert "I1_zzR" in text and "std %" in text and "residual RMS per joint" in text
    assert "low-pass at 10 Hz" in text and str(out) in text
    identified = armkit.load(out, strict=True)
    truth = armkit.inertial_parameters(robot, friction=True)
    base = armkit.base_parameters(robot, friction=True)
    got = base.values(armkit.inertial_parameters(identified, friction=True))
    np.testing.assert_allclose(got, base.values(truth), rtol=0, atol=0.02)


def test_json(log):
    path, robot = log
    data = run_json("identify", str(path), "--robot", "planar-2r", "--method", "wls",
                    "--cutoff", "8")  # fmt: skip
    assert data["method"] == "wls" and data["cutoff_hz"] == 8.0 and data["samples"] > 1700
    names = [b["name"] for b in data["base_parameters"]]
    assert len(names) == armkit.base_parameters(robot).count
    assert all(b["std"] >= 0 for b in data["base_parameters"]) and len(data["residual_rms"]) == 2


def test_user_mistakes_are_one_line(log, tmp_path):
    path, _ = log
    assert_user_error(run("identify", str(tmp_path / "none.csv"), "--robot", "planar-2r",
                          check=False), "cannot read it")  # fmt: skip
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q1,q2,tau1\n0,0,0,0\n")
    assert_user_error(run("identify", str(bad), "--robot", "planar-2r", check=False),
                      "column(s) ['tau2'] missing")  # fmt: skip
    assert_user_error(run("identify", str(path), "--robot", "puma560", check=False),
                      "column(s)")  # fmt: skip
    assert_user_error(run("identify", str(path), "--robot", "nowhere", check=False), "nowhere")
    assert_user_error(run("identify", str(path), "--robot", "planar-2r", "--cutoff", "500",
                          check=False), "Nyquist")  # fmt: skip
    assert_user_error(run("identify", str(path), check=False), "--robot")
