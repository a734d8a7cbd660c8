"""URDF in and out: what is read, into which link, and the round trips with robot files."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import armkit
from armkit import ChainError, FileFormatError
from armkit.urdf import Lumped, dumps_urdf, read_urdf, read_urdf_file
from conftest import random_chain
from urdf_cases import DATA, HAND, with_lines


def _T(xyz=(0, 0, 0), rpy=(0, 0, 0)) -> np.ndarray:
    """URDF's origin with scipy's rotations (not armkit's): extrinsic x-y-z = Rz Ry Rx."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
    T[:3, 3] = xyz
    return T


def _rot(axis, q) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.asarray(axis, float) * q).as_matrix()
    return T


def _slide(axis, q) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = np.asarray(axis, float) * q
    return T


def _hand_fk(q: np.ndarray) -> np.ndarray:
    """T_world_tip of HAND written out joint by joint from the URDF text."""
    return (
        _T((0, 0, 0.5))
        @ _rot([0, 1, 0], q[0])
        @ _T((0, 0, 0.3))
        @ _T((0, 0.2, 0), (0.3, 0.2, 0.1))
        @ _slide([0, 0, -1], q[1])
        @ _T((0.1, 0, -0.2), (0, np.pi / 2, 0))
        @ _rot([1, 0, 0], q[2])
        @ _T((0, 0, 0.1), (0, 0, 0.5))
    )


