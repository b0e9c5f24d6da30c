"""The shared last step of every procedural family: from built meshes to an :class:`ObjectSpec`.

Every family builds its root part's mesh in a build frame and each moving part's mesh in its own
link frame, with the joint origin given in the build frame. :func:`assemble` then centres the
whole object in x and y and stands it on z = 0 (moving the root mesh and every joint origin by
the same offset), and writes the links and joints: one joint per moving part, parent = the root,
limits [0, upper], link name = part name = semantic label.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.spec import JointSpec, JointType, LinkSpec, ObjectSpec


@dataclass(frozen=True, eq=False)
class MovingPart:
    """A child link of the root and the joint that carries it.

    Attributes:
        name: the link's name (also its part name and semantic label).
        mesh: the link's mesh in its link frame, metres.
        joint: the joint's name.
        type: ``"revolute"`` or ``"prismatic"``.
        axis: (3,) unit joint axis.
        upper: the upper limit, radians or metres (the lower one is 0, the rest state).
        origin: (3,) the joint origin in the root's build frame, metres; ``None`` when the link
            frame is the build frame itself (the mesh is used as it is and the joint origin is the
            centring offset).
    """

    name: str
    mesh: trimesh.Trimesh
    joint: str
    type: JointType
    axis: tuple[float, float, float]
    upper: float
    origin: np.ndarray | None = None

    def placed(self) -> trimesh.Trimesh:
        """The mesh at the rest state, in the root's build frame."""
        return self.mesh if self.origin is None else P.translated(self.mesh, self.origin)

    def joint_origin(self, offset: np.ndarray) -> tuple[float, ...]:
        """The joint origin after centring by ``offset`` ((3,) metres)."""
        origin = offset if self.origin is None else self.origin + offset
        return tuple(float(v) for v in origin)


def assemble(
    category: str,
    instance_id: int,
    root: str,
    root_mesh: trimesh.Trimesh,
    parts: Sequence[MovingPart],
    params: dict,
) -> ObjectSpec:
    """Centre an object on the floor and write its spec.

    Args:
        category: the category name recorded in the spec.
        instance_id: the instance id recorded in the spec.
        root: the root link's name (the canonical frame).
        root_mesh: the root link's mesh in the build frame, metres.
        parts: the moving parts, in joint order.
        params: the drawn shape parameters, recorded in the spec.

    Returns:
        The spec: links root first then the parts, joints in the parts' order, the root mesh
        and every joint origin moved so that the rest-state object is centred in x and y and its
        lowest vertex lies on z = 0.
    """
    offset = P.floor_centre_offset([root_mesh] + [part.placed() for part in parts])
    joints = tuple(
        JointSpec(
            name=part.joint,
            type=part.type,
            parent=root,
            child=part.name,
            origin_xyz=part.joint_origin(offset),
            axis=part.axis,
            lower=0.0,
            upper=part.upper,
        )
        for part in parts
    )
    links = (LinkSpec(root, root, (P.translated(root_mesh, offset),)),) + tuple(
        LinkSpec(part.name, part.name, (part.mesh,)) for part in parts
    )
    return ObjectSpec(category, instance_id, links, joints, params=params)
