"""SAPIEN's camera renderer: analytic depth, agreement with ray casting, and refusal without Vulkan.

The rendering tests need a Vulkan device SAPIEN can use (a GPU, or Mesa >= 25's lavapipe); where
there is none they skip with the probe's reason, and the refusal test runs instead.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from datasets.render.base import BACKGROUND, MeshArrays
from datasets.render.raycast import RaycastRenderer, SupportRect
from datasets.render.sapien_camera import (
    SapienRenderer,
    camera_entity_pose,
    import_sapien,
    to_sapien_pose,
    vulkan_available,
)
from geometry.camera import Intrinsics, look_at
from geometry.rigid import invert, make_pose

_AVAILABLE, _REASON = vulkan_available()
needs_vulkan = pytest.mark.skipif(not _AVAILABLE, reason=_REASON)


def _box(extents) -> MeshArrays:
    mesh = trimesh.creation.box(extents=extents)
    return MeshArrays(
        vertices=np.asarray(mesh.vertices, np.float64), faces=np.asarray(mesh.faces, np.int32)
    )


@needs_vulkan
def test_box_depth_at_centre_pixel_is_analytic():
    intr = Intrinsics()
    # A 0.2 m cube on the support, its top face at z = 0.2; the camera 2 m above, looking down.
    renderer = SapienRenderer([_box([0.2, 0.2, 0.2])], SupportRect(1.0, 1.0), intr)
    camera_from_world = invert(
        look_at(np.array([0.0, 0.0, 2.0]), np.zeros(3), up=np.array([0.0, 1.0, 0.0]))
    )
    world_from_links = make_pose(translation=[0.0, 0.0, 0.1])[None]
    out = renderer.render(camera_from_world, world_from_links)

    assert out.depth.shape == (intr.height, intr.width) and out.depth.dtype == np.float32
    assert out.part_id.shape == (intr.height, intr.width) and out.part_id.dtype == np.int16
    v, u = intr.height // 2, intr.width // 2
    assert abs(float(out.depth[v, u]) - 1.8) < 1e-3
    assert out.part_id[v, u] == 0
    # 100 px right of centre: x = 100 / fx * 2 m ~ 0.36 m, on the support (half-width 0.5 m).
    assert out.part_id[v, u + 100] == 1
    assert abs(float(out.depth[v, u + 100]) - 2.0) < 1e-3
    # 300 px right: x ~ 1.08 m, past the support.
    assert out.part_id[v, u + 300] == BACKGROUND
    assert out.depth[v, u + 300] == 0.0
    assert np.all((out.part_id == BACKGROUND) == (out.depth == 0.0))


@needs_vulkan
def test_agrees_with_ray_casting():
    intr = Intrinsics()
    meshes = [_box([0.3, 0.2, 0.25]), _box([0.05, 0.25, 0.15])]
    support = SupportRect(1.5, 1.2)
    world_from_links = np.stack(
        [
            make_pose(Rotation.from_euler("z", 0.3).as_matrix(), [0.0, 0.0, 0.125]),
            make_pose(Rotation.from_euler("xz", [0.2, -0.4]).as_matrix(), [0.25, 0.15, 0.2]),
        ]
    )
    camera_from_world = invert(look_at(np.array([1.1, -0.8, 0.9]), np.array([0.0, 0.0, 0.12])))

    ours = SapienRenderer(meshes, support, intr).render(camera_from_world, world_from_links)
    ref = RaycastRenderer(meshes, support, intr).render(camera_from_world, world_from_links)

    same = ours.part_id == ref.part_id
    assert same.mean() >= 0.99
    assert {0, 1, 2} <= set(np.unique(ref.part_id).tolist())
    both = same & (ref.part_id != BACKGROUND)
    assert both.sum() > 10_000
    diff = np.abs(ours.depth[both].astype(np.float64) - ref.depth[both])
    assert np.median(diff) < 1e-3


@pytest.mark.skipif(_AVAILABLE, reason="Vulkan is available here; the refusal path cannot run")
def test_without_vulkan_probe_is_quick_and_renderer_refuses():
    vulkan_available.cache_clear()
    start = time.monotonic()
    ok, reason = vulkan_available()
    elapsed = time.monotonic() - start
    assert ok is False
    assert isinstance(reason, str) and reason.strip()
    assert elapsed < 30.0
    assert vulkan_available() == (ok, reason)  # cached
    with pytest.raises(RuntimeError) as info:
        SapienRenderer([_box([0.1, 0.1, 0.1])], None, Intrinsics())
    assert str(info.value) == reason


# These need no device: SAPIEN computes poses and camera matrices on the CPU.


def test_to_sapien_pose_round_trips_with_wxyz_quaternion():
    pose = make_pose(Rotation.from_euler("xyz", [0.3, -1.1, 2.0]).as_matrix(), [0.1, -2.0, 0.7])
    sp = to_sapien_pose(pose)
    assert np.allclose(sp.to_transformation_matrix(), pose, atol=1e-6)
    # wxyz: a 90 degree turn about z has q = (cos 45, 0, 0, sin 45).
    q = to_sapien_pose(make_pose(Rotation.from_euler("z", np.pi / 2).as_matrix())).q
    assert np.allclose(q, [np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)], atol=1e-6)


def test_camera_pose_and_projection_match_opencv_convention():
    sapien = import_sapien()
    intr = Intrinsics(fx=554.0, fy=550.0, cx=321.0, cy=239.5)
    camera = sapien.render.RenderCameraComponent(intr.width, intr.height)
    camera.set_perspective_parameters(0.01, 12.0, intr.fx, intr.fy, intr.cx, intr.cy, 0.0)
    assert np.allclose(camera.get_intrinsic_matrix(), intr.matrix)
    mount = sapien.Entity()
    mount.add_component(camera)
    world_from_camera = look_at(np.array([1.1, -0.8, 0.9]), np.array([0.0, 0.0, 0.12]))
    camera_from_world = invert(world_from_camera)
    mount.set_pose(to_sapien_pose(camera_entity_pose(camera_from_world)))
    # SAPIEN's extrinsic matrix is OpenCV camera_from_world ...
    assert np.allclose(camera.get_extrinsic_matrix(), camera_from_world[:3], atol=1e-5)
    # ... and its model matrix is world_from_(OpenGL camera: x right, y up, z back).
    gl_from_cv = np.diag([1.0, -1.0, -1.0, 1.0])
    assert np.allclose(camera.get_model_matrix(), world_from_camera @ gl_from_cv.T, atol=1e-5)
    # The projection sends an OpenCV camera point to the continuous window coordinate
    # (fx x / z + cx, fy y / z + cy) (Vulkan viewport, y down), the convention of geometry.camera.
    p_cv = np.array([0.3, -0.2, 2.5])
    clip = camera.get_projection_matrix().astype(np.float64) @ np.append(
        gl_from_cv[:3, :3] @ p_cv, 1
    )
    ndc = clip[:3] / clip[3]
    u, v = (ndc[0] + 1) / 2 * intr.width, (ndc[1] + 1) / 2 * intr.height
    assert abs(u - (intr.fx * p_cv[0] / p_cv[2] + intr.cx)) < 1e-3
    assert abs(v - (intr.fy * p_cv[1] / p_cv[2] + intr.cy)) < 1e-3
    assert 0.0 < ndc[2] < 1.0
