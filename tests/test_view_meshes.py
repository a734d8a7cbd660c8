"""The URDF's visuals (armkit.urdf.read_urdf(..., visuals=True)) placed on the chain, and the
view's meshes: STL, OBJ and DAE read by trimesh, found as ROS tools find them, a missing or
unreadable one named in a warning and drawn as a box."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import armkit
from armkit.transforms import transform_from_xyz_rpy
from armkit.urdf import read_urdf, read_urdf_file
from armkit.viewer import ViewerWarning
from armkit.viewer.meshes import find, visual_parts

DATA = Path(__file__).parent / "data" / "urdf"

URDF = """<robot name="t">
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="world"><visual><geometry><sphere radius="0.03"/></geometry></visual></link>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/>
    <origin xyz="0.1 0.2 0.3" rpy="0 0 0.7"/></joint>
  <link name="base"><visual><origin xyz="0 0 0.05"/>
    <geometry><cylinder radius="0.05" length="0.1"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0.2 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2"/></joint>
  <link name="l1"><visual><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/>
    <geometry><box size="0.2 0.02 0.03"/></geometry><material name="red"/></visual></link>
  <joint name="fix" type="fixed"><parent link="l1"/><child link="hand"/>
    <origin xyz="0.2 0 0" rpy="0.1 0.2 0.5"/></joint>
  <link name="hand"><visual><origin xyz="0.01 0.02 0.03" rpy="0.3 0 0"/>
    <geometry><mesh filename="package://pkg/meshes/hand.stl" scale="0.001 0.002 0.003"/>
    </geometry><material name="blue"><color rgba="0 0 1 0.5"/></material></visual></link>
  <joint name="j2" type="prismatic"><parent link="hand"/><child link="l2"/>
    <origin xyz="0 0 0.05"/><axis xyz="1 0 0"/><limit lower="0" upper="0.3"/></joint>
  <link name="l2"/>
</robot>"""


def _world_poses(q: np.ndarray) -> dict[str, np.ndarray]:
    """Each link's world pose, walking the joints of URDF by hand."""
    X = transform_from_xyz_rpy
    base = X([0.1, 0.2, 0.3], [0, 0, 0.7])
    Rz = np.eye(4)
    c, s = np.cos(q[0]), np.sin(q[0])
    Rz[:2, :2] = [[c, -s], [s, c]]
    l1 = base @ X([0, 0, 0.1], [0.2, 0, 0]) @ Rz
    hand = l1 @ X([0.2, 0, 0], [0.1, 0.2, 0.5])
    return {"world": np.eye(4), "base": base, "l1": l1, "hand": hand}


def test_visuals_are_placed_on_the_chain():
    chain = read_urdf(URDF, visuals=True)
    robot = chain.robot
    by_link = {v.link: v for v in chain.visuals}
    assert [v.link for v in chain.visuals] == ["world", "base", "l1", "hand"]
    assert [v.frame for v in chain.visuals] == [0, 0, 1, 1]
    assert by_link["world"].shape == "sphere" and by_link["world"].size == (0.03,)
    assert by_link["base"].size == (0.05, 0.1)
    assert by_link["l1"].size == pytest.approx((0.2, 0.02, 0.03))
    assert by_link["l1"].rgba == (1.0, 0.0, 0.0, 1.0)  # a named material
    hand = by_link["hand"]
    assert hand.filename == "package://pkg/meshes/hand.stl"
    assert hand.size == pytest.approx((0.001, 0.002, 0.003)) and hand.rgba == (0, 0, 1, 0.5)
    origins = {
        "world": np.eye(4),
        "base": transform_from_xyz_rpy([0, 0, 0.05], [0, 0, 0]),
        "l1": transform_from_xyz_rpy([0.1, 0, 0], [0, 1.5707963, 0]),
        "hand": transform_from_xyz_rpy([0.01, 0.02, 0.03], [0.3, 0, 0]),
    }
    for q in ([0.0, 0.0], [0.7, 0.1], [-1.3, 0.25]):
        F = armkit.fk_all(robot, q)
        want = _world_poses(np.array(q))
        for v in chain.visuals:
            got = F[v.frame] @ v.T_frame_visual
            assert np.allclose(got, want[v.link] @ origins[v.link], rtol=0, atol=1e-12), v.link
    assert read_urdf(URDF).visuals == ()  # not read unless asked


