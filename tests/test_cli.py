"""The ``armkit`` command, through real subprocesses."""

from __future__ import annotations

import re

import numpy as np
import pytest

import armkit
from clirun import assert_user_error, run, run_json, run_once


def test_robots_lists_the_builtins():
    out = run("robots").stdout
    for name in armkit.robots.names():
        assert name in out
    data = run_json("robots")
    assert [r["name"] for r in data["robots"]] == armkit.robots.names()
    puma = next(r for r in data["robots"] if r["name"] == "puma560")
    assert puma["structure"] == "RRRRRR" and puma["inertia"] is True


def test_info_shows_the_table_limits_and_inertias():
    out = run("info", "stanford").stdout
    assert "standard DH" in out and "prismatic" in out
    assert "joint limits:" in out and "boom (prismatic): [0.3048, 1.27] m" in out
    assert "m = 4.25 kg" in out and "sources:" in out
    out_deg = run("info", "stanford", "--deg").stdout
    assert "[-170, 170] deg" in out_deg
    data = run_json("info", "panda")
    assert data["convention"] == "modified" and len(data["links"]) == 7


def test_fk_matches_the_api():
    q = "0,pi/4,-pi,0,pi/4,0"
    data = run_json("fk", "puma560", f"--q={q}")
    T = armkit.fk(armkit.load("puma560"), [0, np.pi / 4, -np.pi, 0, np.pi / 4, 0])
    np.testing.assert_allclose(data["T_world_ee"], T, atol=1e-15)
    text = run("fk", "puma560", f"--q={q}").stdout
    assert "T_world_ee =" in text and "position [m]: [0.5963, -0.1501, -0.0144]" in text


def test_fk_in_degrees_leaves_prismatic_joints_in_metres():
    robot = armkit.load("stanford")
    data = run_json("fk", "stanford", "--q", "10,20,0.5,30,40,50", "--deg")
    q = np.array([np.radians(10), np.radians(20), 0.5, *np.radians([30, 40, 50])])
    np.testing.assert_allclose(data["T_world_ee"], armkit.fk(robot, q), atol=1e-14)
    assert data["q"] == [10, 20, 0.5, 30, 40, 50] and data["q_units"][2] == "m"


def test_jacobian_options():
    robot = armkit.load("stanford")
    q = np.array([0.1, 0.5, 0.8, 0.2, 0.3, 0.4])
    qs = ",".join(map(str, q))
    data = run_json("jacobian", "stanford", "--q", qs, "--link", "3", "--point", "0,0,0.1")
    np.testing.assert_allclose(
        data["jacobian"], armkit.jacobian(robot, q, link=3, point=[0, 0, 0.1]), atol=1e-15
    )
    data = run_json("jacobian", "stanford", "--q", qs, "--frame", "ee")
    np.testing.assert_allclose(data["jacobian"], armkit.jacobian(robot, q, frame="ee"), atol=1e-15)
    data = run_json("jacobian", "stanford", "--q", qs, "--link", "boom")
    np.testing.assert_allclose(data["jacobian"], armkit.jacobian(robot, q, link=3), atol=1e-15)
    text = run("jacobian", "stanford", "--q", qs).stdout
    assert "column i: velocity when joint i moves at unit speed" in text
    assert text.count("[") >= 6 and "wz" in text


def test_robot_files_work_like_names(tmp_path):
    path = armkit.save(armkit.load("planar-2r"), tmp_path / "arm.yaml")
    data = run_json("fk", str(path), "--q", "0,0")
    np.testing.assert_allclose(np.array(data["T_world_ee"])[:3, 3], [2, 0, 0], atol=1e-15)


@pytest.mark.parametrize(
    "args, fragments",
    [
        (["fk", "puma", "--q", "0"], ["no built-in robot or file named 'puma'", "puma560"]),
        (["fk", "puma560", "--q", "1,2"], ["--q needs 6 values for puma560"]),
        (["fk", "puma560", "--q", "1,2,x,4,5,6"], ["--q: not a number", "'x'"]),
        (["fk", "puma560", "--q", "1,2,nan,4,5,6"], ["--q: not a number"]),
        (["fk", "puma560"], ["--q"]),
        (
            ["jacobian", "puma560", "--q", "0,0,0,0,0,0", "--link", "9"],
            ["link must be between 1 and 6"],
        ),
        (
            ["jacobian", "puma560", "--q", "0,0,0,0,0,0", "--link", "2", "--point", "1,2"],
            ["--point needs 3 values"],
        ),
        (["jacobian", "puma560", "--q", "0,0,0,0,0,0", "--frame", "tool"], ["--frame"]),
        (["nosuchcommand"], ["invalid choice"]),
    ],
)
def test_user_mistakes_are_one_line_errors(args, fragments):
    assert_user_error(run(*args, check=False), *fragments)


def test_a_malformed_file_names_file_link_and_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("convention: standard\nlinks:\n  - {name: a, joint: revolute, mass: -1}\n")
    assert_user_error(run("info", str(bad), check=False), str(bad), "link 1 ('a')", "mass")


def test_demo_tours_a_robot():
    out = run_once("demo", "puma560").stdout  # puma560 is the tour's default robot
    for heading in [
        "The model: puma560",
        "Forward kinematics",
        "column by column",
        "The important fact",
        "Batches",
    ]:
        assert heading in out
    assert "tour done" in out
    out = run_once("demo", "planar-2r").stdout
    assert "The model: planar-2r" in out
    from armkit.cli import build_parser

    assert build_parser().parse_args(["demo"]).robot == "puma560"  # what make demo tours


