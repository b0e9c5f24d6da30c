"""Read the joints of ``urdf_metas.json`` and group the links into parts.

What an entry holds and how each key is read is in :mod:`datasets.import_reart`'s docstring.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from datasets.reart_errors import fail
from datasets.reart_frames import Frame
from datasets.reart_json import array, first_key
from geometry.rigid import from_urdf_origin

URDF_METAS = "urdf_metas.json"
JOINT_TYPE_CODES = {0: "revolute", 1: "prismatic"}
"""Joint types given as integers."""


@dataclass(frozen=True, eq=False)
class JointSpec:
    """One joint as ``urdf_metas.json`` gives it (URDF semantics).

    Attributes:
        name: the joint's name.
        type: ``"revolute"``, ``"prismatic"`` or ``"fixed"`` (continuous is read as revolute).
        parent, child: link names.
        origin: (4, 4) float64 parent_link_from_joint, metres.
        axis: (3,) float64 unit axis in the joint frame.
        limits: (lower, upper) in the URDF's joint coordinates (radians or metres), or None.
    """

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    limits: tuple[float, float] | None


def urdf_entry(path: Path, data, urdf_id) -> dict:
    """The entry of the parsed ``urdf_metas.json`` ``data`` that the frames' ``urdf_id`` picks."""
    if isinstance(data, dict) and "urdf_metas" in data:
        data = data["urdf_metas"]
    entries = data if isinstance(data, list) else [data]
    entries = [e for e in entries if e not in ([], {}, None)]
    if not all(isinstance(e, dict) for e in entries):
        fail(f"{path}: every urdf_metas entry must be an object")
    if urdf_id is not None and any("id" in e for e in entries):
        match = [e for e in entries if e.get("id") == urdf_id]
        if len(match) != 1:
            fail(f"{path} has {len(match)} entries with id {urdf_id!r} (the frames' urdf_id)")
        return match[0]
    if len(entries) != 1:
        fail(f"{path} has {len(entries)} entries and the frames give no urdf_id to choose one")
    return entries[0]


def parse_joints(path: Path, entry: dict, first_frame: Frame) -> list[JointSpec]:
    """Every joint of ``entry`` (fixed ones included), in the entry's order.

    Integer parents and children index the entry's ``link_names``, else the links of
    ``first_frame``.
    """
    key, xyz = _joint_list(entry, path, ("joint_xyz",), None, True)
    n = len(xyz)
    _, rpy = _joint_list(entry, path, ("joint_rpy",), n, True)
    tkey, types = _joint_list(entry, path, ("joint_types", "types"), n, True)
    pkey, parents = _joint_list(entry, path, ("joint_parents", "parents"), n, True)
    ckey, children = _joint_list(entry, path, ("joint_children", "children"), n, True)
    akey, axes = _joint_list(entry, path, ("joint_axis", "axis"), n, False)
    lkey, limits = _joint_list(entry, path, ("joint_limits", "limits"), n, False)
    nkey, names = _joint_list(entry, path, ("joint_names", "names"), n, False)
    link_names = entry.get("link_names")
    if link_names is None:
        link_names = [link.name for link in first_frame.links]
    elif not isinstance(link_names, list) or not all(isinstance(s, str) for s in link_names):
        fail(f"{path}: link_names is not a list of names")
    joints = []
    for j in range(n):
        raw = types[j]
        if isinstance(raw, str) and raw.lower() in ("revolute", "continuous", "prismatic", "fixed"):
            jtype = "revolute" if raw.lower() == "continuous" else raw.lower()
        elif isinstance(raw, int) and not isinstance(raw, bool) and raw in JOINT_TYPE_CODES:
            jtype = JOINT_TYPE_CODES[raw]
        else:
            fail(
                f"{path}: {tkey}[{j}] = {raw!r} is not revolute, continuous, prismatic, fixed, "
                "0 (revolute) or 1 (prismatic)"
            )
        axis = np.array([1.0, 0.0, 0.0])
        if axes is not None:
            axis = array(axes[j], (3,), path, f"{akey}[{j}]")
            if np.linalg.norm(axis) < 1e-9:
                fail(f"{path}: {akey}[{j}] is a zero vector")
            axis = axis / np.linalg.norm(axis)
        lim = None
        if limits is not None and limits[j] is not None:
            lo, hi = array(limits[j], (2,), path, f"{lkey}[{j}]")
            if lo > hi:
                fail(f"{path}: {lkey}[{j}] has lower > upper")
            lim = (float(lo), float(hi))
        name = f"joint_{j}"
        if names is not None:
            if not isinstance(names[j], str) or not names[j]:
                fail(f"{path}: {nkey}[{j}] is not a name")
            name = names[j]
        joints.append(
            JointSpec(
                name=name,
                type=jtype,
                parent=_link_ref(parents[j], pkey, j, path, link_names),
                child=_link_ref(children[j], ckey, j, path, link_names),
                origin=from_urdf_origin(
                    array(xyz[j], (3,), path, f"{key}[{j}]"),
                    array(rpy[j], (3,), path, f"joint_rpy[{j}]"),
                ),
                axis=axis,
                limits=lim,
            )
        )
    if len({jt.name for jt in joints}) != len(joints):
        fail(f"{path}: two joints have the same name")
    return joints


