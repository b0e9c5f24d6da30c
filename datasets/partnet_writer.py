"""Write an :class:`~datasets.spec.ObjectSpec` as a PartNet-Mobility directory.

Layout (the one of the real dataset, so both load through :mod:`datasets.partnet_loader`)::

    <dir>/mobility.urdf        links with <visual>/<collision> meshes, joints with limits
    <dir>/textured_objs/*.obj  one OBJ per mesh, metres, in its link frame
    <dir>/semantics.txt        "<link> <hinge|slider|static> <label>" per moving or root link
    <dir>/meta.json            {"model_cat": ..., "anno_id": ..., "ppfbench_params": ...}
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

from datasets.spec import ObjectSpec

_SEMANTIC_JOINT = {"revolute": "hinge", "prismatic": "slider", "fixed": "static"}


def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def urdf_xml(spec: ObjectSpec, mesh_files: dict[str, list[str]]) -> str:
    """The ``mobility.urdf`` text for ``spec``; ``mesh_files`` maps a link to its OBJ paths."""
    robot = ET.Element("robot", name=f"{spec.category}_{spec.instance_id}")
    for link in spec.links:
        el = ET.SubElement(robot, "link", name=link.name)
        for tag in ("visual", "collision"):
            for i, path in enumerate(mesh_files[link.name]):
                geom_el = ET.SubElement(el, tag, name=f"{link.name}-{i}")
                ET.SubElement(geom_el, "origin", xyz="0 0 0", rpy="0 0 0")
                geometry = ET.SubElement(geom_el, "geometry")
                ET.SubElement(geometry, "mesh", filename=path)
    for joint in spec.joints:
        el = ET.SubElement(robot, "joint", name=joint.name, type=joint.type)
        ET.SubElement(el, "origin", xyz=_fmt(joint.origin_xyz), rpy=_fmt(joint.origin_rpy))
        ET.SubElement(el, "axis", xyz=_fmt(joint.axis))
        ET.SubElement(el, "child", link=joint.child)
        ET.SubElement(el, "parent", link=joint.parent)
        if joint.type != "fixed":
            ET.SubElement(el, "limit", lower=repr(joint.lower), upper=repr(joint.upper))
    ET.indent(robot)
    return ET.tostring(robot, encoding="unicode") + "\n"


def write_partnet_dir(spec: ObjectSpec, out_dir: str | os.PathLike) -> Path:
    """Write ``spec`` to ``out_dir`` (created; replaced atomically if it exists).

    Returns:
        The directory written.
    """
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        (tmp / "textured_objs").mkdir()
        mesh_files: dict[str, list[str]] = {}
        for link in spec.links:
            mesh_files[link.name] = []
            for i, mesh in enumerate(link.meshes):
                rel = f"textured_objs/{link.name}-{i}.obj"
                mesh.export(
                    tmp / rel, file_type="obj", include_normals=False, include_texture=False
                )
                mesh_files[link.name].append(rel)
        (tmp / "mobility.urdf").write_text(urdf_xml(spec, mesh_files))
        child_joint = {j.child: j for j in spec.joints}
        lines = []
        for link in spec.links:
            jtype = child_joint[link.name].type if link.name in child_joint else "fixed"
            lines.append(f"{link.name} {_SEMANTIC_JOINT[jtype]} {link.semantic}")
        (tmp / "semantics.txt").write_text("\n".join(lines) + "\n")
        meta = {
            "model_cat": spec.category,
            "anno_id": str(spec.instance_id),
            "generator": "ppfbench.procedural",
            "ppfbench_params": spec.params,
        }
        (tmp / "meta.json").write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