@pytest.mark.parametrize(
    "bad, fragment",
    [
        ('<geometry><box size="1 2"/></geometry>', "must be 3 numbers"),
        ('<geometry><sphere radius="-1"/></geometry>', "must be >= 0"),
        ("<geometry></geometry>", "needs one of <mesh>, <box>"),
        ('<geometry><mesh filename=" "/></geometry>', "needs a filename"),
        ('<geometry><sphere radius="1"/></geometry><material><color rgba="1 0 0"/></material>',
         "rgba must be 4 numbers"),
    ],
)  # fmt: skip
def test_a_malformed_visual_is_an_error_naming_its_line(bad, fragment):
    text = URDF.replace('<geometry><sphere radius="0.03"/></geometry>', bad)
    with pytest.raises(armkit.FileFormatError, match=fragment) as e:
        read_urdf(text, "t.urdf", visuals=True)
    assert str(e.value).startswith("t.urdf, line 3:")
    assert read_urdf(text).robot.n == 2  # without visuals: the model reads as before


def _meshes(tmp: Path) -> dict[str, bytes]:
    import trimesh

    box = trimesh.creation.box(extents=(1.0, 2.0, 3.0))
    return {ext: box.export(file_type=ext) for ext in ("stl", "obj", "dae")}


def test_stl_obj_and_dae_meshes_are_found_and_read(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"  # a ROS package: pkg/urdf/r.urdf names pkg/meshes/box.*
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "urdf").mkdir()
    for ext, data in _meshes(tmp_path).items():
        data = data if isinstance(data, bytes) else data.encode()
        (pkg / "meshes" / f"box.{ext}").write_bytes(data)
    names = [
        "package://pkg/meshes/box.stl",  # the package's folder, a parent of the URDF's
        "../meshes/box.obj",  # relative to the URDF file
        f"file://{pkg}/meshes/box.dae",  # absolute
    ]
    links = "".join(
        f'<link name="l{i}"><visual><geometry><mesh filename="{f}" scale="0.1 0.1 0.1"/>'
        f"</geometry></visual></link>"
        f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
        '<axis xyz="0 0 1"/></joint>'
        for i, f in enumerate(names, start=1)
    )
    path = pkg / "urdf" / "r.urdf"
    path.write_text(f'<robot name="r"><link name="l0"/>{links}</robot>')
    chain = read_urdf_file(path, visuals=True)
    assert find(names[0], path.parent) == pkg / "meshes" / "box.stl"
    assert find("package://other/box.stl", path.parent) is None
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(pkg))
    assert find("package://meshes/box.obj", tmp_path / "elsewhere") == pkg / "meshes" / "box.obj"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parts = visual_parts(chain.visuals, path.parent, size=1.0)
    assert [p.frame for p in parts] == [1, 2, 3]
    for p in parts:
        assert len(p.faces) == 12 and len(p.vertices) == 8
        assert np.allclose(np.ptp(p.vertices, axis=0), [0.1, 0.2, 0.3])  # the scale applied


def test_a_mesh_that_cannot_be_had_is_named_and_drawn_as_a_box(tmp_path):
    (tmp_path / "broken.stl").write_bytes(b"solid nothing here\x00\x01\x02")
    text = URDF.replace("package://pkg/meshes/hand.stl", "broken.stl")
    chain = read_urdf(text, str(tmp_path / "t.urdf"), visuals=True)
    with pytest.warns(ViewerWarning, match=r"link 'hand': the mesh 'broken.stl' cannot be read"):
        parts = visual_parts(chain.visuals, tmp_path, size=1.0)
    assert parts[-1].what == "hand/3 (box: mesh missing)" and len(parts[-1].faces) == 12
    chain = read_urdf(URDF, str(tmp_path / "t.urdf"), visuals=True)
    with pytest.warns(ViewerWarning, match=r"'package://pkg/meshes/hand.stl' not found"):
        visual_parts(chain.visuals, tmp_path, size=1.0)


def test_the_vendored_urdf_draws_its_meshes():
    import trimesh

    with pytest.warns(ViewerWarning, match=r"link 'base_link': the mesh .*base_link.stl' not"):
        v = armkit.view(DATA / "double_pendulum_continuous.urdf", port=0)
    with v:
        for k, name in ((1, "link1"), (2, "link2")):
            stl = trimesh.load(DATA / "double_pendulum_description" / "meshes" / f"{name}.stl")
            h = v.server.scene.get_handle_by_name(f"/armkit/links/{k}/mesh/{k}")
            assert h is not None and h.visible
            assert np.array_equal(h.faces, stl.faces) and np.allclose(h.vertices, stl.vertices)
        box = v.server.scene.get_handle_by_name("/armkit/links/0/mesh/0")
        assert len(box.faces) == 12  # base_link.stl is not vendored: a box
        stick = v.server.scene.get_handle_by_name("/armkit/links/1/stick/2")
        assert stick is not None and not stick.visible  # the meshes stand for the links
        v.show(meshes=False)
        assert (
            stick.visible
            and not v.server.scene.get_handle_by_name("/armkit/links/1/mesh/1").visible
        )