def test_help_and_version():
    """Through the installed script in a real process (the entry point itself)."""
    assert "fk" in run("--help", process=True).stdout and "jacobian" in run("--help").stdout
    assert run("--version", process=True).stdout.startswith("armkit ")


def test_statics_command():
    robot = armkit.load("planar-2r")
    q = np.array([0.3, 0.5])
    data = run_json("statics", "planar-2r", "--q", "0.3,0.5", "--force", "0,-10,0",
                    "--payload", "2", "--gravity")  # fmt: skip
    parts = data["tau_parts"]
    np.testing.assert_allclose(
        parts["wrench"], armkit.joint_torques(robot, q, [0, -10, 0, 0, 0, 0])
    )
    np.testing.assert_allclose(parts["payload"], armkit.payload_torques(robot, q, 2.0))
    np.testing.assert_allclose(parts["gravity"], armkit.gravity_torques(robot, q))
    np.testing.assert_allclose(data["tau"], np.sum([parts[k] for k in parts], axis=0))
    applied = run_json("statics", "planar-2r", "--q", "0.3,0.5", "--force", "0,-10,0", "--applied")
    np.testing.assert_allclose(applied["tau"], -np.array(parts["wrench"]))
    cap = run_json("statics", "ur5", "--q", "0,-1,1,0,1,0", "--capacity")["capacity"]
    assert np.isclose(
        cap["kg"], armkit.payload_capacity(armkit.load("ur5"), [0, -1, 1, 0, 1, 0]).value
    )
    text = run("statics", "planar-2r", "--q", "0.3,0.5", "--moment", "0,0,1").stdout
    assert "J^T F" in text and "way one" in text


def test_statics_of_massless_links_says_so_in_a_note():
    """Issue 21, item 4: a robot without inertial parameters is massless in statics; the
    command says so in one note instead of refusing --gravity."""
    out = run("statics", "scara", "--q", "0,0,0.1,0", "--gravity", "--payload", "1")
    assert re.search(r"own weight g\(q\)\s+\[0.0000, 0.0000, 0.0000, 0.0000\]", out.stdout)
    # the quill (joint 3) slides along -z with the 1 kg: it holds m g = 9.81 N
    assert re.search(r"tau, total\s+\[0.0000, 0.0000, -9.8100, 0.0000\]", out.stdout)
    notes = [line for line in out.stderr.splitlines() if line.startswith("armkit: note: ")]
    assert len(notes) == 1 and "no inertial parameters" in notes[0] and "massless" in notes[0]


@pytest.mark.parametrize(
    "args, fragments",
    [
        (["statics", "planar-2r", "--q", "0,0"], ["give --force"]),
        (["statics", "planar-2r", "--q", "0,0", "--capacity"], ["no torque limit", "--tau-max"]),
        (["statics", "planar-2r", "--q", "0,0", "--payload", "-1"], ["mass must be"]),
        (["statics", "planar-2r", "--q", "0,0", "--force", "1,2"], ["--force needs 3 values"]),
        (
            ["statics", "planar-2r", "--q", "0,0", "--force", "1,0,0", "--link", "3"],
            ["link must be"],
        ),
    ],
)
def test_statics_mistakes(args, fragments):
    assert_user_error(run(*args, check=False), *fragments)


def test_statics_inverse_from_torques():
    data = run_json("statics", "panda", "--q=0,-0.3,0,-2.2,0,2,0.78", "--tau", "1,1,1,1,1,1,1")
    inv = data["inverse"]
    sol = armkit.wrench_from_torques(
        armkit.load("panda"), [0, -0.3, 0, -2.2, 0, 2, 0.78], np.ones(7)
    )
    np.testing.assert_allclose(inv["F"], sol.F, atol=1e-12)
    assert inv["exact"] is False and inv["method"] == "left_pinv"
    text = run("statics", "planar-2r", "--q", "0.3,0.5", "--tau", "1,0.5", "--rows", "x,y").stdout
    assert "exact: True" in text and "the one wrench" in text


def test_one_torque_limit_for_every_joint_on_the_command_line():
    """Issue 21, item 7: --tau-max 50 is 50 N m at every joint, as tau_max=50 is."""
    one = run_json("statics", "planar-2r", "--q", "0.3,0.5", "--capacity", "--tau-max", "50")
    each = run_json("statics", "planar-2r", "--q", "0.3,0.5", "--capacity", "--tau-max", "50,50")
    want = armkit.payload_capacity(armkit.load("planar-2r"), [0.3, 0.5], tau_max=50).value
    assert one["capacity"]["kg"] == each["capacity"]["kg"] == pytest.approx(want, rel=1e-12)
    assert_user_error(
        run(
            "statics",
            "planar-2r",
            "--q",
            "0.3,0.5",
            "--capacity",
            "--tau-max",
            "1,2,3",
            check=False,
        ),
        "--tau-max needs one value for every joint or 2",
    )


def test_an_option_given_the_end_of_options_marker_is_a_mistake_and_notes_follow_answers():
    """`--link=--` gave argparse's empty list to code that wanted text (a traceback); a note
    (massless links) comes after the answer, never before a mistake's one line."""
    for argv in (
        ["jacobian", "puma560", "--q=0.3,0.3,0.3,0.3,0.3,0.3", "--link=--"],
        ["derive", "planar-2r", "--what", "jacobian", "--link=--"],
        ["velocity", "planar-2r", "--q", "0,0", "--xdot", "1,0", "--rows=--"],
    ):
        assert_user_error(run(*argv, check=False), "needs one value; got none")
    bad = run("statics", "scara", "--q=0.3,0.3,0.3,0.3", "--gravity", "--tau=0", check=False)
    assert bad.returncode == 2 and "note" not in bad.stderr
    assert bad.stderr.startswith("armkit: error: --tau needs 4 values")
