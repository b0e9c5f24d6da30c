"""Make one video: trajectories, kinematics, rendering and sampling, written as one store group."""

from __future__ import annotations

import functools
import json
import tempfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from datasets.config import GeneratorConfig
from datasets.distractors import make_distractors
from datasets.kinematics import SapienKinematics
from datasets.part_frames import compute_part_frames
from datasets.partnet_loader import ArticulatedObject, load_partnet, load_urdf
from datasets.render.raycast import RaycastRenderer, SupportRect
from datasets.sampling import CANONICAL_POINTS, sample_object_points, surface_points
from datasets.sensor_noise import apply_sensor_noise
from datasets.store import DEPTH_UNIT_M, write_video
from datasets.trajectory import (
    camera_trajectory,
    handheld_jitter,
    joint_trajectory,
    object_placement,
    robot_trajectory,
    tripod_camera_trajectory,
)
from datasets.video_meta import JointMeta, VideoMeta
from geometry.rigid import apply, invert
from infra.config_io import from_dict
from infra.stage_clock import StageClock
from infra.storage import Location


@dataclass(frozen=True)
class VideoJob:
    """One video to make; small and picklable, so any executor can run it.

    Attributes:
        store: the store's path.
        video_id: the group name.
        category, instance_id, split: what the video shows.
        object_dir: the object's PartNet-Mobility directory.
        video_index: index of the video among the instance's videos (seeds it).
        n_frames: frames.
        config_json: the generator's configuration, canonical JSON.
        render_threads: ray casting threads (0 = all cores); does not change the result.
    """

    store: str
    video_id: str
    category: str
    instance_id: str
    split: str
    object_dir: str
    video_index: int
    n_frames: int
    config_json: str
    render_threads: int = 0


MAX_ATTEMPTS = 5
"""Draws of a video's trajectories before a video whose object vanishes in some frame (fully
occluded by clutter, or every pixel lost to the sensor model) is an error."""


class ObjectNotVisible(ValueError):
    """A drawn video in which the object is not visible in some frame."""


def video_rng(
    seed: int, category: str, instance_id: str, video_index: int, attempt: int = 0
) -> np.random.Generator:
    """The generator of one video, seeded by (store seed, category, instance, video) and, from
    the second attempt on, by the attempt (see :data:`MAX_ATTEMPTS`)."""
    key = [seed, zlib.crc32(category.encode()), zlib.crc32(instance_id.encode()), video_index]
    if attempt:
        key.append(attempt)
    return np.random.default_rng(np.random.SeedSequence(key))


