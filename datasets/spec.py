"""Procedural description of an articulated object, before it is written to disk.

A category generator (``datasets.procedural``) builds an :class:`ObjectSpec`; the writer
(``datasets.partnet_writer``) turns it into a PartNet-Mobility directory, and from then on the
object is read back through the same loader as real PartNet-Mobility data.

Conventions: metres and radians. The root link is the object's canonical frame (z up; the
category module documents its x and y). Every joint's zero is the rest state: the state in which
the canonical frame and the part frames of PROTOCOL.md are defined.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import trimesh

JointType = Literal["revolute", "prismatic", "fixed"]


@dataclass(frozen=True, eq=False)
class LinkSpec:
    """One URDF link.

    Attributes:
        name: link name, unique in the object (for procedural objects also the part name).
        semantic: PartNet-Mobility semantic label written to ``semantics.txt`` (e.g. ``"lid"``).
        meshes: visual meshes, vertices in metres in the link frame.
    """

    name: str
    semantic: str
    meshes: tuple[trimesh.Trimesh, ...]


@dataclass(frozen=True)
class JointSpec:
    """One URDF joint.

    Attributes:
        name: joint name.
        type: ``revolute``, ``prismatic`` or ``fixed``.
        parent, child: link names.
        origin_xyz: (3,) metres, the joint frame in the parent link frame.
        origin_rpy: (3,) radians, URDF roll-pitch-yaw of the joint frame in the parent link frame.
        axis: (3,) unit vector in the joint frame.
        lower, upper: limits, radians (revolute) or metres (prismatic); ignored for fixed joints.
    """

    name: str
    type: JointType
    parent: str
    child: str
    origin_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    origin_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    lower: float = 0.0
    upper: float = 0.0


@dataclass(frozen=True, eq=False)
class ObjectSpec:
    """A whole articulated object: links (root first) and joints (in part order).

    Attributes:
        category: our lowercase category name, e.g. ``"laptop"``.
        instance_id: integer id, unique within the category.
        links: the links; ``links[0]`` is the root.
        joints: the joints, ordered so that their child links appear in the part order of the
            paper's tables (laptop: base, lid; drawer: body, then drawers top to bottom).
        params: the shape parameters drawn for this instance (JSON-serialisable), for the record.
    """

    category: str
    instance_id: int
    links: tuple[LinkSpec, ...]
    joints: tuple[JointSpec, ...]
    params: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        names = [link.name for link in self.links]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate link names in {self.category}/{self.instance_id}")
        for joint in self.joints:
            if joint.parent not in names or joint.child not in names:
                raise ValueError(f"joint {joint.name} refers to an unknown link")
            if joint.type != "fixed" and not joint.lower <= 0.0 <= joint.upper:
                raise ValueError(
                    f"joint {joint.name}: zero (the rest state) must lie in its limits"
                )
            if abs(np.linalg.norm(joint.axis) - 1.0) > 1e-9:
                raise ValueError(f"joint {joint.name}: axis must be a unit vector")
