"""The pinhole camera model used by every renderer and by back-projection.

Camera frame (OpenCV): x right, y down, z forward (the viewing direction); pixel (u, v) has its
centre at (u + 0.5, v + 0.5) in the continuous image plane, so a ray through pixel centre (u, v)
is ``((u + 0.5 - cx) / fx, (v + 0.5 - cy) / fy, 1)`` and depth is the z coordinate, in metres.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics in pixels; ``width`` x ``height`` image.

    The default is a 640x480 camera with a 60 degree horizontal field of view (fx = fy = 554.26),
    principal point at the image centre, no distortion.
    """

    width: int = 640
    height: int = 480
    fx: float = 554.2562584220407
    fy: float = 554.2562584220407
    cx: float = 320.0
    cy: float = 240.0

    @property
    def matrix(self) -> np.ndarray:
        """(3, 3) float64 matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def to_dict(self) -> dict:
        return asdict(self)


def backproject(depth: np.ndarray, pixels_vu: np.ndarray, intr: Intrinsics) -> np.ndarray:
    """Camera-frame points of the given pixels.

    Args:
        depth: (H, W) float32, metres (z-depth).
        pixels_vu: (M, 2) int, row and column of each pixel.
        intr: the camera.

    Returns:
        (M, 3) float32, metres, camera frame.
    """
    v = pixels_vu[:, 0].astype(np.float64)
    u = pixels_vu[:, 1].astype(np.float64)
    z = depth[pixels_vu[:, 0], pixels_vu[:, 1]].astype(np.float64)
    x = (u + 0.5 - intr.cx) / intr.fx * z
    y = (v + 0.5 - intr.cy) / intr.fy * z
    return np.stack([x, y, z], axis=1).astype(np.float32)


def look_at(
    eye: np.ndarray, target: np.ndarray, up: tuple[float, float, float] = (0.0, 0.0, 1.0)
) -> np.ndarray:
    """World-from-camera pose of a camera at ``eye`` looking at ``target``.

    Args:
        eye, target: (3,) metres, world frame.
        up: (3,) world direction that appears up in the image (image y points against it).

    Returns:
        (4, 4) float64 ``world_from_camera`` (OpenCV camera axes).
    """
    z = np.asarray(target, float) - np.asarray(eye, float)
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, float))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: the viewing direction is parallel to up")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, z, eye
    return pose
