"""Procedural objects rewritten in PartNet-Mobility's real layout, for the real-asset tests.

What the real dataset does and the procedural writer does not: an empty ``base`` link joined to
the body link by a fixed joint with a roll-pitch-yaw (the meshes are stored y-up and turned
z-up by it); link names ``link_0`` ... that say nothing; several visuals (OBJ files) per link;
child links whose frames sit at their joints and whose visual origins undo the joint origins;
the dataset's semantics labels (``base_body``, ``screen``, ``leg``, ...) in ``semantics.txt``
with ``free`` / ``hinge`` / ``slider`` joint words; and ``meta.json`` with a capitalised
``model_cat``. The body link comes last in the URDF, as in the dataset.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from datasets.spec import ObjectSpec
from geometry.rigid import apply, from_urdf_origin, invert

Y_UP_RPY = (np.pi / 2, 0.0, -np.pi / 2)
"""The fixed joint's rpy from the empty base link to the body link: meshes stored y-up."""

_JOINT_WORD = {"revolute": "hinge", "prismatic": "slider"}


def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def write_real_layout(
    spec: ObjectSpec,
    out: Path,
    labels: dict[str, str],
    model_cat: str,
    reverse: bool = False,
    quarter_turns: int = 0,
) -> Path:
    """Write ``spec`` (a one-level tree: every joint's parent is the root) to ``out``.

    Args:
        spec: a procedural object.
        out: the model directory to create.
        labels: our link name -> the semantics label to write.
        model_cat: meta.json's category (``"Laptop"``).
        reverse: list the moving parts in reverse joint order (their names must then come
            from the part-name table's order rule, not from the URDF's order).
        quarter_turns: turn the model about the up axis by this many quarter turns in its
            root frame (its front no longer at +y, as a dataset's own alignment may have it).
    """
    if any(j.parent != spec.links[0].name for j in spec.joints):
        raise ValueError("write_real_layout takes one-level trees only")
    object_from_mesh = from_urdf_origin((0.0, 0.0, 0.0), Y_UP_RPY)
    mesh_from_object = invert(object_from_mesh)
    joints = list(reversed(spec.joints)) if reverse else list(spec.joints)
    link_of = {j.child: f"link_{i}" for i, j in enumerate(joints)}
    body = spec.links[0].name
    link_of[body] = f"link_{len(joints)}"
    (out / "textured_objs").mkdir(parents=True)
    robot = ET.Element("robot", name=f"partnet_{out.name}")
    ET.SubElement(robot, "link", name="base")
    counter = 0

    def add_link(name: str, object_from_link: np.ndarray, visual_xyz: np.ndarray) -> None:
        nonlocal counter
        link = next(item for item in spec.links if item.name == name)
        el = ET.SubElement(robot, "link", name=link_of[name])
        for mesh in link.meshes:
            vertices = apply(mesh_from_object @ object_from_link, np.asarray(mesh.vertices))
            rel = f"textured_objs/original-{counter}.obj"
            counter += 1
            trimesh.Trimesh(vertices, mesh.faces, process=False).export(out / rel)
            visual = ET.SubElement(el, "visual", name=f"{labels[name]}-{counter}")
            ET.SubElement(visual, "origin", xyz=_fmt(visual_xyz))
            ET.SubElement(ET.SubElement(visual, "geometry"), "mesh", filename=rel)

    for j in joints:
        object_from_child = from_urdf_origin(j.origin_xyz, j.origin_rpy)
        joint_xyz = apply(mesh_from_object, np.asarray([j.origin_xyz]))[0]
        add_link(j.child, object_from_child, -joint_xyz)
        axis = mesh_from_object[:3, :3] @ object_from_child[:3, :3] @ np.asarray(j.axis)
        el = ET.SubElement(robot, "joint", name=f"joint_{link_of[j.child][5:]}", type=j.type)
        ET.SubElement(el, "origin", xyz=_fmt(joint_xyz))
        ET.SubElement(el, "axis", xyz=_fmt(axis))
        ET.SubElement(el, "child", link=link_of[j.child])
        ET.SubElement(el, "parent", link=link_of[body])
        ET.SubElement(el, "limit", lower=repr(j.lower), upper=repr(j.upper))
    add_link(body, np.eye(4), np.zeros(3))
    fixed = ET.SubElement(robot, "joint", name=f"joint_{len(joints)}", type="fixed")
    turn = Rotation.from_euler("z", quarter_turns * np.pi / 2) * Rotation.from_euler(
        "xyz", Y_UP_RPY
    )
    ET.SubElement(fixed, "origin", xyz="0 0 0", rpy=_fmt(turn.as_euler("xyz")))
    ET.SubElement(fixed, "child", link=link_of[body])
    ET.SubElement(fixed, "parent", link="base")
    ET.indent(robot)
    (out / "mobility.urdf").write_text(ET.tostring(robot, encoding="unicode") + "\n")
    lines = [f"{link_of[j.child]} {_JOINT_WORD[j.type]} {labels[j.child]}" for j in joints]
    lines.append(f"{link_of[body]} free {labels[body]}")
    (out / "semantics.txt").write_text("\n".join(lines) + "\n")
    meta = {"model_cat": model_cat, "anno_id": out.name, "version": "1"}
    (out / "meta.json").write_text(json.dumps(meta) + "\n")
    return out


REAL_LABELS = {
    "laptop": ({"base": "base_body", "lid": "screen"}, "Laptop"),
    "eyeglasses": (
        {"frame": "glasses_body", "left_temple": "leg", "right_temple": "leg"},
        "Eyeglasses",
    ),
    "drawer": (
        {
            "body": "furniture_body",
            "drawer_0": "drawer",
            "drawer_1": "drawer",
            "drawer_2": "drawer",
        },
        "StorageFurniture",
    ),
}
"""Per category: our link name -> the label written, and meta.json's category."""
