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
