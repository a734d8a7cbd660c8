"""Robot.to_dh(): the equivalent standard DH table of any chain, checked by its numbers."""

from __future__ import annotations

import numpy as np
import pytest

import armkit
from armkit.urdf import read_urdf, read_urdf_file
from conftest import random_chain, random_inertia, random_transform
from urdf_cases import DATA, HAND, REAL


def _same_robot(a: armkit.Robot, b: armkit.Robot, atol: float = 1e-10) -> None:
    """FK, Jacobian, D, g and inverse dynamics agree at random q."""
    rng = np.random.default_rng(2)
    for q in a.random_q(5, seed=rng):
        qd, qdd = rng.normal(size=a.n), rng.normal(size=a.n)
        np.testing.assert_allclose(armkit.fk(b, q), armkit.fk(a, q), rtol=0, atol=atol)
        np.testing.assert_allclose(armkit.jacobian(b, q), armkit.jacobian(a, q), rtol=0, atol=atol)
        if a.has_inertia:
            for f in (armkit.mass_matrix, armkit.gravity_torques):
                np.testing.assert_allclose(f(b, q), f(a, q), rtol=0, atol=atol)
            np.testing.assert_allclose(
                armkit.inverse_dynamics(b, q, qd, qdd),
                armkit.inverse_dynamics(a, q, qd, qdd),
                rtol=0,
                atol=atol,
            )


def _random_general(seed: int, n: int = 6) -> armkit.Robot:
    """A chain of random placements and axes (any direction), R and P joints."""
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(n, 3))
    links = [
        dict(
            mass=rng.uniform(0.5, 2),
            com=rng.uniform(-0.1, 0.1, 3),
            inertia=random_inertia(rng),
            qlim=(-1.0, 1.0),
            viscous=0.1 * i,
        )
        for i in range(n)
    ]
    return armkit.Robot.from_placements(
        [random_transform(rng) for _ in range(n)],
        axes,
        "RRPRPR"[:n],
        links=links,
        name=f"general-{seed}",
        base=random_transform(rng),
        tool=random_transform(rng),
    )


def test_a_dh_table_is_its_own():
    puma = armkit.load("puma560")
    assert puma.to_dh() is puma


@pytest.mark.parametrize("name", ["panda", "random-modified", "general-1", "general-2"])
def test_the_table_is_the_same_robot(name):
    r = {
        "panda": lambda: armkit.load("panda"),
        "random-modified": lambda: random_chain(41, convention="modified"),
        "general-1": lambda: _random_general(1),
        "general-2": lambda: _random_general(2),
    }[name]()
    table = r.to_dh()
    assert table.convention == "standard" and table.n == r.n
    assert table.link_names == r.link_names and table.structure == r.structure
    for x, y in zip(r.links, table.links, strict=True):
        assert (y.qlim, y.mass, y.viscous, y.armature) == (x.qlim, x.mass, x.viscous, x.armature)
    _same_robot(r, table)


@pytest.mark.parametrize(("name", "tip", "lock"), REAL, ids=[c[0] for c in REAL])
def test_real_urdf_files_have_tables(name, tip, lock):
    r = read_urdf_file(DATA / name, tip=tip).robot
    _same_robot(r, r.to_dh())


def test_the_panda_urdf_gives_the_standard_dh_table_of_the_panda():
    """Franka's URDF (link frames on the joint axes) gives the standard-DH version of its
    published modified table, every theta offset zero, frame {0} the URDF's base."""
    table = read_urdf_file(DATA / "panda.urdf", tip="panda_link8").robot.to_dh()
    h = np.pi / 2
    np.testing.assert_allclose(
        [lk.d for lk in table.links], [0.333, 0, 0.316, 0, 0.384, 0, 0.107], atol=1e-15
    )
    np.testing.assert_allclose(
        [lk.a for lk in table.links], [0, 0, 0.0825, -0.0825, 0, 0.088, 0], atol=1e-15
    )
    np.testing.assert_allclose(
        [lk.alpha for lk in table.links], [-h, h, h, -h, h, h, 0], atol=1e-15
    )
    np.testing.assert_array_equal([lk.theta for lk in table.links], np.zeros(7))
    np.testing.assert_array_equal(table.base, np.eye(4))
    np.testing.assert_array_equal(table.tool, np.eye(4))


def test_the_ur5_urdf_gives_universal_robots_lengths():
    """The ROS UR5 file's frames are not UR's DH frames, yet its table has UR's lengths
    (d1, a2, a3, d4, d5, d6; the URDF's pi/2 has 11 digits, so some angles are off by 5e-12)."""
    table = read_urdf_file(DATA / "ur5_robot.urdf", tip="tool0").robot.to_dh()
    ur = armkit.load("ur5")  # Universal Robots' published DH values
    np.testing.assert_allclose([lk.d for lk in table.links], [lk.d for lk in ur.links], atol=1e-12)
    np.testing.assert_allclose(
        np.abs([lk.a for lk in table.links]), np.abs([lk.a for lk in ur.links]), atol=1e-12
    )
    np.testing.assert_allclose(
        np.abs([lk.alpha for lk in table.links]), np.abs([lk.alpha for lk in ur.links]), atol=1e-10
    )


def test_a_chain_that_dh_cannot_hold_is_refused_with_the_reason():
    """Axes 2e-9 rad from parallel, 0.3 m apart: the common normal is ~1e8 m away, and no
    table in floating point reproduces the chain."""
    tilt = 2e-9
    P2 = np.eye(4)
    P2[:3, 3] = [0.3, 0, 0.2]
    r = armkit.Robot.from_placements(
        [np.eye(4), P2, P2], [[0, 0, 1], [np.sin(tilt), 0, np.cos(tilt)], [1, 0, 0]], "RRR"
    )
    with pytest.raises(armkit.ModelError, match=r"joint axes 1 and 2 \(2.0e-09 rad from parallel"):
        r.to_dh()
    # exactly parallel is fine, and so is a tilt small enough to be rounding
    for tilt in (0.0, 1e-13):
        r = armkit.Robot.from_placements(
            [np.eye(4), P2, P2], [[0, 0, 1], [np.sin(tilt), 0, np.cos(tilt)], [1, 0, 0]], "RRR"
        )
        _same_robot(r, r.to_dh())


def test_prismatic_and_odd_axes_of_a_hand_written_urdf():
    r = read_urdf(HAND, tip="finger").robot  # RPRR: -z prismatic, x continuous, z finger
    table = r.to_dh()
    assert table.structure == "RPRR"
    _same_robot(r, table)
