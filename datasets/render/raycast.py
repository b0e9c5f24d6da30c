"""The default renderer: open3d's RaycastingScene on the CPU, plus an analytic support plane.

Rays go through pixel centres with z = 1 in the camera frame, so ``t_hit`` is z-depth. Every
mesh (a part, in its link frame, or a distractor, in the world frame) gets a scene of its own,
built once: a frame moves the rays into each mesh's frame instead of moving the mesh into the
camera frame, so no bounding-volume hierarchy is rebuilt per frame (on the robot arm's 135k
triangles the rebuild took about 85 ms of a 107 ms cast, measured). A rigid motion keeps the
ray parameter, so ``t_hit`` in the mesh's frame is still the camera's z-depth. Each mesh's rays
are only those inside its own projected bounding rectangle (casting all 307k pixels would
dominate the frame), the rectangle from the projection of its convex hull's vertices (the
extremes of a projection are at hull vertices). On one core a hit costs 107-332 ns and a miss
inside the rectangle 39-136 ns (100 frames each of a ReArt-Videos drawer, a PM-Videos laptop
and the Panda, in that order of cost; a 2-core AMD EPYC, 2026-12-17). Because the misses are
cheap, casting only the rays inside a box around each mesh, projected, row by row, spared a
third of the drawer's rays but made the drawer's, the laptop's and the Panda's renders 18-19%
slower: building the runs and gathering their rays cost more than the misses. One scene per
frame with every part's triangles moved into the camera frame, cast once over the parts'
rectangle, took 49-52 ms a frame on a ReArt-Videos drawer (1,056 triangles) against 34-40 ms
for the scenes per mesh (30 frames, one thread, the same machine, 2026-12-25; the robot's
135k triangles: 113-120 against 17 ms): building a scene costs more than the rays it
spares, and its depths differ from these by up to 7e-7 m (an earlier measurement with every
mesh in the scene, docs/PPF_TRACKER.md, found the same). The support (a
table top or the floor) is a rectangle in the world plane z = 0, intersected analytically with
every ray.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

from datasets.render.base import BACKGROUND, MeshArrays, RenderOutput
from geometry.camera import Intrinsics
from geometry.rigid import apply, invert


@dataclass(frozen=True)
class SupportRect:
    """A rectangle in the world plane z = 0, centred at the origin, ``size_x`` x ``size_y`` m."""

    size_x: float
    size_y: float


def pixel_directions(intr: Intrinsics) -> np.ndarray:
    """(H, W, 3) float32 ray directions through the pixel centres, camera frame, z = 1."""
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    d = np.stack(
        [(u + 0.5 - intr.cx) / intr.fx, (v + 0.5 - intr.cy) / intr.fy, np.ones(u.shape)], axis=-1
    )
    return d.astype(np.float32)


def _support_depth(
    intr: Intrinsics, camera_from_world: np.ndarray, support: SupportRect
) -> np.ndarray:
    """(H, W) float32 z-depth of the support rectangle per pixel, inf where it is missed.

    A pixel's ray in the world is ``R @ (x_u, y_v, 1)``: every world component is a sum of a
    term in the column and a term in the row, so the intersection with z = 0 is computed from
    two broadcast vectors instead of a (H, W, 3) product.
    """
    world_from_camera = invert(camera_from_world)
    rot = world_from_camera[:3, :3].astype(np.float32)
    origin = world_from_camera[:3, 3].astype(np.float32)
    x_u = ((np.arange(intr.width) + 0.5 - intr.cx) / intr.fx).astype(np.float32)
    y_v = ((np.arange(intr.height) + 0.5 - intr.cy) / intr.fy).astype(np.float32)
    d = [rot[i, 0] * x_u[None, :] + (rot[i, 1] * y_v[:, None] + rot[i, 2]) for i in range(3)]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = -origin[2] / d[2]  # z-depth, since a ray's direction has z = 1 in the camera frame
        inside = (
            (s > 0)
            & (np.abs(origin[0] + s * d[0]) <= support.size_x / 2)
            & (np.abs(origin[1] + s * d[1]) <= support.size_y / 2)
        )
    s[~inside] = np.inf
    return s


class RaycastRenderer:
    """Depth and part ids by ray casting.

    Args:
        part_meshes: K meshes, each in its part's link frame.
        support: an optional support rectangle in the world plane z = 0; its pixels get part id K.
        static_meshes: other objects in the scene (distractors), world frame; the i-th one's
            pixels get part id K + 1 + i.
        intrinsics: the camera.
        max_depth: metres; farther hits read as no return (depth 0, background).
        threads: ray casting threads (0 = open3d's default, all cores).
    """

    def __init__(
        self,
        part_meshes: list[MeshArrays],
        support: SupportRect | None,
        intrinsics: Intrinsics,
        max_depth: float = 6.0,
        threads: int = 0,
        static_meshes: list[MeshArrays] | None = None,
    ) -> None:
        self.intrinsics = intrinsics
        self._n_parts = len(part_meshes)
        self._meshes = list(part_meshes) + list(static_meshes or [])
        self._ids = list(range(self._n_parts)) + [
            self._n_parts + 1 + i for i in range(len(static_meshes or []))
        ]
        self._support = support
        self._max_depth = max_depth
        self._threads = threads
        self._directions = pixel_directions(intrinsics)
        self._scenes = [self._scene(mesh) for mesh in self._meshes]
        self._hulls = [mesh.hull for mesh in self._meshes]

    def _scene(self, mesh: MeshArrays) -> o3d.t.geometry.RaycastingScene:
        scene = o3d.t.geometry.RaycastingScene(nthreads=self._threads)
        scene.add_triangles(
            np.ascontiguousarray(mesh.vertices, np.float32), mesh.faces.astype(np.uint32)
        )
        return scene

    def _object_window(self, verts_cam: np.ndarray) -> tuple[int, int, int, int]:
        """Pixel rectangle (v0, v1, u0, u1) that holds the projection of camera-frame vertices."""
        intr = self.intrinsics
        if np.any(verts_cam[:, 2] <= 1e-6):  # something at or behind the camera: cast all
            return 0, intr.height, 0, intr.width
        u = verts_cam[:, 0] / verts_cam[:, 2] * intr.fx + intr.cx
        v = verts_cam[:, 1] / verts_cam[:, 2] * intr.fy + intr.cy
        u0, u1 = (
            int(np.clip(np.floor(u.min()) - 1, 0, intr.width)),
            int(np.clip(np.ceil(u.max()) + 1, 0, intr.width)),
        )
        v0, v1 = (
            int(np.clip(np.floor(v.min()) - 1, 0, intr.height)),
            int(np.clip(np.ceil(v.max()) + 1, 0, intr.height)),
        )
        return v0, v1, u0, u1

    def render(self, camera_from_world: np.ndarray, world_from_links: np.ndarray) -> RenderOutput:
        """See :class:`datasets.render.base.Renderer`."""
        intr = self.intrinsics
        depth = np.full((intr.height, intr.width), np.inf, dtype=np.float32)
        part_id = np.full((intr.height, intr.width), BACKGROUND, dtype=np.int16)
        if self._support is not None:
            depth = _support_depth(intr, camera_from_world, self._support)
            part_id[np.isfinite(depth)] = self._n_parts
        for g, (scene, hull, mesh_id) in enumerate(
            zip(self._scenes, self._hulls, self._ids, strict=True)
        ):
            camera_from_mesh = (
                camera_from_world @ world_from_links[g] if g < self._n_parts else camera_from_world
            )
            v0, v1, u0, u1 = self._object_window(apply(camera_from_mesh, hull))
            if v1 <= v0 or u1 <= u0:
                continue
            mesh_from_camera = invert(camera_from_mesh).astype(np.float32)
            rays = np.empty((v1 - v0, u1 - u0, 6), np.float32)
            rays[..., :3] = mesh_from_camera[:3, 3]
            # contiguous directions: a quarter faster than from (H, W, 6) rays, the same bits
            np.matmul(self._directions[v0:v1, u0:u1], mesh_from_camera[:3, :3].T, out=rays[..., 3:])
            hits = scene.cast_rays(o3d.core.Tensor.from_numpy(rays), nthreads=self._threads)
            t_hit = hits["t_hit"].numpy()
            window_depth, window_id = depth[v0:v1, u0:u1], part_id[v0:v1, u0:u1]
            nearer = t_hit < window_depth  # a miss is inf and never nearer
            window_depth[nearer] = t_hit[nearer]
            window_id[nearer] = mesh_id
        far = depth > self._max_depth  # inf where nothing is hit, so misses land here too
        part_id[far] = BACKGROUND
        depth[far] = 0.0
        return RenderOutput(depth=depth, part_id=part_id)