def part_tree(
    path: Path, joints: list[JointSpec], first_frame: Frame
) -> tuple[tuple[str, ...], dict[str, int]]:
    """Part roots in part order, and the part index of every link.

    Links joined by a fixed joint form one part; the parts are the root link's, then the child
    part of every moving joint in joint order, each named after its root link.
    """
    if not joints:
        if len(first_frame.links) != 1:
            fail(f"{path} has no joints but {first_frame.path} annotates several links")
        return (first_frame.links[0].name,), {first_frame.links[0].name: 0}
    parent_of: dict[str, JointSpec] = {}
    for jt in joints:
        if jt.child in parent_of:
            fail(f"{path}: link {jt.child!r} is the child of two joints")
        if jt.child == jt.parent:
            fail(f"{path}: joint {jt.name!r} joins link {jt.child!r} to itself")
        parent_of[jt.child] = jt
    links = {jt.parent for jt in joints} | {jt.child for jt in joints}
    roots = sorted(links - set(parent_of))
    if len(roots) != 1:
        fail(f"{path}: the joints form {len(roots)} trees (roots {roots}), not one")
    part_root = {roots[0]: roots[0]}
    queue = [roots[0]]
    while queue:
        link = queue.pop(0)
        for jt in joints:
            if jt.parent == link:
                part_root[jt.child] = part_root[link] if jt.type == "fixed" else jt.child
                queue.append(jt.child)
    if set(part_root) != links:
        fail(f"{path}: the joints hold a cycle")
    order = (roots[0], *(jt.child for jt in joints if jt.type != "fixed"))
    index = {name: k for k, name in enumerate(order)}
    return order, {link: index[part_root[link]] for link in links}


def _joint_list(entry: dict, path: Path, keys: tuple[str, ...], n: int | None, required: bool):
    key = first_key(entry, keys)
    if key is None:
        if required:
            fail(f"{path} has no {keys[0]!r}")
        return None, None
    value = entry[key]
    if not isinstance(value, list) or (n is not None and len(value) != n):
        fail(f"{path}: {key} is not a list of one item per joint ({n} joints)")
    return key, value


def _link_ref(value, key: str, j: int, path: Path, link_names: list[str]) -> str:
    if isinstance(value, str) and value:
        return value
    if isinstance(value, int) and not isinstance(value, bool):
        if 0 <= value < len(link_names):
            return link_names[value]
        fail(f"{path}: {key}[{j}] = {value} is not an index of the {len(link_names)} links")
    fail(f"{path}: {key}[{j}] is neither a link name nor a link index")
