"""The Robot model: construction, the general chain, validation, immutability, display."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import armkit
from armkit import Link, ModelError, Robot
from armkit.transforms import rotx, rotz, transform
from conftest import random_chain


def test_standard_dh_step_is_rz_tz_tx_rx():
    row = dict(a=0.3, alpha=0.7, d=0.2, theta=0.1)
    robot = Robot.from_dh([dict(joint="revolute", **row)], convention="standard")
    q = 0.4
    expected = (
        transform(rotz(q + row["theta"]))
        @ transform(p=[0, 0, row["d"]])
        @ transform(p=[row["a"], 0, 0])
        @ transform(rotx(row["alpha"]))
    )
    np.testing.assert_allclose(armkit.fk(robot, [q]), expected, atol=1e-15)


def test_modified_dh_step_is_rx_tx_rz_tz():
    row = dict(a=0.3, alpha=0.7, d=0.2, theta=0.1)
    robot = Robot.from_dh([dict(joint="revolute", **row)], convention="modified")
    q = 0.4
    expected = (
        transform(rotx(row["alpha"]))
        @ transform(p=[row["a"], 0, 0])
        @ transform(rotz(q + row["theta"]))
        @ transform(p=[0, 0, row["d"]])
    )
    np.testing.assert_allclose(armkit.fk(robot, [q]), expected, atol=1e-15)


def test_prismatic_variable_adds_to_d():
    robot = Robot.from_dh([dict(joint="prismatic", d=0.5, theta=0.3, a=0.1)], convention="standard")
    fixed = Robot.from_dh(
        [dict(joint="revolute", d=0.5 + 0.25, theta=0.3, a=0.1)], convention="standard"
    )
    np.testing.assert_allclose(armkit.fk(robot, [0.25]), armkit.fk(fixed, [0.0]), atol=1e-15)


def test_base_and_tool_wrap_the_chain():
    robot = random_chain(3)
    bare = robot.replace(base=np.eye(4), tool=np.eye(4))
    q = robot.random_q(seed=1)
    np.testing.assert_allclose(
        armkit.fk(robot, q), robot.base @ armkit.fk(bare, q) @ robot.tool, atol=1e-12
    )


def test_general_chain_placements():
    std = armkit.load("puma560")
    pre, post = std.joint_placements
    assert pre.shape == post.shape == (6, 4, 4)
    np.testing.assert_array_equal(pre, np.broadcast_to(np.eye(4), (6, 4, 4)))
    mod = armkit.load("panda")
    pre, post = mod.joint_placements
    np.testing.assert_array_equal(post, np.broadcast_to(np.eye(4), (7, 4, 4)))
    with pytest.raises(ValueError):
        pre[0, 0, 0] = 2.0  # a read-only view


def test_robot_is_immutable():
    robot = armkit.load("puma560")
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.name = "x"  # type: ignore[misc]
    with pytest.raises(ValueError):
        robot.base[0, 0] = 2.0
    with pytest.raises(ValueError):
        robot.links[1].com[0] = 2.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.links[0].mass = 3.0  # type: ignore[misc]


def test_replace_validates_and_leaves_the_original():
    robot = armkit.load("planar-2r")
    heavier = robot.replace(links=(robot.links[0].replace(mass=2.0), robot.links[1]))
    assert heavier.links[0].mass == 2.0 and robot.links[0].mass == 1.0
    with pytest.raises(ModelError, match="mass must be"):
        robot.replace(links=(robot.links[0].replace(mass=-1.0), robot.links[1]))
    assert robot.links[0].mass == 1.0


def test_properties():
    robot = armkit.load("stanford")
    assert robot.n == 6 and robot.structure == "RRPRRR"
    assert robot.joint_types[2] == "prismatic"
    assert robot.qlim.shape == (6, 2)
    assert robot.masses.shape == (6,) and robot.coms.shape == (6, 3)
    assert robot.inertias.shape == (6, 3, 3)
    assert robot.has_inertia and not armkit.load("scara").has_inertia
    np.testing.assert_array_equal(robot.gravity, [0, 0, -9.81])
    assert robot.sources


def test_random_q_respects_limits():
    robot = armkit.load("panda")
    Q = robot.random_q(1000, seed=0)
    assert Q.shape == (1000, 7)
    assert np.all(Q >= robot.qlim[:, 0]) and np.all(Q <= robot.qlim[:, 1])
    free = Robot.from_dh([{"joint": "revolute"}, {"joint": "prismatic"}], convention="standard")
    Q = free.random_q((10, 2), seed=1)
    assert Q.shape == (10, 2, 2) and np.all(np.abs(Q[..., 0]) <= np.pi)


def test_equality():
    assert armkit.load("puma560") == armkit.load("puma560")
    assert armkit.load("puma560") != armkit.load("ur5")
    a = armkit.load("planar-2r")
    b = a.replace(gravity=[0, 0, -9.81])
    assert a != b


def test_repr_is_the_dh_table():
    text = repr(armkit.load("stanford"))
    assert "standard DH" in text and "joint i about z_{i-1}" in text
    assert "theta_i  d_i" in text
    boom = next(line for line in text.splitlines() if "boom" in line)
    assert "prismatic" in boom and "q3" in boom
    mod = repr(armkit.load("panda"))
    assert "modified DH" in mod and "a_{i-1}" in mod and "alpha_{i-1}" in mod
    off = Robot.from_dh([{"joint": "revolute", "theta": -0.5}], convention="standard")
    assert "q1 - 0.5" in repr(off)
    html = armkit.load("puma560")._repr_html_()
    assert html.count("<tr>") == 7 and "<th>alpha_i</th>" in html


# ------------------------------------------------------------------------- validation
def _one(**link) -> Robot:
    return Robot.from_dh([dict(joint="revolute", **link)], convention="standard", name="t")


@pytest.mark.parametrize(
    "link, message",
    [
        (dict(mass=-1.0), r"link 1 \('link1'\): mass must be a finite number >= 0"),
        (dict(mass=1.0, inertia=[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]), "inertia must be symmetric"),
        (dict(mass=1.0, inertia=np.diag([1.0, 1.0, -0.1])), "positive semi-definite"),
        (dict(mass=1.0, inertia=np.diag([0.1, np.nan, 0.5])), "inertia must be a finite 3x3"),
        (dict(mass=1.0, com=[0, np.nan, 0]), "com must be 3 finite numbers"),
        (dict(inertia=np.eye(3)), "inertia given without a mass"),
        (dict(qlim=(1.0, -1.0)), "lower < upper"),
        (dict(a=np.inf), "a must be a finite number"),
        (dict(viscous=-0.1), "viscous must be >= 0"),
        (dict(tau_max=0.0), "tau_max must be a positive number"),
    ],
)
def test_invalid_links_are_rejected(link, message):
    with pytest.raises(ModelError, match=message):
        _one(**link)


def test_rotated_valid_inertia_is_accepted():
    R = rotz(0.3) @ rotx(0.4)
    robot = _one(mass=2.0, inertia=R @ np.diag([0.1, 0.2, 0.25]) @ R.T)
    assert robot.has_inertia


def test_invalid_robots_are_rejected():
    with pytest.raises(ModelError, match="convention must be 'standard'"):
        Robot.from_dh([{"joint": "revolute"}], convention="craig")  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="joint must be 'revolute' or 'prismatic'"):
        Robot.from_dh([{"joint": "spherical"}], convention="standard")
    with pytest.raises(ModelError, match=r"unknown field\(s\) \['lenght'\]"):
        Robot.from_dh([{"joint": "revolute", "lenght": 1.0}], convention="standard")
    with pytest.raises(ModelError, match="at least one link"):
        Robot(links=(), convention="standard")
    with pytest.raises(ModelError, match="base: the rotation part must be orthonormal"):
        Robot.from_dh([{"joint": "revolute"}], convention="standard", base=np.diag([2, 1, 1, 1]))
    with pytest.raises(ModelError, match="gravity must be 3 finite numbers"):
        Robot.from_dh([{"joint": "revolute"}], convention="standard", gravity=[0, 0])
    with pytest.raises(ModelError, match="link names must be unique"):
        Robot.from_dh([Link(name="a"), Link(name="a")], convention="standard")
    with pytest.raises(ModelError, match="link 2 must be a Link"):
        Robot(links=(Link(), {"joint": "revolute"}), convention="standard")  # type: ignore[arg-type]


def test_default_names_and_offsets():
    robot = Robot.from_dh(
        [{"joint": "revolute"}, {"joint": "prismatic", "d": 0.1}], convention="standard"
    )
    assert robot.link_names == ("link1", "link2")


# ----------------------------------------------------------------- general chains
def _general_chain():
    from armkit.transforms import transform_from_xyz_rpy as X

    return Robot.from_placements(
        [X([0, 0, 0.3], [0, 0, 0]), X([0.1, 0, 0.2], [0.3, 0.1, 0]), X([0, 0.2, 0.1], [0, 0, 0])],
        axes=[[0, 0, 1], [0, 2, 0], [1, 0, 0]],
        joints="RRP",
        links=[{"mass": 1.0, "com": [0.1, 0, 0], "inertia": np.eye(3) * 0.01}] * 3,
        tool=X([0, 0, 0.05], [0, 0, 0]),
    )


def test_a_general_chain_is_its_placements_and_axes():
    from armkit.transforms import roty, rotz, transform
    from armkit.transforms import transform_from_xyz_rpy as X

    r = _general_chain()
    assert r.convention == "general"
    np.testing.assert_allclose(r.links[1].axis, [0, 1, 0])  # made unit
    q = np.array([0.3, -0.5, 0.2])
    T = (
        X([0, 0, 0.3], [0, 0, 0]) @ transform(rotz(0.3))
        @ X([0.1, 0, 0.2], [0.3, 0.1, 0]) @ transform(roty(-0.5))
        @ X([0, 0.2, 0.1], [0, 0, 0]) @ transform(p=[0.2, 0, 0])
        @ X([0, 0, 0.05], [0, 0, 0])
    )  # fmt: skip
    np.testing.assert_allclose(armkit.fk(r, q), T, atol=1e-15)
    # a robot file keeps it exactly
    assert armkit.loads(armkit.dumps(r)) == r
    assert "general chain" in repr(r)


def test_general_chain_fields_are_checked():
    with pytest.raises(ModelError, match="no DH row"):
        Robot(links=(Link(a=0.1),), convention="general")
    with pytest.raises(ModelError, match="belongs to general chains"):
        Robot(links=(Link(axis=[1, 0, 0]),), convention="standard")
    with pytest.raises(ModelError, match="axis must be a nonzero"):
        Robot(links=(Link(axis=[0, 0, 0]),), convention="general")
    with pytest.raises(ModelError, match="orthonormal"):
        Robot(links=(Link(placement=np.diag([2.0, 1, 1, 1])),), convention="general")
    with pytest.raises(ModelError, match="2 joint types for 1 placements"):
        Robot.from_placements([np.eye(4)], joints="RR")


def test_a_table_shows_rounding_of_a_conversion_as_zero():
    """Issue 21, item 8: a URDF's DH table showed `q1 + 2.06823e-13`; entries within 1e-9
    of 0 are shown as 0 (the numbers themselves are kept as they are)."""
    robot = armkit.Robot.from_dh(
        [dict(theta=2.06823e-13, d=-3e-14, a=0.5), dict(a=1e-8, alpha=-1e-12)],
        convention="standard",
    )
    text = robot.describe()
    assert "2.06823e-13" not in text and "e-14" not in text and "e-12" not in text
    row1, row2 = text.splitlines()[2:4]
    assert row1.split()[3:7] == ["q1", "0", "0.5", "0"]
    assert row2.split()[3:7] == ["q2", "0", "1e-08", "0"]  # 10 nm is a length: shown
    assert robot.links[0].theta == 2.06823e-13
