"""Part frames and extents as PROTOCOL.md defines them, and joint axes in parent part frames.

Part frame: origin at the centre of the part's tight axis-aligned bounding box in the canonical
frame (the object's root frame with every joint at rest), axes those of the canonical frame,
moving rigidly with the part. Extents: that box's side lengths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from datasets.partnet_loader import ArticulatedObject
from geometry.rigid import apply, invert, make_pose


@dataclass(frozen=True, eq=False)
class PartFrames:
    """Constant per-object quantities.

    Attributes:
        link_from_part: (K, 4, 4) float64, each part frame in its link frame.
        extents: (K, 3) float64 metres, the part box's side lengths.
        axis_direction: (J, 3) float64 unit vectors, each joint's axis in its parent part's frame.
        axis_point: (J, 3) float64 metres, a point on each joint's axis in its parent part's frame.
    """

    link_from_part: np.ndarray
    extents: np.ndarray
    axis_direction: np.ndarray
    axis_point: np.ndarray


def compute_part_frames(obj: ArticulatedObject, rest_link_poses: np.ndarray) -> PartFrames:
    """Part frames of ``obj``.

    Args:
        obj: the object.
        rest_link_poses: (K, 4, 4) float64 ``object_from_link`` at the rest state.
    """
    link_from_part, extents = [], []
    for k, part in enumerate(obj.parts):
        canonical = apply(rest_link_poses[k], part.mesh.vertices)
        lo, hi = canonical.min(axis=0), canonical.max(axis=0)
        extents.append(hi - lo)
        link_from_part.append(invert(rest_link_poses[k]) @ make_pose(translation=(lo + hi) / 2))
    link_from_part = np.stack(link_from_part)
    directions, points = [], []
    for joint in obj.joints:
        part_from_joint = invert(link_from_part[joint.parent]) @ joint.parent_from_joint
        directions.append(part_from_joint[:3, :3] @ joint.axis)
        points.append(part_from_joint[:3, 3])
    n_joints = len(obj.joints)
    return PartFrames(
        link_from_part=link_from_part,
        extents=np.stack(extents),
        axis_direction=np.array(directions, dtype=np.float64).reshape(n_joints, 3),
        axis_point=np.array(points, dtype=np.float64).reshape(n_joints, 3),
    )
