"""An optional renderer: SAPIEN 3's rasterising camera, for machines with a usable Vulkan device.

It produces the same :class:`~datasets.render.base.RenderOutput` as
:class:`~datasets.render.raycast.RaycastRenderer` (z-depth in metres, 0 for no return; part id k
for part k, K for the support, -1 for background) from the same inputs, so the two can be swapped.

SAPIEN's renderer needs Vulkan with ``descriptorBindingPartiallyBound``; without a GPU (or with an
old software driver) ``sapien.render.RenderSystem()`` raises "failed to find a rendering device".
:func:`vulkan_available` finds out once per process, in a child process (so a driver that crashes
or hangs cannot take this one with it), and :class:`SapienRenderer` refuses to start without it.

Frames and conventions:

* ppfbench camera frame (OpenCV): x right, y down, z forward. SAPIEN's camera *entity* frame:
  x forward, y left, z up; SAPIEN's rendering (OpenGL) camera frame: x right, y up, z backward,
  which is the frame of the ``Position`` picture. So z-depth is ``-Position[..., 2]``.
* Intrinsics: SAPIEN's projection (``set_perspective_parameters``) maps a camera point to the
  continuous window coordinate ``u = fx * x / z + cx`` (OpenCV axes), and Vulkan rasterises at
  pixel centres, so pixel ``u`` is sampled at ``u + 0.5``. That is ppfbench's convention too
  (:mod:`geometry.camera`), so fx, fy, cx, cy are passed through unchanged.
* ``Position[..., 3]`` is the hardware depth in [0, 1]; 1 (the clear value) means no surface.
* ``Segmentation[..., 0]`` is the per-scene render id of the visual shape, ``[..., 1]`` the
  per-scene id of its entity. Each part (and the support) is one entity with one shape.
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
import warnings
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from datasets.render.base import BACKGROUND, MeshArrays, RenderOutput
from datasets.render.raycast import SupportRect
from geometry.camera import Intrinsics
from geometry.rigid import invert

_PROBE_TIMEOUT_S = 60.0
_NEAR = 0.01
"""Metres; nearer surfaces are clipped by the near plane (the ray caster has none)."""

_CV_FROM_SAPIEN_CAMERA = np.array(
    [[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)
"""(4, 4) pose of SAPIEN's camera entity frame (x forward, y left, z up) in the OpenCV camera
frame (x right, y down, z forward): its columns are the SAPIEN axes in OpenCV coordinates."""

# Run in a child process: build a render system and take one tiny picture. Prints "ok" on success,
# else one line "error: <Type>: <message>".
_PROBE_SCRIPT = """
import warnings
warnings.filterwarnings("ignore")
try:
    import sapien
    try:
        sapien.render.set_log_level("off")
    except Exception:
        pass
    scene = sapien.Scene([sapien.render.RenderSystem()])
    camera = sapien.render.RenderCameraComponent(8, 8)
    mount = sapien.Entity()
    mount.add_component(camera)
    scene.add_entity(mount)
    scene.update_render()
    camera.take_picture()
    camera.get_picture("Position")
    camera.get_picture("Segmentation")
except BaseException as exc:
    message = " ".join(str(exc).split()) or "no message"
    print("error: " + type(exc).__name__ + ": " + message, flush=True)
else:
    print("ok", flush=True)
"""


def import_sapien() -> Any:
    """The ``sapien`` module, imported without its "Failed to find system libvulkan" warning."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*libvulkan.*")
        warnings.filterwarnings("ignore", message=".*ICD file.*")
        import sapien
    return sapien


@functools.lru_cache(maxsize=1)
def vulkan_available() -> tuple[bool, str]:
    """Whether SAPIEN's camera renderer can run on this machine; the answer is cached.

    A child process creates a SAPIEN render system and takes one 8x8 picture, so a missing device,
    a driver without the features SAPIEN needs, a crash or a hang (killed after 60 s) all read as
    unavailable instead of affecting this process.

    Returns:
        ``(True, "")`` when a picture could be taken, else ``(False, reason)`` with a one-sentence
        reason.
    """
    try:
        proc = subprocess.run(
            [sys.executable, "-W", "ignore", "-c", _PROBE_SCRIPT],
            capture_output=True,
            text=True,
            timeout=_PROBE_TIMEOUT_S,
            env=os.environ.copy(),
            check=False,
        )
    except subprocess.TimeoutExpired:
        return False, (
            f"SAPIEN's renderer did not start within {_PROBE_TIMEOUT_S:.0f} s "
            "(Vulkan device probe timed out)."
        )
    except OSError as exc:
        return False, f"Could not run the SAPIEN Vulkan probe ({exc})."
    lines = [line.strip() for line in proc.stdout.splitlines() if line.strip()]
    if lines and lines[-1] == "ok" and proc.returncode == 0:
        return True, ""
    errors = [line for line in lines if line.startswith("error: ")]
    if errors:
        detail = errors[-1][len("error: ") :]
    else:
        detail = f"the probe process exited with status {proc.returncode} and no result"
    return False, f"SAPIEN's camera renderer has no usable Vulkan device ({detail})."


