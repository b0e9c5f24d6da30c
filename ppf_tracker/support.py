"""Finding the support the object stands on (a floor or table top) in the cropped cloud.

A real crop of an object holds some points of what it stands on (ReArt-Videos and RobotArm-
Videos crop the instance mask grown by a few pixels). Those points sit next to the lowest part
and are assigned to it: on RobotArm-Videos validation videos they were 13-23% of the cloud
against 1.5-8% for the robot's base link, whose model and registration then slid along the
floor. The support is found among the points that lie outside every part's posed box (the
tracker's own estimates, no ground truth): when most of them lie on one plane, every point of
that plane is dropped, the ones beside the lowest part included, unless as many of the plane's
points lie inside the boxes (then the plane is a part's own flat face).
"""

from __future__ import annotations

import numpy as np
import open3d as o3d

from geometry.boxes import box_distance


def support_points(
    points: np.ndarray,
    poses: np.ndarray,
    extents: np.ndarray,
    root: int = 0,
    distance_m: float = 0.008,
    box_margin_m: float = 0.01,
    min_share: float = 0.03,
    iterations: int = 100,
) -> np.ndarray:
    """(N,) bool: the points of the support plane (all False when there is none).

    Args:
        points: (N, 3) metres, camera frame.
        poses: (K, 4, 4) camera_from_part estimates; extents: (K, 3) metres.
        root: the root part, whose z axis is the object's up (PROTOCOL.md's canonical frame):
            the support is perpendicular to it (within 25 degrees) and below every part's
            centre, the root's by at least a fifth of its height.
        distance_m: a point this close to the plane is on it, metres.
        box_margin_m: a point farther than this from every posed box is outside them.
        min_share: the plane needs at least this share of the cloud, and of the outside points
            at least half.
        iterations: RANSAC iterations (seeded, so the result is repeatable).
    """
    points = np.asarray(points, np.float64)
    out = np.zeros(len(points), bool)
    outside = box_distance(points, poses, extents).min(axis=1) > box_margin_m
    if outside.sum() < max(min_share * len(points), 10):
        return out
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points[outside]))
    o3d.utility.random.seed(0)
    model, found = cloud.segment_plane(distance_m, 3, iterations)
    if len(found) < max(min_share * len(points), 0.5 * outside.sum()):
        return out
    normal, offset = np.asarray(model[:3]), float(model[3])
    offset /= np.linalg.norm(normal)
    normal = normal / np.linalg.norm(normal)
    up = poses[root, :3, 2]
    if normal @ up < 0:
        normal, offset = -normal, -offset
    if normal @ up < np.cos(np.deg2rad(25.0)):
        return out
    height = poses[:, :3, 3] @ normal + offset  # of every part centre above the plane
    if height.min() <= 0 or height[root] < 0.2 * extents[root, 2]:
        return out
    on_plane = np.abs(points @ normal + offset) < distance_m
    if (on_plane & ~outside).sum() >= (on_plane & outside).sum():
        return out
    return on_plane
