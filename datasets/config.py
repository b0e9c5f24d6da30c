"""Configuration of a video generator, with the named profiles."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from datasets.camera import Intrinsics
from datasets.trajectory import TrajectoryConfig

PM_CATEGORIES = ("laptop", "eyeglasses", "dishwasher", "scissors", "drawer")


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


PROFILES = {
    # All five categories, a few instances, short videos: a smoke run of the whole pipeline.
    "quick": GeneratorConfig(profile="quick"),
    # CAPTRA scale: 20 train instances and every test instance (10), 2 videos each, 100 frames.
    "paper": GeneratorConfig(
        profile="paper", train=SplitPlan(20, 2, 100), test=SplitPlan(10, 2, 100)
    ),
}


def profile_config(profile: str, **overrides) -> GeneratorConfig:
    """The configuration of a named profile with some fields replaced.

    Raises:
        ValueError: for an unknown profile.
    """
    if profile not in PROFILES:
        raise ValueError(f"unknown profile {profile!r}; known: {', '.join(PROFILES)}")
    return dataclasses.replace(PROFILES[profile], **overrides)