def to_sapien_pose(pose: np.ndarray) -> Any:
    """A ``sapien.Pose`` (float32, quaternion wxyz) from a (4, 4) float64 rigid transform."""
    sapien = import_sapien()
    x, y, z, w = Rotation.from_matrix(np.asarray(pose[:3, :3], np.float64)).as_quat()
    return sapien.Pose(p=np.asarray(pose[:3, 3], np.float32), q=np.array([w, x, y, z], np.float32))


def camera_entity_pose(camera_from_world: np.ndarray) -> np.ndarray:
    """World pose of SAPIEN's camera entity for a ppfbench camera pose.

    Args:
        camera_from_world: (4, 4) float64, OpenCV camera axes (x right, y down, z forward).

    Returns:
        (4, 4) float64 ``world_from_entity`` in SAPIEN's camera entity axes (x forward, y left,
        z up); with it SAPIEN's ``get_extrinsic_matrix()`` equals ``camera_from_world[:3]``.
    """
    return invert(np.asarray(camera_from_world, np.float64)) @ _CV_FROM_SAPIEN_CAMERA


def _vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(V, 3) float32 area-weighted unit vertex normals; (0, 0, 1) where undefined."""
    tri = vertices[faces]
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals = np.zeros_like(vertices)
    for corner in range(3):
        np.add.at(normals, faces[:, corner], face_n)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(length > 1e-12, normals / np.maximum(length, 1e-12), [0.0, 0.0, 1.0])
    return normals.astype(np.float32)


def _two_sided_shape(sapien: Any, mesh: MeshArrays, material: Any) -> Any:
    """A SAPIEN triangle-mesh render shape of ``mesh`` with every face in both windings.

    The ray caster hits faces from both sides; doubling the faces makes the rasteriser do the same
    whatever its back-face culling (the two copies give the same depth and the same id).
    """
    vertices = np.ascontiguousarray(mesh.vertices, dtype=np.float32)
    faces = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    normals = _vertex_normals(vertices.astype(np.float64), faces)
    triangles = np.ascontiguousarray(np.concatenate([faces, faces[:, ::-1]]), dtype=np.uint32)
    uvs = np.zeros((len(vertices), 2), np.float32)
    return sapien.render.RenderShapeTriangleMesh(vertices, triangles, normals, uvs, material)


def _support_mesh(support: SupportRect) -> MeshArrays:
    """The support rectangle as two triangles in the world plane z = 0."""
    hx, hy = support.size_x / 2, support.size_y / 2
    vertices = np.array([[-hx, -hy, 0.0], [hx, -hy, 0.0], [hx, hy, 0.0], [-hx, hy, 0.0]])
    return MeshArrays(vertices=vertices, faces=np.array([[0, 1, 2], [0, 2, 3]], np.int32))


class SapienRenderer:
    """Depth and part ids from SAPIEN 3's rasterising camera (needs Vulkan; see the module doc).

    Same interface and output semantics as :class:`~datasets.render.raycast.RaycastRenderer`.
    One render-only SAPIEN scene is built per renderer: an entity per part holding its mesh (in
    the part's link frame), an entity for the support rectangle (world plane z = 0, never moved)
    and a camera entity.

    Args:
        part_meshes: K meshes, each in its part's link frame (vertices in metres).
        support: an optional support rectangle in the world plane z = 0; its pixels get part id K.
        intrinsics: the camera (pixels; ``width`` x ``height`` image).
        max_depth: metres; farther surfaces read as no return (depth 0, background).

    Raises:
        RuntimeError: when :func:`vulkan_available` says no (the message is its reason), or when
            SAPIEN fails to build the scene.
    """

    def __init__(
        self,
        part_meshes: list[MeshArrays],
        support: SupportRect | None,
        intrinsics: Intrinsics,
        max_depth: float = 6.0,
    ) -> None:
        ok, reason = vulkan_available()
        if not ok:
            raise RuntimeError(reason)
        self.intrinsics = intrinsics
        self._n_parts = len(part_meshes)
        self._max_depth = float(max_depth)
        sapien = import_sapien()
        self._sapien = sapien
        try:
            self._build(sapien, part_meshes, support, intrinsics)
        except Exception as exc:
            raise RuntimeError(f"SAPIEN could not build the render scene: {exc}") from exc

    def _build(
        self,
        sapien: Any,
        part_meshes: list[MeshArrays],
        support: SupportRect | None,
        intr: Intrinsics,
    ) -> None:
        self._scene = sapien.Scene([sapien.render.RenderSystem()])
        material = sapien.render.RenderMaterial(base_color=[0.8, 0.8, 0.8, 1.0])

        # (our part id, entity, shape) per body; a part with no faces has no body and no pixels.
        bodies: list[tuple[int, Any, Any]] = []
        self._part_entities: list[Any | None] = []
        meshes: list[tuple[int, MeshArrays]] = list(enumerate(part_meshes))
        if support is not None:
            meshes.append((self._n_parts, _support_mesh(support)))
        for part, mesh in meshes:
            if len(mesh.faces) == 0:
                if part < self._n_parts:
                    self._part_entities.append(None)
                continue
            shape = _two_sided_shape(sapien, mesh, material)
            body = sapien.render.RenderBodyComponent()
            body.attach(shape)
            entity = sapien.Entity()
            entity.name = f"part_{part}" if part < self._n_parts else "support"
            entity.add_component(body)
            self._scene.add_entity(entity)
            bodies.append((part, entity, shape))
            if part < self._n_parts:
                self._part_entities.append(entity)

        self._camera = sapien.render.RenderCameraComponent(intr.width, intr.height)
        far = max(2.0 * self._max_depth, self._max_depth + 1.0)
        self._camera.set_perspective_parameters(
            _NEAR, far, float(intr.fx), float(intr.fy), float(intr.cx), float(intr.cy), 0.0
        )
        self._camera_mount = sapien.Entity()
        self._camera_mount.name = "camera"
        self._camera_mount.add_component(self._camera)
        self._scene.add_entity(self._camera_mount)

        # Map segmentation ids to part ids: by the shapes' render ids (channel 0) where these are
        # distinct and non-zero, else by entity ids (channel 1).
        shape_ids = [int(shape.per_scene_id) for _, _, shape in bodies]
        entity_ids = [int(entity.per_scene_id) for _, entity, _ in bodies]
        if len(set(shape_ids)) == len(bodies) and all(i > 0 for i in shape_ids):
            self._seg_channel, ids = 0, shape_ids
        elif len(set(entity_ids)) == len(bodies):
            self._seg_channel, ids = 1, entity_ids
        else:
            raise RuntimeError("render bodies have no distinct segmentation ids")
        self._lut = np.full(max(ids, default=0) + 1, BACKGROUND, dtype=np.int16)
        for (part, _, _), i in zip(bodies, ids, strict=True):
            self._lut[i] = part

    def render(self, camera_from_world: np.ndarray, world_from_links: np.ndarray) -> RenderOutput:
        """Render one frame.

        Args:
            camera_from_world: (4, 4) float64, OpenCV camera axes (x right, y down, z forward).
            world_from_links: (K, 4, 4) float64, the pose of each part's link frame (the frame
                its mesh is expressed in).

        Returns:
            depth (H, W) float32 metres (z-depth, 0 for no return or beyond ``max_depth``) and
            part_id (H, W) int16 (k for part k, K for the support, -1 for background).
        """
        world_from_links = np.asarray(world_from_links, np.float64).reshape(-1, 4, 4)
        if len(world_from_links) != self._n_parts:
            raise ValueError(f"expected {self._n_parts} link poses, got {len(world_from_links)}")
        for entity, pose in zip(self._part_entities, world_from_links, strict=True):
            if entity is not None:
                entity.set_pose(to_sapien_pose(pose))
        self._camera_mount.set_pose(to_sapien_pose(camera_entity_pose(camera_from_world)))
        self._scene.update_render()
        self._camera.take_picture()
        position = np.asarray(self._camera.get_picture("Position"), dtype=np.float32)
        seg = np.asarray(self._camera.get_picture("Segmentation"))[..., self._seg_channel]

        depth = -position[..., 2]  # OpenGL camera looks along -z
        ids = seg.astype(np.int64)
        known = (ids >= 0) & (ids < len(self._lut))
        part_id = np.where(known, self._lut[np.clip(ids, 0, len(self._lut) - 1)], BACKGROUND)
        part_id = part_id.astype(np.int16)
        hit = (position[..., 3] < 1.0) & (depth > 0.0) & (depth <= self._max_depth)
        hit &= part_id != BACKGROUND
        depth = np.where(hit, depth, 0.0).astype(np.float32)
        part_id[~hit] = BACKGROUND
        return RenderOutput(depth=np.ascontiguousarray(depth), part_id=part_id)
