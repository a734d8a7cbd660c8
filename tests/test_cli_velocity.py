"""``armkit velocity | singular | ik`` and the demo's velocity section, as a user runs them
(clirun.run)."""

from __future__ import annotations

import numpy as np
import pytest

import armkit
from clirun import assert_user_error, run, run_json, run_once


def test_velocity_json_matches_the_api():
    q = "0.1,0.7,-2.5,0.3,0.6,-0.2"
    data = run_json("velocity", "puma560", f"--q={q}", "--xdot=0.1,0,-0.05", "--rows=x,y,z")
    puma = armkit.load("puma560")
    qv = np.array([0.1, 0.7, -2.5, 0.3, 0.6, -0.2])
    sol = armkit.joint_velocity(puma, qv, [0.1, 0.0, -0.05], rows="x,y,z")
    np.testing.assert_allclose(data["qdot"], sol.qdot, atol=1e-12)
    assert data["method"] == "right_pinv" and data["exact"] is True
    assert data["rows"] == ["vx", "vy", "vz"] and data["rank"] == 3


def test_velocity_text_says_when_not_exact():
    # A planar arm asked to move along itself when stretched out.
    out = run("velocity", "planar-2r", "--q=0,0", "--xdot=0.1,0", "--rows=x,y")
    assert out.returncode == 0, out.stderr
    assert "exact: NO" in out.stdout and "method svd" in out.stdout and "rank 1" in out.stdout


def test_singular_json_at_the_puma_wrist_singularity():
    data = run_json("singular", "puma560", "--q=0.3,0.7,-2.5,0.4,0,-0.2")
    assert data["rank"] == 5 and data["is_singular"] is True
    assert len(data["lost_directions"]) == 1 and len(data["null_motions"]) == 1
    assert data["linear"]["rank"] == 3 and data["angular"]["rank"] == 3
    text = run("singular", "puma560", "--q=0.3,0.7,-2.5,0.4,0,-0.2").stdout
    assert "SINGULAR" in text and "lost task direction" in text
    # the reports of J_v and J_w once each (issue 21, item 8: they were printed twice)
    assert text.count("J_v (linear rows") == 1 and text.count("J_w (angular rows") == 1


def test_ik_solves_and_reports():
    puma = armkit.load("puma560")
    q = np.array([0.1, 0.7, -2.5, 0.3, 0.6, -0.2])
    T = armkit.fk(puma, q)
    rpy = armkit.transforms.rpy_from_matrix(T[:3, :3])
    target = ",".join(repr(float(v)) for v in [*T[:3, 3], *rpy])
    data = run_json("ik", "puma560", f"--target={target}")
    assert data["success"] is True and data["error"] < 1e-10
    np.testing.assert_allclose(np.array(data["T_world_ee"]), T, atol=1e-9)
    pos = run("ik", "panda", "--target=0.4,0.1,0.5")
    assert pos.returncode == 0 and "solved" in pos.stdout and "rows vx, vy, vz" in pos.stdout
    far = run("ik", "puma560", "--target=5,0,0", check=False)
    assert far.returncode == 1 and "NOT solved" in far.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["velocity", "puma560", "--q=0,0,0,0,0,0", "--xdot=1,2", "--rows=x,q"],
            "unknown task row",
        ),
        (["velocity", "puma560", "--q=0,0,0,0,0,0", "--xdot=1,2"], "--xdot needs 6 values"),
        (["velocity", "puma560", "--q=0,0,0", "--xdot=1,2,3,4,5,6"], "--q needs 6 values"),
        (["ik", "puma560", "--target=1,2"], "--target needs 3 values"),
        (["ik", "puma560", "--target=0.5,0,0", "--rows=wz"], "no orientation"),
        (["singular", "puma560", "--q=0,0,inf,0,0,0"], "must be finite"),
    ],
)
def test_mistakes_are_one_line_errors(args, message):
    assert_user_error(run(*args, check=False), message)


def test_demo_has_a_velocity_section():
    out = run_once("demo", "puma560")
    assert "Velocity kinematics: solving xdot = J qdot" in out.stdout
    assert "NOT a solution" in out.stdout and "with the wrist aligned" in out.stdout
    assert "1,000 random reachable targets" in out.stdout
