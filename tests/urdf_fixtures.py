# ruff: noqa: E501  (URDF text reads better unwrapped)
"""Hand-written PartNet-Mobility directories for loader and kinematics tests."""

from __future__ import annotations

from pathlib import Path

import trimesh

# base --fixed(rpy)--> link_0 (body) --revolute--> link_1 (door) --fixed--> link_2 (handle)
#                                    --prismatic--> link_3 (drawer)
CHAIN_URDF = """<robot name="chain">
  <link name="base"/>
  <link name="link_0">
    <visual><origin xyz="0.01 0 0" rpy="0 0 0.2"/><geometry><mesh filename="textured_objs/body.obj"/></geometry></visual>
  </link>
  <link name="link_1">
    <visual><origin xyz="0 0.05 0"/><geometry><mesh filename="textured_objs/door.obj"/></geometry></visual>
  </link>
  <link name="link_2">
    <visual><geometry><mesh filename="textured_objs/handle.obj" scale="0.5 0.5 0.5"/></geometry></visual>
  </link>
  <link name="link_3">
    <visual><geometry><mesh filename="textured_objs/drawer.obj"/></geometry></visual>
  </link>
  <joint name="joint_fixed_root" type="fixed">
    <origin xyz="0 0 0.1" rpy="1.5707963267948966 0 -1.5707963267948966"/>
    <child link="link_0"/><parent link="base"/>
  </joint>
  <joint name="joint_door" type="revolute">
    <origin xyz="0.2 -0.1 0.05" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0 1 1"/>
    <child link="link_1"/><parent link="link_0"/>
    <limit lower="-0.5" upper="1.5"/>
  </joint>
  <joint name="joint_handle" type="fixed">
    <origin xyz="0.03 0.02 0.01" rpy="0 0.4 0"/>
    <child link="link_2"/><parent link="link_1"/>
  </joint>
  <joint name="joint_drawer" type="prismatic">
    <origin xyz="-0.1 0 0.02" rpy="0 0 0.5"/>
    <axis xyz="1 0 0"/>
    <child link="link_3"/><parent link="link_0"/>
    <limit lower="0.05" upper="0.3"/>
  </joint>
</robot>
"""

SEMANTICS = "link_0 static body\nlink_1 hinge door\nlink_3 slider drawer\n"


def write_chain_model(root: Path, name: str = "9001") -> Path:
    """Write the chain model; returns its directory."""
    d = root / name
    (d / "textured_objs").mkdir(parents=True)
    sizes = {
        "body": (0.4, 0.3, 0.5),
        "door": (0.3, 0.02, 0.4),
        "handle": (0.05, 0.02, 0.02),
        "drawer": (0.2, 0.2, 0.1),
    }
    for mesh_name, size in sizes.items():
        trimesh.creation.box(size).export(d / "textured_objs" / f"{mesh_name}.obj")
    (d / "mobility.urdf").write_text(CHAIN_URDF)
    (d / "semantics.txt").write_text(SEMANTICS)
    (d / "meta.json").write_text('{"model_cat": "StorageFurniture", "anno_id": "1"}\n')
    return d


def write_slider_plus_model(root: Path, name: str = "9001") -> Path:
    """The chain model with its drawer sliding on an empty helper link and turning below it on
    a continuous joint (PartNet-Mobility's ``slider+``); returns its directory."""
    d = write_chain_model(root, name)
    text = (d / "mobility.urdf").read_text()
    text = text.replace(
        '<child link="link_3"/><parent link="link_0"/>',
        '<child link="helper"/><parent link="link_0"/>',
    )
    text = text.replace(
        "</robot>",
        '  <link name="helper"/>\n  <joint name="joint_turn" type="continuous">\n'
        '    <origin xyz="0.02 0.03 0" rpy="0.3 0 0"/>\n'
        '    <axis xyz="0 0 1"/><child link="link_3"/><parent link="helper"/>\n'
        "  </joint>\n</robot>",
    )
    (d / "mobility.urdf").write_text(text)
    return d


