"""What every renderer takes and returns.

A renderer is built once per video from the object's part meshes (each in its part's link frame)
and an optional static support mesh (world frame), then called once per frame with the camera
pose and the link poses of that frame.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from geometry.camera import Intrinsics

BACKGROUND = -1
"""Part id of a pixel that hits nothing."""


@dataclass(frozen=True, eq=False)
class MeshArrays:
    """A triangle mesh. vertices: (V, 3) float64 metres; faces: (F, 3) int32."""

    vertices: np.ndarray
    faces: np.ndarray

    @functools.cached_property
    def hull(self) -> np.ndarray:
        """(H, 3) the vertices of the convex hull, computed once per mesh (a robot's meshes
        serve every video of a worker); all of them for a small mesh (64 or fewer) or a
        degenerate one (flat), whose hull qhull cannot build."""
        vertices = np.asarray(self.vertices, np.float64)
        if len(vertices) <= 64:
            return vertices
        try:
            return vertices[ConvexHull(vertices).vertices]
        except QhullError:
            return vertices


@dataclass(frozen=True, eq=False)
class RenderOutput:
    """One rendered frame.

    Attributes:
        depth: (H, W) float32, metres, z-depth in the camera frame; 0 where nothing is hit.
        part_id: (H, W) int16; k in [0, K) for part k, K for the support, -1 for background.
    """

    depth: np.ndarray
    part_id: np.ndarray


class Renderer(Protocol):
    """Renders posed part meshes; see the module docstring."""

    intrinsics: Intrinsics

    def render(self, camera_from_world: np.ndarray, world_from_links: np.ndarray) -> RenderOutput:
        """Render one frame.

        Args:
            camera_from_world: (4, 4) float64.
            world_from_links: (K, 4, 4) float64, the pose of each part's link frame (the frame
                its mesh is expressed in).
        """
        ...