def _lumped(parts) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre and inertia about it of rigid parts (m, c, I about c), by hand."""
    m = sum(p[0] for p in parts)
    c = sum(p[0] * np.asarray(p[1]) for p in parts) / m
    I = sum(
        p[2] + p[0] * ((p[1] - c) @ (p[1] - c) * np.eye(3) - np.outer(p[1] - c, p[1] - c))
        for p in parts
    )
    return m, c, I


def test_hand_written_urdf_joint_by_joint():
    chain = read_urdf(HAND, "hand.urdf", tip="tip")
    r = chain.robot
    assert r.name == "hand-check" and r.convention == "general" and r.structure == "RPR"
    assert r.link_names == ("l1", "l2", "l3")
    assert chain.joints == ("j1", "j2", "j3") and chain.base == "base" and chain.tip == "tip"
    assert chain.leaves == ("tip", "finger")
    l1, l2, l3 = r.links
    # limit, dynamics; continuous: no position limit; velocity 0 means "not given"
    assert (l1.qlim, l1.tau_max, l1.qd_max, l1.viscous, l1.coulomb) == ((-1, 2), 10, 3, 0.2, 0.1)
    assert (l2.qlim, l2.tau_max, l2.qd_max) == ((0, 0.5), 100, 0.5)
    assert (l3.qlim, l3.tau_max, l3.qd_max, l3.viscous) == (None, 5, None, 0.05)
    np.testing.assert_array_equal(l1.axis, [0, 1, 0])  # "0 2 0" made unit
    np.testing.assert_array_equal(l2.axis, [0, 0, -1])
    rng = np.random.default_rng(3)
    for q in [np.zeros(3), *rng.uniform(-1, 1, (5, 3))]:
        np.testing.assert_allclose(armkit.fk(r, q), _hand_fk(q), atol=1e-14)
    # the prismatic joint slides along -z of its own frame
    T0 = _T((0, 0, 0.5)) @ _T((0, 0, 0.3)) @ _T((0, 0.2, 0), (0.3, 0.2, 0.1))
    dp = armkit.fk(r, [0, 0.1, 0])[:3, 3] - armkit.fk(r, [0, 0, 0])[:3, 3]
    np.testing.assert_allclose(dp, T0[:3, :3] @ [0, 0, -0.1], atol=1e-15)


def test_hand_written_urdf_inertias_are_moved_turned_and_lumped():
    r = read_urdf(HAND, "hand.urdf", tip="tip").robot
    l1, l2, l3 = r.links
    # link 1: its inertial frame turned 90 deg about z, and l1b fixed 0.3 m above
    I1 = np.diag([0.02, 0.01, 0.025])  # Rz(90) diag(0.01, 0.02, 0.025) Rz(90)^T
    m, c, I = _lumped(
        [(2.0, np.array([0.1, 0, 0]), I1), (1.0, np.array([0, 0, 0.3]), 0.001 * np.eye(3))]
    )
    assert l1.mass == m == 3.0
    np.testing.assert_allclose(l1.com, [0.2 / 3, 0, 0.1], atol=1e-15)
    np.testing.assert_allclose(l1.com, c, atol=1e-15)
    np.testing.assert_allclose(l1.inertia, I, atol=1e-15)
    # link 2: a full tensor in a turned inertial frame
    R = Rotation.from_euler("xyz", [0.4, -0.3, 0.2]).as_matrix()
    I2 = np.array([[0.004, 0.0005, -0.0002], [0.0005, 0.005, 0.0003], [-0.0002, 0.0003, 0.003]])
    assert l2.mass == 1.5
    np.testing.assert_allclose(l2.com, [0, 0, -0.1], atol=1e-16)
    np.testing.assert_allclose(l2.inertia, R @ I2 @ R.T, atol=1e-16)
    # link 3: the finger off the chain, locked at 0, joins it (the tip link has no mass)
    Tf = _T((0.05, 0, 0), (0.1, 0, 0))
    Rf = Tf[:3, :3]
    l3_part = (0.5, np.array([0, 0.05, 0]), np.diag([0.001, 0.0008, 0.0012]))
    finger = (0.1, Tf[:3, 3] + Rf @ [0.02, 0, 0], Rf @ (1e-4 * np.eye(3)) @ Rf.T)
    _, c, I = _lumped([l3_part, finger])
    assert l3.mass == pytest.approx(0.6, abs=1e-15)
    np.testing.assert_allclose(l3.com, c, atol=1e-16)
    np.testing.assert_allclose(l3.inertia, I, atol=1e-16)
    np.testing.assert_allclose(armkit.fk(r, np.zeros(3)), _hand_fk(np.zeros(3)), atol=1e-15)


def test_what_the_chain_report_says():
    chain = read_urdf(HAND, "hand.urdf", tip="tip")
    assert chain.lumped == (
        Lumped("l1b", 1),
        Lumped("tip", 3),
        Lumped("finger", 3, ("finger_joint",)),
    )
    text = "\n".join(chain.explain())
    assert "the chain from 'base' to 'tip', 3 moving joints (j1, j2, j3)" in text
    assert "lumped into link 1 (l1): l1b (fixed joints)" in text
    assert "finger (off the chain; joints finger_joint locked at 0)" in text
    assert "other leaves (tip= to choose): finger" in text
    # the description (kept in YAML) says it too; the sources name the file
    assert "Lumped into link 3 (l3): tip, finger." in chain.robot.description
    assert chain.robot.sources == ("URDF file hand.urdf",)


def test_tip_and_base_choose_the_chain():
    full = read_urdf(HAND, tip="tip").robot
    to_finger = read_urdf(HAND, tip="finger")
    assert to_finger.joints == ("j1", "j2", "j3", "finger_joint")
    assert Lumped("tip", 3) in to_finger.lumped
    # a chain from l1b: its frame is the world, the links above it are left out
    upper = read_urdf(HAND, tip="tip", base="l1b")
    assert upper.joints == ("j2", "j3") and upper.outside == ("base", "l1")
    rng = np.random.default_rng(5)
    for q in rng.uniform(-1, 1, (4, 3)):
        T_world_l1b = _T((0, 0, 0.5)) @ _rot([0, 1, 0], q[0]) @ _T((0, 0, 0.3))
        want = np.linalg.inv(T_world_l1b) @ armkit.fk(full, q)
        np.testing.assert_allclose(armkit.fk(upper.robot, q[1:]), want, atol=1e-14)
    with pytest.raises(ChainError, match=r"2 leaves \(tip, finger\); choose"):
        read_urdf(HAND)
    with pytest.raises(ChainError, match="tip 'nope' is not a link of this file; its links: base"):
        read_urdf(HAND, tip="nope")
    with pytest.raises(ChainError, match="base 'nope' is not a link"):
        read_urdf(HAND, tip="tip", base="nope")
    with pytest.raises(ChainError, match="tip 'l1' is not below base 'l2'"):
        read_urdf(HAND, tip="l1", base="l2")
    with pytest.raises(ChainError, match="no moving joint between 'l1' and 'l1b'"):
        read_urdf(HAND, tip="l1b", base="l1")


def test_real_files_read_as_their_chains():
    panda = read_urdf_file(DATA / "panda.urdf", tip="panda_hand_tcp")
    assert panda.robot.n == 7 and panda.joints[0] == "panda_joint1"
    assert {lp.link for lp in panda.lumped if lp.into == 7} == {
        "panda_link8",
        "panda_hand",
        "panda_hand_tcp",
        "panda_leftfinger",
        "panda_rightfinger",
    }
    # the hand (0.73 kg) and the two fingers (15 g each) join link 7 (0.735522 kg)
    assert panda.robot.links[6].mass == pytest.approx(0.735522 + 0.73 + 0.03, abs=1e-15)
    assert panda.robot.links[0].qlim == (-2.8973, 2.8973)
    assert panda.robot.links[4].tau_max == 12.0 and panda.robot.links[4].qd_max == 2.61
    ur5 = read_urdf_file(DATA / "ur5_robot.urdf", tip="tool0")
    assert ur5.base == "world" and ur5.leaves == ("ee_link", "base", "tool0")  # document order
    np.testing.assert_allclose([lk.axis for lk in ur5.robot.links[1:4]], [[0, 1, 0]] * 3)
    kinova = read_urdf_file(DATA / "kinova.urdf", tip="j2s6s200_end_effector")
    assert [lk.qlim is None for lk in kinova.robot.links] == [True, False, False, True, False, True]
    pend = read_urdf_file(DATA / "double_pendulum_continuous.urdf")  # one leaf: no tip needed
    assert pend.tip == "link2" and pend.robot.structure == "RR"
    # armkit.load dispatches on the extension
    r = armkit.load(DATA / "panda.urdf", tip="panda_hand_tcp")
    np.testing.assert_array_equal(armkit.fk(r, np.zeros(7)), armkit.fk(panda.robot, np.zeros(7)))


def test_urdf_without_inertials_is_a_kinematic_model():
    text, count = re.subn(r"<inertial>.*?</inertial>", "", HAND, flags=re.S)
    assert count == 5
    r = read_urdf(text, tip="tip").robot
    assert not r.has_inertia and all(lk.mass is None for lk in r.links)
    with pytest.raises(armkit.ModelError, match="inertial"):
        armkit.mass_matrix(r, np.zeros(3))
    # a chain link with no <inertial> when others have one weighs nothing (URDF's reading)
    text = with_lines(HAND, '<mass value="1.5"/>', '<mass value="1.5"/>')
    a, b = text.index('<link name="l2">'), text.index("</link>", text.index('<link name="l2">'))
    r = read_urdf(text[:a] + '<link name="l2">' + text[b:], tip="tip").robot
    assert r.links[1].mass == 0.0 and r.links[0].mass == 3.0


def test_mimic_and_floating_joints():
    # a mimic joint off the chain, following another joint off the chain: locked at its offset
    text = with_lines(
        HAND,
        '<limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>',
        '<limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>'
        '<mimic joint="other" offset="0.3"/>',
    )
    r = read_urdf(text, tip="tip").robot
    base = read_urdf(HAND, tip="tip").robot
    assert not np.allclose(r.links[2].com, base.links[2].com)
    Tf = _T((0.05, 0, 0), (0.1, 0, 0)) @ _rot([0, 0, 1], 0.3)
    c = (0.5 * np.array([0, 0.05, 0]) + 0.1 * (Tf[:3, :3] @ [0.02, 0, 0] + Tf[:3, 3])) / 0.6
    np.testing.assert_allclose(r.links[2].com, c, atol=1e-16)
    # ... but not one that follows a joint of the chain, nor one on the chain
    bad = with_lines(HAND, '<axis xyz="0 0 1"/>', '<axis xyz="0 0 1"/><mimic joint="j3"/>')
    with pytest.raises(FileFormatError, match="mimics 'j3', a joint of the chain"):
        read_urdf(bad, tip="tip")
    with pytest.raises(FileFormatError, match=r"'finger_joint' on the chain .* is a mimic joint"):
        read_urdf(bad, tip="finger")
    floating = with_lines(
        HAND, '<joint name="j2" type="prismatic">', '<joint name="j2" type="floating">'
    )
    with pytest.raises(FileFormatError, match="joint 'j2' on the chain is floating"):
        read_urdf(floating, tip="tip")
    planar_off = with_lines(
        HAND,
        '<joint name="finger_joint" type="revolute">',
        '<joint name="finger_joint" type="planar">',
    )
    assert read_urdf(planar_off, tip="tip").robot.links[2].mass == pytest.approx(0.6)


# ------------------------------------------------------------------------- round trips
def _same_numbers(a: armkit.Robot, b: armkit.Robot, atol: float = 1e-12) -> None:
    rng = np.random.default_rng(0)
    for q in a.random_q(6, seed=rng):
        np.testing.assert_allclose(armkit.fk(b, q), armkit.fk(a, q), rtol=0, atol=atol)
        np.testing.assert_allclose(armkit.jacobian(b, q), armkit.jacobian(a, q), rtol=0, atol=atol)
        if a.has_inertia:
            np.testing.assert_allclose(
                armkit.mass_matrix(b, q), armkit.mass_matrix(a, q), rtol=0, atol=atol
            )


def _same_fields(a: armkit.Robot, b: armkit.Robot) -> None:
    """Everything but the frames' numbers is kept exactly."""
    assert (b.name, b.n, b.structure, b.link_names) == (a.name, a.n, a.structure, a.link_names)
    assert (b.description, b.sources) == (a.description, a.sources)
    np.testing.assert_array_equal(b.gravity, a.gravity)
    for x, y in zip(a.links, b.links, strict=True):
        for f in ("qlim", "qd_max", "tau_max", "armature", "viscous", "coulomb", "mass"):
            assert getattr(y, f) == getattr(x, f), (x.name, f)