# A robot description laid out as ROS packages lay them out: the arm's package holds its URDF
# and most meshes (STL, DAE in millimetres, OBJ, GLB); the gripper's mesh lives in another
# package, whose folder name differs from the name its package.xml declares.
#   ws/src/toy_arm_description/{package.xml, urdf/toy_arm.urdf, meshes/...}
#   ws/src/grippers/toy_gripper_pkg/{package.xml (name: toy_gripper), meshes/hand.stl}
TOY_ARM_URDF = """<?xml version="1.0"?>
<robot name="toy_arm">
  <link name="base_link">
    <visual><geometry><mesh filename="package://toy_arm_description/meshes/visual/base.stl"/></geometry></visual>
  </link>
  <link name="link1">
    <visual><origin xyz="0 0 0.1"/><geometry><mesh filename="package://toy_arm_description/meshes/visual/link1.dae"/></geometry></visual>
  </link>
  <link name="link2">
    <visual><origin xyz="0 0 0.08"/><geometry><mesh filename="../meshes/visual/link2.obj"/></geometry></visual>
  </link>
  <link name="link3">
    <visual><geometry><mesh filename="package://toy_arm_description/meshes/link3.glb"/></geometry></visual>
  </link>
  <link name="hand">
    <visual><geometry><mesh filename="package://toy_gripper/meshes/hand.stl"/></geometry></visual>
  </link>
  <joint name="joint1" type="revolute">
    <origin xyz="0 0 0.05"/><axis xyz="0 0 1"/>
    <parent link="base_link"/><child link="link1"/>
    <limit lower="-2.5" upper="2.5" velocity="1.5"/>
  </joint>
  <joint name="joint2" type="revolute">
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
    <parent link="link1"/><child link="link2"/>
    <limit lower="-1.5" upper="1.5" velocity="1.5"/>
  </joint>
  <joint name="joint3" type="prismatic">
    <origin xyz="0 0 0.16"/><axis xyz="0 0 1"/>
    <parent link="link2"/><child link="link3"/>
    <limit lower="0" upper="0.05" velocity="0.1"/>
  </joint>
  <joint name="hand_joint" type="fixed">
    <origin xyz="0 0 0.05" rpy="0 0 0.785398"/>
    <parent link="link3"/><child link="hand"/>
  </joint>
</robot>
"""

TOY_ARM_SIZES = {
    "base": (0.16, 0.16, 0.1),
    "link1": (0.06, 0.06, 0.2),
    "link2": (0.05, 0.05, 0.16),
    "link3": (0.04, 0.04, 0.06),
    "hand": (0.1, 0.03, 0.03),
}
"""Box sizes of the toy arm's meshes, metres (the DAE file stores millimetres)."""


def _package_xml(name: str) -> str:
    return (
        f'<?xml version="1.0"?>\n<package format="3">\n  <name>{name}</name>\n'
        "  <version>0.1.0</version>\n  <description>test fixture</description>\n"
        "  <maintainer email='a@b.c'>ppfbench</maintainer>\n  <license>MIT</license>\n"
        "</package>\n"
    )


def write_ros_workspace(root: Path) -> tuple[Path, Path]:
    """Write the toy arm's workspace under ``root``; returns (the URDF, the ``src`` folder)."""
    src = root / "ws" / "src"
    arm = src / "toy_arm_description"
    gripper = src / "grippers" / "toy_gripper_pkg"
    for folder in (arm / "urdf", arm / "meshes" / "visual", gripper / "meshes"):
        folder.mkdir(parents=True)
    (arm / "package.xml").write_text(_package_xml("toy_arm_description"))
    (gripper / "package.xml").write_text(_package_xml("toy_gripper"))
    box = {name: trimesh.creation.box(size) for name, size in TOY_ARM_SIZES.items()}
    box["base"].export(arm / "meshes" / "visual" / "base.stl")
    box["link2"].export(arm / "meshes" / "visual" / "link2.obj")
    box["link3"].export(arm / "meshes" / "link3.glb")
    box["hand"].export(gripper / "meshes" / "hand.stl")
    millimetres = box["link1"].copy()
    millimetres.apply_scale(1000.0)
    dae = millimetres.export(file_type="dae")
    dae = dae.decode() if isinstance(dae, bytes) else dae
    dae = dae.replace("<asset>", '<asset><unit name="millimeter" meter="0.001"/>', 1)
    (arm / "meshes" / "visual" / "link1.dae").write_text(dae)
    urdf = arm / "urdf" / "toy_arm.urdf"
    urdf.write_text(TOY_ARM_URDF)
    return urdf, src
