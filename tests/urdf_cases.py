"""URDF test documents written for armkit's tests, and the vendored real files.

``HAND`` is small enough to check by hand: every feature the reader maps, each once, with
values whose images in armkit's model are easy to compute.
"""

from __future__ import annotations

from pathlib import Path

DATA = Path(__file__).parent / "data" / "urdf"

# (file, tip, joints to lock in Pinocchio's reduced model): the real files of the tests.
REAL = [
    ("panda.urdf", "panda_hand_tcp", ("panda_finger_joint1", "panda_finger_joint2")),
    ("ur5_robot.urdf", "tool0", ()),
    ("kinova.urdf", "j2s6s200_end_effector", ()),
    ("double_pendulum_continuous.urdf", None, ()),
]

# Line numbers matter: the tests check that messages name them.
HAND = """\
<?xml version="1.0"?>
<robot name="hand-check">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="l1"/>
    <axis xyz="0 2 0"/>
    <limit lower="-1" upper="2" effort="10" velocity="3"/>
    <dynamics damping="0.2" friction="0.1"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 1.5707963267948966"/>
      <mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.025"/>
    </inertial>
    <visual><geometry><mesh filename="package://nowhere/l1.dae"/></geometry></visual>
  </link>
  <joint name="f1" type="fixed">
    <origin xyz="0 0 0.3"/>
    <parent link="l1"/>
    <child link="l1b"/>
  </joint>
  <link name="l1b">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="j2" type="prismatic">
    <origin xyz="0 0.2 0" rpy="0.3 0.2 0.1"/>
    <parent link="l1b"/>
    <child link="l2"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.5" effort="100" velocity="0.5"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0.4 -0.3 0.2"/>
      <mass value="1.5"/>
      <inertia ixx="0.004" ixy="0.0005" ixz="-0.0002" iyy="0.005" iyz="0.0003" izz="0.003"/>
    </inertial>
  </link>
  <joint name="j3" type="continuous">
    <origin xyz="0.1 0 -0.2" rpy="0 1.5707963267948966 0"/>
    <parent link="l2"/>
    <child link="l3"/>
    <axis xyz="1 0 0"/>
    <limit effort="5" velocity="0"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0 0.05 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0012"/>
    </inertial>
  </link>
  <joint name="to_tip" type="fixed">
    <origin xyz="0 0 0.1" rpy="0 0 0.5"/>
    <parent link="l3"/>
    <child link="tip"/>
  </joint>
  <link name="tip"/>
  <joint name="finger_joint" type="revolute">
    <origin xyz="0.05 0 0" rpy="0.1 0 0"/>
    <parent link="l3"/>
    <child link="finger"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>
  </joint>
  <link name="finger">
    <inertial>
      <origin xyz="0.02 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
</robot>
"""


def with_lines(text: str, old: str, new: str) -> str:
    """``text`` with the one occurrence of ``old`` replaced (it must be there once)."""
    assert text.count(old) == 1, old
    return text.replace(old, new)


def line_of(text: str, fragment: str) -> int:
    """The line (1-based) where ``fragment`` first occurs."""
    return text[: text.index(fragment)].count("\n") + 1
