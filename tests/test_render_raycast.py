"""The ray casting renderer against analytic depth and against a full, unwindowed cast."""

from __future__ import annotations

import numpy as np
import open3d as o3d
import trimesh
from scipy.spatial.transform import Rotation

from datasets.render.base import BACKGROUND, MeshArrays
from datasets.render.raycast import RaycastRenderer, SupportRect, pixel_directions
from geometry.camera import Intrinsics, backproject, look_at
from geometry.rigid import invert, make_pose


def _box(size, centre=(0, 0, 0)) -> MeshArrays:
    m = trimesh.creation.box(size)
    return MeshArrays(np.asarray(m.vertices) + centre, np.asarray(m.faces, np.int32))


def test_box_face_depth_is_exact_and_ids_are_parts():
    intr = Intrinsics()
    # camera at the origin looking down +z (world = camera frame), a box whose near face is at 1 m
    renderer = RaycastRenderer([_box((0.2, 0.2, 0.2), (0, 0, 1.1))], None, intr)
    out = renderer.render(np.eye(4), np.eye(4)[None])
    v, u = int(intr.cy), int(intr.cx)
    assert out.depth.dtype == np.float32 and out.part_id.dtype == np.int16
    assert abs(out.depth[v, u] - 1.0) < 1e-6
    assert out.part_id[v, u] == 0
    assert out.part_id[0, 0] == BACKGROUND and out.depth[0, 0] == 0.0
    # the box's face spans 0.2 m at 1 m: 0.2 * fx pixels wide
    width = (out.part_id[v] == 0).sum()
    assert abs(width - 0.2 * intr.fx) <= 2
    # back-projected face pixels lie on the plane z = 1 within the box's extent
    pts = backproject(out.depth, np.argwhere(out.part_id == 0), intr)
    np.testing.assert_allclose(pts[:, 2], 1.0, atol=1e-5)
    assert np.abs(pts[:, :2]).max() <= 0.1 + 1e-5


def test_support_plane_depth_matches_the_analytic_plane():
    intr = Intrinsics()
    world_from_camera = look_at(np.array([0.0, -1.0, 1.0]), np.zeros(3))
    renderer = RaycastRenderer([_box((0.01, 0.01, 0.01), (5, 5, 5))], SupportRect(2, 2), intr)
    out = renderer.render(invert(world_from_camera), np.eye(4)[None])
    support = out.part_id == 1
    assert support.sum() > 0.3 * support.size
    pts_cam = backproject(out.depth, np.argwhere(support), intr)
    pts_world = pts_cam @ world_from_camera[:3, :3].T + world_from_camera[:3, 3]
    np.testing.assert_allclose(pts_world[:, 2], 0.0, atol=1e-5)
    assert np.abs(pts_world[:, :2]).max() <= 1.0 + 1e-4


def test_windowed_cast_equals_a_full_cast_with_occlusion():
    intr = Intrinsics()
    parts = [_box((0.3, 0.2, 0.05), (0, 0, 0.025)), _box((0.05, 0.05, 0.2), (0.05, 0, 0.15))]
    # the second part turned as well: each part's rays are cast in its own frame
    turn = Rotation.from_euler("zx", [30, 10], degrees=True).as_matrix()
    links = np.stack([make_pose(), make_pose(turn, [0.02, 0.01, 0.0])])
    world_from_camera = look_at(np.array([0.4, -0.5, 0.6]), np.array([0, 0, 0.05]))
    camera_from_world = invert(world_from_camera)
    out = RaycastRenderer(parts, SupportRect(1.5, 1.5), intr).render(camera_from_world, links)

    # reference: every mesh and the support as triangles, every ray cast
    scene = o3d.t.geometry.RaycastingScene()
    for k, mesh in enumerate(parts):
        v = (
            mesh.vertices @ (camera_from_world @ links[k])[:3, :3].T
            + (camera_from_world @ links[k])[:3, 3]
        )
        scene.add_triangles(v.astype(np.float32), mesh.faces.astype(np.uint32))
    plane = np.array([[-0.75, -0.75, 0], [0.75, -0.75, 0], [0.75, 0.75, 0], [-0.75, 0.75, 0]])
    plane = plane @ camera_from_world[:3, :3].T + camera_from_world[:3, 3]
    scene.add_triangles(plane.astype(np.float32), np.array([[0, 1, 2], [0, 2, 3]], np.uint32))
    directions = pixel_directions(intr)
    rays = np.concatenate([np.zeros_like(directions), directions], axis=-1)
    hits = scene.cast_rays(o3d.core.Tensor(rays))
    ids = hits["geometry_ids"].numpy().view(np.int32)
    agree = ids == out.part_id
    assert agree.mean() > 0.9995  # only pixels exactly on the support's edge may differ
    both = (ids >= 0) & agree
    np.testing.assert_allclose(out.depth[both], hits["t_hit"].numpy()[both], atol=1e-5)
    assert {0, 1, 2} <= set(np.unique(out.part_id))


def test_a_mesh_hull_is_its_convex_hull_vertices_computed_once():
    sphere = trimesh.creation.icosphere(subdivisions=2)  # 162 vertices, all on the hull
    inside = np.random.default_rng(0).uniform(-0.3, 0.3, (50, 3))  # well inside the unit sphere
    mesh = MeshArrays(np.vstack([sphere.vertices, inside]), np.asarray(sphere.faces, np.int32))
    hull = mesh.hull
    assert hull.shape == (len(sphere.vertices), 3)
    np.testing.assert_allclose(np.linalg.norm(hull, axis=1), 1.0)
    assert mesh.hull is hull  # cached: the robot's meshes serve every video of a worker
    small = _box((0.1, 0.2, 0.3))  # 8 vertices: a small mesh keeps all of them
    np.testing.assert_array_equal(small.hull, small.vertices)