def _world_vertices_extremes(
    hulls: list[np.ndarray], world_from_links: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Min and max (3,) of every part vertex over all frames, world frame.

    Only the vertices of each part's convex hull (``hulls``, (H_k, 3) link frame,
    :attr:`datasets.render.base.MeshArrays.hull`) are moved: the extremes of a mesh in any
    direction are those of its hull (a robot link's 20k vertices have a few hundred on it).
    """
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for k, v in enumerate(hulls):
        rot, shift = world_from_links[:, k, :3, :3], world_from_links[:, k, :3, 3]
        for i in range(3):  # one world axis at a time: (T, H) products, not an (T, H, 3) einsum
            world = rot[:, i, 0, None] * v[:, 0]
            world += rot[:, i, 1, None] * v[:, 1]
            world += rot[:, i, 2, None] * v[:, 2]
            world += shift[:, i, None]
            lo[i], hi[i] = min(lo[i], world.min()), max(hi[i], world.max())
    return lo, hi


def canonical_points(obj: ArticulatedObject, link_from_part: np.ndarray) -> np.ndarray:
    """(K, M, 3) float32 surface points of every part's mesh in the part's own frame, metres
    (``gt/canonical_points``). Drawn from a generator of the instance alone (not the video's),
    so every video of an instance holds the same points and no other draw changes."""
    rng = np.random.default_rng(zlib.crc32(f"{obj.category}/{obj.instance_id}".encode()))
    out = np.empty((len(obj.parts), CANONICAL_POINTS, 3), np.float32)
    for k, part in enumerate(obj.parts):
        points = surface_points(part.mesh.vertices, part.mesh.faces, CANONICAL_POINTS, rng)
        out[k] = apply(invert(link_from_part[k]), points)
    return out


def kinematic_description(
    obj: ArticulatedObject, axis_direction: np.ndarray, axis_point: np.ndarray
) -> tuple[JointMeta, ...]:
    """The joints as stored in a video's metadata.

    Args:
        obj: the object (joint names, types, parts, limits).
        axis_direction: (J, 3) unit vectors in the parent part's frame.
        axis_point: (J, 3) metres, points on the axes in the parent part's frame.
    """
    return tuple(
        JointMeta(
            j.name,
            j.type,
            j.parent,
            j.child,
            tuple(float(x) for x in axis_direction[i]),
            tuple(float(x) for x in axis_point[i]),
            j.lower,
            j.upper,
        )
        for i, j in enumerate(obj.joints)
    )


def _load_object(object_dir: str, category: str) -> tuple[ArticulatedObject, SapienKinematics]:
    """Load the object and its kinematics, first fetching its directory from an fsspec URL."""
    loc = Location.of(object_dir)
    if loc.is_local:
        obj = load_partnet(loc.path, category)
        return obj, SapienKinematics(obj)
    with tempfile.TemporaryDirectory() as tmp:
        local = Path(tmp) / loc.name
        loc.fs.get(loc.path, str(local), recursive=True)
        obj = load_partnet(local, category)
        return obj, SapienKinematics(obj)  # both read the files while the copy exists


@functools.lru_cache(maxsize=2)
def _load_robot(
    urdf: str,
    version: int,
    category: str,
    instance_id: str,
    merge_joints: tuple[str, ...],
    package_path: tuple[str, ...],
) -> tuple[ArticulatedObject, SapienKinematics]:
    """A robot and its kinematics, loaded once per worker process and URDF ``version`` (its
    modification time): every video of a robot is of the same one, and reading the Panda's
    meshes and building its kinematics took 0.2-0.4 s, a few per cent of a 100-frame video.
    Nothing of either is changed by a video (the kinematics only answer link poses for joint
    states)."""
    obj = load_urdf(urdf, category, instance_id, None, merge_joints, package_path)
    return obj, SapienKinematics(obj)


def object_of(job: VideoJob, cfg: GeneratorConfig) -> tuple[ArticulatedObject, SapienKinematics]:
    """The object a job's video shows, and its kinematics (a robot from its URDF, else the
    PartNet-Mobility directory of the instance)."""
    if cfg.urdf is not None:
        return _load_robot(
            job.object_dir,
            Path(job.object_dir).stat().st_mtime_ns,
            job.category,
            job.instance_id,
            tuple(cfg.merge_joints),
            tuple(cfg.package_path),
        )
    return _load_object(job.object_dir, job.category)


def recorded_object(job: VideoJob, cfg: GeneratorConfig) -> str:
    """Where the video's object came from, as the store records it, with no path of the
    machine that made it: relative to the store (the objects it generated), the configuration's
    ``urdf`` as it was given (``mani_skill:assets/robots/panda/panda_v2.urdf``), or the model's
    directory name under the configuration's ``partnet_root``."""
    if cfg.urdf is not None:
        return cfg.urdf
    inside = job.store.rstrip("/") + "/"
    if job.object_dir.startswith(inside):
        return job.object_dir.removeprefix(inside)
    return Path(job.object_dir).name


def run_video_job(job: VideoJob) -> str:
    """Make and write one video; returns its id. Deterministic in the job."""
    cfg = from_dict(GeneratorConfig, json.loads(job.config_json))
    obj, kin = object_of(job, cfg)
    for attempt in range(MAX_ATTEMPTS):
        rng = video_rng(cfg.seed, job.category, job.instance_id, job.video_index, attempt)
        try:
            attrs, obs, gt = draw_video(job, cfg, obj, kin, rng)
            break
        except ObjectNotVisible as exc:
            if attempt == MAX_ATTEMPTS - 1:
                raise RuntimeError(
                    f"{exc} in each of {MAX_ATTEMPTS} drawn trajectories; the scene "
                    "configuration hides the object too often"
                ) from None
    attrs["attempt"] = attempt
    write_video(job.store, job.video_id, attrs, obs, gt)
    return job.video_id


FRAME_STAGES = ("render", "sensor_noise", "sampling")
"""The stages of one generated frame, timed by ``draw_video``'s ``clock`` (``make bench``): ray
casting of the meshes and the support, the sensor noise model, and the object crop's point
sample."""


def draw_video(
    job: VideoJob, cfg: GeneratorConfig, obj, kin, rng, clock: StageClock | None = None
) -> tuple[dict, dict, dict]:
    """One drawn video: attributes, observation and ground-truth arrays (nothing is written;
    ``job.store`` is only recorded). ``clock`` (a :class:`StageClock` of
    :data:`FRAME_STAGES`), when given, gets each frame's stage times.

    Raises:
        ObjectNotVisible: the object has no visible pixel in some frame.
    """
    scene = cfg.scene
    T, K, intr = job.n_frames, len(obj.parts), cfg.intrinsics

    if scene.motion == "robot":
        velocity = np.array([j.velocity if j.velocity else np.nan for j in obj.joints])
        qpos = robot_trajectory(obj.limits, velocity, T, cfg.fps, scene.robot, rng)
    else:
        qpos = joint_trajectory(obj.limits, T, cfg.trajectory, rng)
    object_from_links = kin.trajectory_link_poses(qpos)
    frames = compute_part_frames(obj, kin.link_poses(obj.rest_qpos))
    canonical = canonical_points(obj, frames.link_from_part)
    world_from_object = object_placement(cfg.trajectory, rng)
    hulls = [p.mesh.hull for p in obj.parts]
    lo, _ = _world_vertices_extremes(hulls, world_from_object @ object_from_links)
    world_from_object[2, 3] -= lo[2]  # stand on the support over the whole video
    world_from_links = world_from_object @ object_from_links
    lo, hi = _world_vertices_extremes(hulls, world_from_links)
    centre, radius = (lo + hi) / 2, float(np.linalg.norm(hi - lo) / 2)
    half_fov = min(np.arctan(intr.width / 2 / intr.fx), np.arctan(intr.height / 2 / intr.fy))
    if scene.camera == "tripod":
        front = np.degrees(np.arctan2(world_from_object[1, 0], world_from_object[0, 0]))
        world_from_camera = tripod_camera_trajectory(
            centre,
            scene.camera_distance_m,
            cfg.trajectory.elevation_deg,
            (front - 70.0, front + 70.0),
            scene.tremor_m,
            T,
            rng,
        )
    else:
        distance = scene.camera_distance_m if scene.camera == "handheld" else None
        world_from_camera = camera_trajectory(
            world_from_object,
            centre,
            radius,
            half_fov,
            T,
            cfg.trajectory,
            rng,
            distance_m=distance,
        )
        if scene.camera == "handheld":
            world_from_camera = handheld_jitter(
                world_from_camera, scene.tremor_m, scene.tremor_deg, rng
            )
    side = max(cfg.support_min_size, 6 * radius)
    clutter = make_distractors(
        rng, scene.distractors, centre[:2], keep_out=radius, spread=0.5 * radius + 0.05
    )
    renderer = _make_renderer(cfg, obj, SupportRect(side, side), job.render_threads, clutter)

    points = np.empty((T, cfg.n_points, 3), np.float32)
    labels = np.empty((T, cfg.n_points), np.uint8)
    depth = np.empty((T, intr.height, intr.width), np.uint16)
    part_image = np.empty((T, intr.height, intr.width), np.int8)
    poses = np.empty((T, K, 4, 4))
    clock = clock or StageClock(FRAME_STAGES)
    for t in range(T):
        clock.new_frame()
        camera_from_world = invert(world_from_camera[t])
        with clock("render"):
            out = renderer.render(camera_from_world, world_from_links[t])
        sensed = out.depth
        if scene.noise is not None:
            with clock("sensor_noise"):
                sensed = apply_sensor_noise(out.depth, out.part_id, intr, rng, scene.noise)
        try:
            with clock("sampling"):
                points[t], labels[t] = sample_object_points(
                    sensed, out.part_id, K, cfg.n_points, intr, rng, scene.crop_margin_px
                )
        except ValueError as exc:
            raise ObjectNotVisible(f"video {job.video_id} frame {t}: {exc}") from None
        depth[t] = np.round(sensed / DEPTH_UNIT_M).astype(np.uint16)
        part_image[t] = out.part_id
        poses[t] = camera_from_world @ world_from_links[t] @ frames.link_from_part

    meta = VideoMeta(
        video_id=job.video_id,
        category=job.category,
        instance_id=job.instance_id,
        split=job.split,
        video_index=job.video_index,
        n_frames=T,
        n_points=cfg.n_points,
        fps=cfg.fps,
        parts=tuple(obj.part_names),
        joints=kinematic_description(obj, frames.axis_direction, frames.axis_point),
        intrinsics=intr,
        depth_unit_m=DEPTH_UNIT_M,
        renderer=cfg.renderer,
        extra={
            "support": {"type": "rectangle", "size_m": [side, side], "plane": "world z = 0"},
            "distractors": scene.distractors,
            "sensor_noise": scene.noise is not None,
            "crop_margin_px": scene.crop_margin_px,
            "object_dir": recorded_object(job, cfg),
        },
    )
    obs = {
        "points": points,
        "depth": depth,
        "mask": (part_image >= 0) & (part_image < K),
        "timestamps": np.arange(T) / cfg.fps,
    }
    gt = {
        "part_labels": labels,
        "part_id_image": part_image,
        "poses": poses,
        "extents": np.broadcast_to(frames.extents, (T, K, 3)),
        "joint_states": qpos,
        "camera_poses": world_from_camera,
        "object_pose": world_from_object,
        "canonical_points": canonical,
    }
    return meta.to_attrs(), obs, gt


def _make_renderer(
    cfg: GeneratorConfig, obj: ArticulatedObject, support: SupportRect, threads: int, clutter
):
    meshes = [p.mesh for p in obj.parts]
    if cfg.renderer == "raycast":
        return RaycastRenderer(
            meshes, support, cfg.intrinsics, threads=threads, static_meshes=clutter
        )
    if clutter:
        raise ValueError("distractors are rendered by the raycast renderer only")
    if cfg.renderer == "sapien":
        from datasets.render.sapien_camera import SapienRenderer

        return SapienRenderer(meshes, support, cfg.intrinsics)
    raise ValueError(f"unknown renderer {cfg.renderer!r}; known: raycast, sapien")