def test_every_builtin_robot_survives_urdf(builtin, tmp_path):
    path = armkit.save(builtin, tmp_path / "x.urdf")
    back = armkit.load(path)
    assert back.convention == "general"  # a DH table is written as its general chain
    _same_fields(builtin, back)
    _same_numbers(builtin, back)
    np.testing.assert_allclose(back.base, builtin.base, atol=1e-15)


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_random_chains_with_base_tool_and_gravity_survive_urdf(convention):
    r = random_chain(21, convention=convention)
    r = r.replace(
        links=tuple(
            lk.replace(armature=0.01 * i, viscous=0.1, coulomb=0.2 * i)
            for i, lk in enumerate(r.links)
        )
    )
    back = armkit.loads_urdf(dumps_urdf(r))
    _same_fields(r, back)
    _same_numbers(r, back)
    q, qd, qdd = r.random_q(seed=1), np.ones(r.n), np.ones(r.n)
    np.testing.assert_allclose(
        armkit.inverse_dynamics(back, q, qd, qdd),
        armkit.inverse_dynamics(r, q, qd, qdd),
        atol=1e-11,
    )


def test_yaml_and_urdf_keep_everything_armkit_models(tmp_path):
    r = read_urdf_file(DATA / "panda.urdf", tip="panda_hand_tcp").robot
    r = r.replace(
        links=tuple(lk.replace(armature=0.1 + i) for i, lk in enumerate(r.links)),
        gravity=[0.1, -0.2, -9.7],
        sources=("a", "b"),
    )
    # URDF -> YAML -> robot: exact
    assert armkit.load(armkit.save(r, tmp_path / "p.yaml")) == r
    # robot -> URDF -> robot: exact but for the placements' last digits (written as rpy)
    back = armkit.load(armkit.save(r, tmp_path / "p.urdf"))
    _same_fields(r, back)
    for x, y in zip(r.links, back.links, strict=True):
        np.testing.assert_allclose(y.placement, x.placement, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(y.axis, x.axis)
        np.testing.assert_array_equal(y.com, x.com)
        np.testing.assert_array_equal(y.inertia, x.inertia)
    np.testing.assert_allclose(back.tool, r.tool, rtol=0, atol=1e-15)
    # and the second trip changes nothing more than the first
    again = armkit.loads_urdf(dumps_urdf(back))
    for x, y in zip(back.links, again.links, strict=True):
        np.testing.assert_allclose(y.placement, x.placement, rtol=0, atol=2e-16)


def test_what_urdf_is_written_with():
    text = dumps_urdf(armkit.load("puma560"))
    assert 'xmlns:armkit="urn:armkit:urdf"' in text
    assert '<armkit:gravity xyz="0.0 0.0 -9.81"/>' in text
    assert "<armkit:armature value=" in text and "<armkit:source>" in text
    # a revolute joint with limits stays revolute; one without becomes continuous
    assert text.count('type="revolute"') == 6
    r = armkit.load("planar-2r")
    r = r.replace(links=(r.links[0].replace(qlim=None), r.links[1]))
    assert dumps_urdf(r).count('type="continuous"') == 1
    # names are escaped
    odd = r.replace(name='a "<&>" b', description="x < y & z")
    back = armkit.loads_urdf(dumps_urdf(odd))
    assert back.name == 'a "<&>" b' and back.description == "x < y & z"


def test_save_refuses_what_is_not_a_robot(tmp_path):
    with pytest.raises(armkit.ModelError, match="needs a Robot"):
        dumps_urdf("puma560")  # type: ignore[arg-type]
    with pytest.raises(ChainError, match="choose a chain in a URDF file"):
        armkit.load("puma560", tip="flange")


def test_what_is_skipped_and_how_files_are_recognised(tmp_path):
    extra = (
        '<gazebo reference="l1"><xacro:if value="1"><sensor:camera name="c"/></xacro:if>'
        '</gazebo>\n<transmission name="t"><joint name="j1"/></transmission>\n'
        '<material name="m"><color rgba="1 0 0 1"/></material>\n<!-- <joint name="x"/> -->\n'
    )
    text = with_lines(HAND, '<link name="tip"/>', '<link name="tip"/>\n' + extra)
    a, b = read_urdf(text, tip="tip").robot, read_urdf(HAND, tip="tip").robot
    assert a == b  # undeclared prefixes, <gazebo>, <transmission>, comments: no difference
    # armkit.load knows a URDF by its extension, or by a first "<" under another name
    for name in ("hand.xml", "hand.URDF"):
        (tmp_path / name).write_text(HAND)
        r = armkit.load(tmp_path / name, tip="tip")
        assert r.links == b.links and r.sources == (f"URDF file {tmp_path / name}",)
