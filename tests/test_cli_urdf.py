"""URDF files on the command line (clirun.run): every ROBOT argument takes one,
--tip/--base choose the chain, ``armkit convert`` writes YAML and URDF."""

from __future__ import annotations

import numpy as np

import armkit
from armkit.urdf import read_urdf_file
from clirun import assert_user_error, run, run_json
from urdf_cases import DATA

PANDA = str(DATA / "panda.urdf")
Q7 = "--q=0.1,-0.3,0.2,-2,0.1,1.8,0.7"
q7 = np.array([0.1, -0.3, 0.2, -2, 0.1, 1.8, 0.7])


def test_info_says_which_chain_and_what_was_lumped():
    out = run("info", PANDA, "--tip", "panda_hand_tcp").stdout
    assert "general chain (joint placements and axes)" in out
    assert "the chain from 'panda_link0' to 'panda_hand_tcp', 7 moving joints" in out
    assert "lumped into link 7 (panda_link7): panda_link8, panda_hand, panda_hand_tcp" in out
    assert "panda_leftfinger, panda_rightfinger (off the chain; joints" in out
    assert "armkit info" in out and "--dh" in out
    data = run_json("info", PANDA, "--tip", "panda_hand_tcp", "--dh")
    assert data["urdf"]["tip"] == "panda_hand_tcp" and len(data["urdf"]["joints"]) == 7
    locked = {d["link"]: d["locked"] for d in data["urdf"]["lumped"]}
    assert locked["panda_leftfinger"] == ["panda_finger_joint1"] and locked["panda_hand"] == []
    assert data["dh"]["convention"] == "standard"
    np.testing.assert_allclose(
        [lk["d"] for lk in data["dh"]["links"]],
        [0.333, 0, 0.316, 0, 0.384, 0, 0.107 + 0.1034],  # frame {7} at the TCP, atol=1e-15
    )


def test_commands_take_urdf_and_agree_with_the_api():
    robot = read_urdf_file(PANDA, tip="panda_hand_tcp").robot
    fk = run_json("fk", PANDA, "--tip", "panda_hand_tcp", Q7)
    np.testing.assert_allclose(fk["T_world_ee"], armkit.fk(robot, q7), rtol=0, atol=1e-15)
    dyn = run_json("dynamics", PANDA, "--tip", "panda_hand_tcp", Q7, "--qdd", "1,0,0,0,0,0,0")
    tau = armkit.inverse_dynamics(robot, q7, np.zeros(7), [1, 0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(dyn["tau"], tau, rtol=0, atol=1e-12)
    # --base starts the chain further out: its frame is the world
    ur5 = str(DATA / "ur5_robot.urdf")
    fk = run_json("fk", ur5, "--base", "forearm_link", "--tip", "tool0", "--q=0,0,0")
    want = armkit.fk(armkit.load(ur5, base="forearm_link", tip="tool0"), np.zeros(3))
    np.testing.assert_allclose(fk["T_world_ee"], want, atol=1e-15)


def test_convert_to_yaml_and_back(tmp_path):
    y, u = tmp_path / "panda.yaml", tmp_path / "panda.urdf"
    out = run("convert", PANDA, str(y), "--tip", "panda_hand_tcp").stdout
    assert out.startswith(f"wrote {y}: robot file (YAML), robot 'panda', 7 joints (RRRRRRR)")
    run("convert", str(y), str(u))
    original = read_urdf_file(PANDA, tip="panda_hand_tcp").robot
    assert armkit.load(y) == original
    np.testing.assert_allclose(armkit.fk(armkit.load(u), q7), armkit.fk(original, q7), atol=1e-15)
    # a built-in DH robot as URDF, and a URDF's DH table as a robot file
    d = tmp_path / "dh.yaml"
    assert "DH table written as the general chain" in run("convert", "puma560", str(u)).stdout
    run("convert", str(u), str(d), "--dh")
    puma, table = armkit.load("puma560"), armkit.load(d)
    assert table.convention == "standard"
    q = puma.random_q(seed=3)
    np.testing.assert_allclose(armkit.fk(table, q), armkit.fk(puma, q), atol=1e-14)


def test_mistakes_are_one_line(tmp_path):
    # a command-line mistake: exit 2
    proc = run("info", PANDA, check=False)
    assert_user_error(proc, "3 leaves (panda_hand_tcp, panda_leftfinger, panda_rightfinger)")
    assert proc.returncode == 2
    proc = run("fk", PANDA, "--tip", "panda_link3", "--base", "panda_link5", Q7, check=False)
    assert_user_error(proc, "tip 'panda_link3' is not below base 'panda_link5'")
    assert proc.returncode == 2
    proc = run("fk", "puma560", "--tip", "flange", "--q=0,0,0,0,0,0", check=False)
    assert_user_error(proc, "--tip and --base choose a chain in a URDF file")
    assert proc.returncode == 2
    proc = run("convert", "puma560", str(tmp_path / "p.txt"), check=False)
    assert_user_error(proc, "must end in .yaml, .yml or .urdf")
    assert proc.returncode == 2
    # a broken file: exit 2, as for any mistake in what was given, with its line
    bad = tmp_path / "bad.urdf"
    bad.write_text(
        '<robot name="x">\n<link name="a"/>\n<joint name="j" type="revolute">\n'
        '<parent link="a"/><child link="b"/></joint>\n</robot>\n'
    )
    proc = run("info", str(bad), check=False)
    assert_user_error(proc, f"{bad}, line 3: joint 'j': its child link 'b' is not a link")
    assert proc.returncode == 2
