"""Configuration of a video generator, with the named profiles."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from datasets.sensor_noise import SensorNoiseConfig
from datasets.trajectory import RobotMotionConfig, TrajectoryConfig
from geometry.camera import Intrinsics

PM_CATEGORIES = ("laptop", "eyeglasses", "dishwasher", "scissors", "drawer")
REART_CATEGORIES = ("box", "stapler", "cutter", "scissors", "drawer")
DATASETS = ("pm_videos", "reart_videos", "robotarm_videos")
PANDA_URDF = "mani_skill:assets/robots/panda/panda_v2.urdf"
"""The Franka Panda that ships inside mani-skill (``package:path`` inside an installed package)."""
PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


@dataclass(frozen=True)
class SceneConfig:
    """What surrounds the object and how it is seen.

    Attributes:
        camera: ``orbit`` (PM-Videos: an orbit of tens of degrees), ``handheld`` (the orbit at
            ``camera_distance_m`` with a hand's tremor: ReArt-Videos) or ``tripod`` (a fixed
            camera with small jitter: RobotArm-Videos).
        camera_distance_m: distance range, metres, for ``handheld`` and ``tripod``.
        tremor_m, tremor_deg: the hand's tremor (handheld) or the tripod's wobble (metres).
        distractors: clutter objects placed on the support near the object.
        crop_margin_px: the cropped cloud is the instance mask grown by this many pixels (0:
            the mask itself), so it holds some support and clutter points as a real crop does.
        noise: the depth sensor model (None: exact depth).
        motion: ``articulation`` (joints open, close, reverse) or ``robot`` (reaching motions
            and sweeps within joint and velocity limits).
        robot: the robot motion mix.
    """

    camera: str = "orbit"
    camera_distance_m: tuple[float, float] = (0.3, 0.7)
    tremor_m: float = 0.004
    tremor_deg: float = 0.6
    distractors: int = 0
    crop_margin_px: int = 0
    noise: SensorNoiseConfig | None = None
    motion: str = "articulation"
    robot: RobotMotionConfig = field(default_factory=RobotMotionConfig)


@dataclass(frozen=True)
class SplitPlan:
    """How many videos to make for one split of each category.

    Attributes:
        instances: instances of the split that get videos (the first ones in sorted id order).
        videos_per_instance: videos per instance.
        frames: frames per video.
    """

    instances: int
    videos_per_instance: int
    frames: int


@dataclass(frozen=True)
class GeneratorConfig:
    """Everything that determines a store's content (with the seed).

    Attributes:
        dataset: the dataset's name, e.g. ``"pm_videos"``.
        profile: the profile this configuration came from.
        seed: the store seed; every random draw comes from (seed, category, instance, video).
        categories: categories to generate.
        train, test: how many videos per split.
        n_points: points per frame in the cropped cloud.
        fps: frame rate of the timestamps.
        renderer: ``"raycast"`` (default) or ``"sapien"`` (needs a Vulkan device).
        intrinsics: the camera.
        trajectory: how videos move.
        support_min_size: metres; the support is a square of side max(this, 6 x object radius).
        partnet_root: a directory of real PartNet-Mobility models to use instead of procedural
            objects (then ``categories`` has one entry and ``partnet_ids`` lists the models).
        partnet_ids: model directory names under ``partnet_root``.
        train_ids, test_ids: with ``partnet_root``, the split given explicitly (a published
            split list) instead of drawn by :func:`datasets.splits.split_instances`; the models
            are then their union (``partnet_ids`` may be left empty).
        scene: surroundings, camera, sensor noise, motion.
        urdf: a robot's URDF (RobotArm-Videos): a path, or ``package:path`` inside an
            installed package; the robot is the dataset's only instance.
        merge_joints: the robot's joints merged into their parent part (gripper fingers).
        package_path: folders holding ROS packages, for the URDF's ``package://`` mesh
            references (the URDF's own package is found without it).
    """

    dataset: str = "pm_videos"
    profile: str = "quick"
    seed: int = 0
    categories: tuple[str, ...] = PM_CATEGORIES
    train: SplitPlan = field(default_factory=lambda: SplitPlan(3, 1, 30))
    test: SplitPlan = field(default_factory=lambda: SplitPlan(2, 1, 30))
    n_points: int = 3072
    fps: float = 15.0
    renderer: str = "raycast"
    intrinsics: Intrinsics = field(default_factory=Intrinsics)
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)
    support_min_size: float = 1.2
    partnet_root: str | None = None
    partnet_ids: tuple[str, ...] = ()
    train_ids: tuple[str, ...] = ()
    test_ids: tuple[str, ...] = ()
    scene: SceneConfig = field(default_factory=SceneConfig)
    urdf: str | None = None
    merge_joints: tuple[str, ...] = ()
    package_path: tuple[str, ...] = ()


PROFILES = {
    # All five categories, a few instances, short videos: a smoke run of the whole pipeline.
    "quick": GeneratorConfig(profile="quick"),
    # CAPTRA scale: 20 train instances and every test instance (10), 2 videos each, 100 frames.
    "paper": GeneratorConfig(
        profile="paper", train=SplitPlan(20, 2, 100), test=SplitPlan(10, 2, 100)
    ),
}

_REART = dict(
    dataset="reart_videos",
    categories=REART_CATEGORIES,
    scene=SceneConfig(
        camera="handheld",
        camera_distance_m=(0.3, 0.7),
        distractors=3,
        crop_margin_px=6,
        noise=SensorNoiseConfig(),
    ),
    support_min_size=0.9,
)
_ROBOT = dict(
    dataset="robotarm_videos",
    categories=("panda",),
    urdf=PANDA_URDF,
    merge_joints=PANDA_FINGERS,
    scene=SceneConfig(
        camera="tripod",
        camera_distance_m=(1.2, 2.0),
        tremor_m=0.002,
        crop_margin_px=4,
        noise=SensorNoiseConfig(),
        motion="robot",
    ),
    support_min_size=4.0,
)
DATASET_PROFILES = {
    "pm_videos": PROFILES,
    "reart_videos": {
        "quick": GeneratorConfig(profile="quick", **_REART),
        # 30 instances per category: 24 train, 6 test, 2 videos each, 100 frames
        "paper": GeneratorConfig(
            profile="paper", train=SplitPlan(24, 2, 100), test=SplitPlan(6, 2, 100), **_REART
        ),
    },
    "robotarm_videos": {
        # one robot: its train and test videos differ in motion and viewpoint, not in instance
        "quick": GeneratorConfig(
            profile="quick", train=SplitPlan(1, 2, 30), test=SplitPlan(1, 2, 30), **_ROBOT
        ),
        "paper": GeneratorConfig(
            profile="paper", train=SplitPlan(1, 20, 100), test=SplitPlan(1, 10, 100), **_ROBOT
        ),
    },
}


def profile_config(profile: str, dataset: str = "pm_videos", **overrides) -> GeneratorConfig:
    """The configuration of a named profile of a dataset, with some fields replaced.

    Raises:
        ValueError: for an unknown dataset or profile.
    """
    if dataset not in DATASET_PROFILES:
        raise ValueError(f"unknown dataset {dataset!r}; known: {', '.join(DATASET_PROFILES)}")
    profiles = DATASET_PROFILES[dataset]
    if profile not in profiles:
        raise ValueError(f"unknown profile {profile!r}; known: {', '.join(profiles)}")
    return dataclasses.replace(profiles[profile], **overrides)
