"""Finding the support the object stands on (a floor or table top) in the cropped cloud.

A real crop of an object holds some points of what it stands on (ReArt-Videos and RobotArm-
Videos crop the instance mask grown by a few pixels). Those points sit next to the lowest part
and are assigned to it: on RobotArm-Videos validation videos they were 13-23% of the cloud
against 1.5-8% for the robot's base link, whose model and registration then slid along the
floor. The support is found among the points that lie outside every part's posed box (the
tracker's own estimates, no ground truth): when most of them lie on one plane, every point of
that plane is dropped, the ones beside the lowest part included, unless as many of the plane's
points lie inside the boxes (then the plane is a part's own flat face). The plane's normal is
also the object's up (an object stands upright on its support): :func:`levelled` turns the
root part's estimate onto it.

The plane is found by RANSAC in numpy with a fixed seed (:func:`fit_plane`): open3d's
``segment_plane`` runs its iterations in parallel and, seeded or not, did not return the same
plane for the same points from one process to the next, which made PPF-Tracker's robot tracks
differ between two runs of the same evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from geometry.boxes import box_distance


@dataclass(frozen=True, eq=False)
class Support:
    """The plane an object stands on, camera frame: ``normal . x + offset = 0`` on it.

    Attributes:
        normal: (3,) unit vector, on the object's side (along the root part's up axis).
        offset: metres.
        on_plane: (N,) bool, the cloud's points within ``distance_m`` of the plane.
        outside_share: the share of the points outside every part's box that lie on it.
    """

    normal: np.ndarray
    offset: float
    on_plane: np.ndarray
    outside_share: float


def find_support(
    points: np.ndarray,
    poses: np.ndarray,
    extents: np.ndarray,
    root: int = 0,
    distance_m: float = 0.008,
    box_margin_m: float = 0.01,
    min_share: float = 0.03,
    min_outside_share: float = 0.5,
    iterations: int = 100,
) -> Support | None:
    """The support plane of the cloud, or None when there is none.

    Args:
        points: (N, 3) metres, camera frame.
        poses: (K, 4, 4) camera_from_part estimates; extents: (K, 3) metres.
        root: the root part, whose z axis is the object's up (PROTOCOL.md's canonical frame):
            the support is perpendicular to it (within 25 degrees) and below every part's
            centre, the root's by at least a fifth of its height.
        distance_m: a point this close to the plane is on it, metres.
        box_margin_m: a point farther than this from every posed box is outside them.
        min_share: the plane needs at least this share of the cloud.
        min_outside_share: the plane needs at least this share of the points outside the
            boxes (dropping its points asks for half; levelling on it for less).
        iterations: RANSAC iterations (seeded, so the result is repeatable).
    """
    points = np.asarray(points, np.float64)
    outside = box_distance(points, poses, extents).min(axis=1) > box_margin_m
    if outside.sum() < max(min_share * len(points), 10):
        return None
    normal, offset, found = fit_plane(points[outside], distance_m, iterations)
    if found.sum() < max(min_share * len(points), min_outside_share * outside.sum()):
        return None
    up = poses[root, :3, 2]
    if normal @ up < 0:
        normal, offset = -normal, -offset
    if normal @ up < np.cos(np.deg2rad(25.0)):
        return None
    height = poses[:, :3, 3] @ normal + offset  # of every part centre above the plane
    if height.min() <= 0 or height[root] < 0.2 * extents[root, 2]:
        return None
    on_plane = np.abs(points @ normal + offset) < distance_m
    if (on_plane & ~outside).sum() >= (on_plane & outside).sum():
        return None
    return Support(normal, offset, on_plane, float(found.sum() / outside.sum()))


def levelled(pose: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(4, 4) ``pose`` turned about its own origin by the smallest rotation that puts its z axis
    along the (3,) unit ``normal``: an object standing on its support has its up axis along
    the plane's normal, so this removes the tilt of an estimate and keeps its turn about the
    vertical and its position."""
    turn, _ = Rotation.align_vectors(np.asarray(normal, float)[None], pose[None, :3, 2])
    out = np.array(pose, np.float64, copy=True)
    out[:3, :3] = turn.as_matrix() @ out[:3, :3]
    return out


def fit_plane(
    points: np.ndarray, distance_m: float, iterations: int, seed: int = 0
) -> tuple[np.ndarray, float, np.ndarray]:
    """The plane most points lie on, by RANSAC, refitted to its inliers by least squares.

    Each of ``iterations`` hypotheses is the plane through three points drawn with a generator
    seeded by ``seed`` (so the same points give the same plane); the one with the most points
    within ``distance_m`` wins (the first, on a tie), and its inliers are refitted.

    Args:
        points: (N, 3) metres, N >= 3.
        distance_m: a point this close to a plane is on it, metres.
        iterations: number of hypotheses.

    Returns:
        normal (3,) unit vector, offset (metres, ``normal . x + offset = 0`` on the plane) and
        (N,) bool, the points within ``distance_m`` of the refitted plane.
    """
    points = np.asarray(points, np.float64)
    rng = np.random.default_rng(seed)
    a, b, c = points[rng.integers(0, len(points), (3, iterations))]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-12  # three distinct, non-collinear points
    if not ok.any():
        return np.array([0.0, 0.0, 1.0]), 0.0, np.zeros(len(points), bool)
    normals = normals[ok] / norms[ok, None]
    offsets = -np.einsum("ij,ij->i", normals, a[ok])
    counts = (np.abs(points @ normals.T + offsets) < distance_m).sum(axis=0)
    best = int(np.argmax(counts))
    inliers = np.abs(points @ normals[best] + offsets[best]) < distance_m
    centre = points[inliers].mean(axis=0)
    normal = np.linalg.svd(points[inliers] - centre, full_matrices=False)[2][2]
    offset = -float(normal @ centre)
    return normal, offset, np.abs(points @ normal + offset) < distance_m
