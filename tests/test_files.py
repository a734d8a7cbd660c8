"""Robot files: the built-in robots, round trips, degrees, expressions and errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import armkit
from armkit import FileFormatError, RobotNotFoundError
from conftest import random_chain

GOOD = """\
name: two
convention: standard
gravity: [0, -9.81, 0]
links:
  - {name: upper, joint: revolute, a: 1.0, alpha: 0.0, d: 0.0, theta: 0.0,
     qlim: [-3.1, 3.1], mass: 1.0, com: [-0.5, 0, 0],
     inertia: [[0, 0, 0], [0, 0.0833, 0], [0, 0, 0.0833]]}
  - {name: fore, joint: revolute, a: 1.0, alpha: 0.0, d: 0.0, theta: 0.0}
"""


def test_builtin_robots_are_listed_and_load():
    names = armkit.robots.names()
    for expected in [
        "planar-2r",
        "planar-3r",
        "scara",
        "stanford",
        "cylindrical",
        "puma560",
        "ur5",
        "panda",
    ]:
        assert expected in names
    assert armkit.load("puma560").n == 6
    assert armkit.load("PUMA560") == armkit.load("puma560")


def test_builtin_robots_cite_their_sources(builtin):
    assert builtin.sources, f"{builtin.name} cites no source"
    assert builtin.description


def test_builtin_published_values():
    puma = armkit.load("puma560")
    assert [lk.mass for lk in puma.links] == [0, 17.4, 4.8, 0.82, 0.34, 0.09]
    np.testing.assert_allclose(puma.links[1].com, [-0.3638, 0.006, 0.2275])
    assert math.isclose(puma.links[0].armature, 200e-6 * 62.6111**2)
    ur5 = armkit.load("ur5")
    assert [lk.mass for lk in ur5.links] == [3.7, 8.393, 2.33, 1.219, 1.219, 0.1879]
    assert [lk.d for lk in ur5.links] == [0.089159, 0, 0, 0.10915, 0.09465, 0.0823]
    panda = armkit.load("panda")
    assert panda.convention == "modified"
    assert [lk.d for lk in panda.links] == [0.333, 0, 0.316, 0, 0.384, 0, 0]
    assert [lk.a for lk in panda.links] == [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
    np.testing.assert_allclose(panda.tool[:3, 3], [0, 0, 0.107])


def test_published_puma_link3_inertia_is_not_physical():
    """Why the built-in file raises Izz of link 3: the published tensor fails the
    triangle inequality, and armkit says so (a warning; an error when strict)."""
    text = armkit.robots.path("puma560").read_text()
    assert "inertia: [0.066, 0.086, 0.020]" in text
    published = text.replace("inertia: [0.066, 0.086, 0.020]", "inertia: [0.066, 0.086, 0.0125]")
    words = r"link 3 \('elbow'\): inertia is not that of a real body: principal moments 0.0125"
    with pytest.warns(armkit.PhysicallyImplausibleWarning, match=words):
        robot = armkit.loads(published, "puma.yaml")
    assert robot.links[2].inertia[2, 2] == 0.0125
    with pytest.raises(FileFormatError, match=words):
        armkit.loads(published, "puma.yaml", strict=True)


def test_round_trip_of_every_builtin(builtin, tmp_path):
    path = armkit.save(builtin, tmp_path / "r.yaml")
    again = armkit.load(path)
    assert again == builtin
    assert armkit.dumps(again) == armkit.dumps(builtin)


def test_round_trip_of_a_random_chain_with_base_tool_and_products_of_inertia(tmp_path):
    robot = random_chain(5, convention="modified")
    again = armkit.load(armkit.save(robot, tmp_path / "r.yaml"))
    assert again == robot
    q = robot.random_q(seed=0)
    np.testing.assert_array_equal(armkit.fk(again, q), armkit.fk(robot, q))


def test_the_format_of_the_issue_loads():
    robot = armkit.loads(GOOD)
    assert robot.name == "two" and robot.n == 2 and robot.links[0].mass == 1.0
    assert robot.links[1].mass is None and not robot.has_inertia
    np.testing.assert_array_equal(robot.gravity, [0, -9.81, 0])


def test_degrees_and_expressions():
    deg = armkit.loads(
        "convention: standard\nangles: degrees\n"
        "base: {xyz: [0, 0, 0.5], rpy: [0, 0, 90]}\n"
        "links:\n  - {joint: revolute, alpha: 90, theta: 30, qlim: [-90, 90], qd_max: 180}\n"
        "  - {joint: prismatic, alpha: -90, qlim: [0, 0.5], qd_max: 0.2}\n"
    )
    rad = armkit.loads(
        "convention: standard\n"
        "base: {xyz: [0, 0, 0.5], rpy: [0, 0, pi/2]}\n"
        "links:\n  - {joint: revolute, alpha: pi/2, theta: pi/6, qlim: [-pi/2, pi/2], qd_max: pi}\n"
        "  - {joint: prismatic, alpha: -pi/2, qlim: [0, 0.5], qd_max: 0.2}\n"
    )
    for a, b in zip(deg.links, rad.links, strict=False):
        assert math.isclose(a.alpha, b.alpha) and math.isclose(a.theta, b.theta)
        np.testing.assert_allclose(a.qlim, b.qlim)
        assert math.isclose(a.qd_max, b.qd_max)
    assert deg.links[1].qlim == (0.0, 0.5)  # prismatic limits stay in metres
    np.testing.assert_allclose(deg.base, rad.base, atol=1e-15)


def _err(text: str, source: str = "arm.yaml") -> str:
    with pytest.raises(FileFormatError) as info:
        armkit.loads(text, source)
    return str(info.value)


HEAD = "name: t\nconvention: standard\nlinks:\n"


@pytest.mark.parametrize(
    "body, expected",
    [
        (
            "  - {joint: revolute}\n  - {name: fore, joint: revolute, mass: -2}\n",
            "arm.yaml, line 5: link 2 ('fore'): mass must be a finite number >= 0; got -2.0",
        ),
        (
            "  - {joint: revolute}\n  - {name: fore, joint: revolute, colour: red}\n",
            "link 2 ('fore'): unknown field(s) ['colour']",
        ),
        ("  - {name: a, joint: ball}\n", "link 1 ('a'): field 'joint': expected 'revolute' or"),
        ("  - {name: a}\n", "link 1 ('a'): field 'joint': missing"),
        (
            "  - {name: a, joint: revolute, a: one}\n",
            "link 1 ('a'): field 'a': not a number or arithmetic expression: 'one'",
        ),
        (
            "  - {name: a, joint: revolute, com: [1, 2]}\n",
            "field 'com': expected a list of 3 numbers",
        ),
        ("  - {name: a, joint: revolute, mass: 1, inertia: [[1, 0], [0, 1]]}\n", "field 'inertia'"),
        (
            "  - {name: a, joint: revolute, mass: 1, inertia: [0.1, 0.1, -0.5]}\n",
            "arm.yaml, line 4: link 1 ('a'): inertia must be positive semi-definite",
        ),
        ("  - {name: a, joint: revolute, qlim: [1]}\n", "field 'qlim': expected a list of 2"),
        ("  - {name: a, joint: revolute, a: true}\n", "field 'a': expected a number; got True"),
        ("  - 3\n", "link 1: expected a mapping of link fields"),
    ],
)
def test_malformed_links_name_file_link_and_field(body, expected):
    assert expected in _err(HEAD + body)


@pytest.mark.parametrize(
    "text, expected",
    [
        ("convention: standard\nlinks: []\n", "field 'links': expected a non-empty list"),
        (
            "convention: craig\nlinks:\n  - {joint: revolute}\n",
            "field 'convention': expected 'standard'",
        ),
        (
            "convention: standard\nunits: mm\nlinks:\n  - {joint: revolute}\n",
            "unknown key(s) ['units']",
        ),
        ("convention: standard\nangles: grad\nlinks:\n  - {joint: revolute}\n", "field 'angles'"),
        (
            "convention: standard\ngravity: [0, 0]\nlinks:\n  - {joint: revolute}\n",
            "field 'gravity'",
        ),
        (
            "convention: standard\nbase: {xyz: [0, 0, 1], quat: [1, 0, 0, 0]}\n"
            "links:\n  - {joint: revolute}\n",
            "field 'base': unknown key(s) ['quat']",
        ),
        (
            "convention: standard\ntool: [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n"
            "links:\n  - {joint: revolute}\n",
            "tool: the rotation part must be orthonormal",
        ),
        ("- just a list\n", "expected a mapping at the top level"),
        ("convention: standard\nlinks: [ {joint: revolute\n", "not valid YAML"),
    ],
)
def test_malformed_files(text, expected):
    message = _err(text)
    assert message.startswith("arm.yaml")
    assert expected in message


def test_file_errors_through_load_name_the_path(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(HEAD + "  - {name: a, joint: revolute, d: [1]}\n")
    with pytest.raises(FileFormatError, match=rf"{path}, line 4: link 1 \('a'\): field 'd'"):
        armkit.load(path)


def test_unknown_robot_lists_the_builtins():
    with pytest.raises(
        RobotNotFoundError,
        match="no built-in robot or file named 'puma'; built-in robots: cylindrical, panda",
    ):
        armkit.load("puma")
    with pytest.raises(RobotNotFoundError):
        armkit.load("../robots/puma560")


def test_unsafe_yaml_is_not_executed():
    text = HEAD + "  - !!python/object/apply:os.system ['echo hacked']\n"
    assert "not valid YAML" in _err(text)


def test_files_are_loaded_by_path(tmp_path):
    p = tmp_path / "mine.yaml"
    p.write_text(GOOD)
    assert armkit.load(p).name == "two"
    assert armkit.load(str(p)).name == "two"
    p2 = tmp_path / "noname.yaml"
    p2.write_text(GOOD.replace("name: two\n", ""))
    assert armkit.load(p2).name == "noname"


def test_saved_file_is_readable_yaml(tmp_path):
    text = Path(armkit.save(armkit.load("planar-2r"), tmp_path / "p.yaml")).read_text()
    assert "convention: standard" in text and "name: upper" in text
