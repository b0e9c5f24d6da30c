"""Training frames drawn afresh from a store's train-split instances (``ppfbench train``).

A generated store records its generator's configuration and its instance split, which is all
it takes to draw as many new frames of the training instances as a training run wants: new
articulation states, viewpoints, sensor noise and point samples, rendered by the same code that
made the store (:func:`datasets.video.draw_video`). Only train-split instances are ever drawn.

Each draw is a short video (``frames`` frames) of one instance, so its frames spread over the
joints' ranges and the camera's orbit; a draw is a pure function of ``(seed, index)``.
"""

from __future__ import annotations

import tempfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from datasets.config import GeneratorConfig
from datasets.kinematics import SapienKinematics
from datasets.objects import family, resolve_urdf
from datasets.partnet_loader import ArticulatedObject, load_partnet, load_urdf
from datasets.partnet_writer import write_partnet_dir
from datasets.video import ObjectNotVisible, VideoJob, draw_video
from infra.config_io import from_dict, to_json


class FrameSourceError(ValueError):
    """A store whose instances cannot be drawn again (the message is one sentence)."""


@dataclass(frozen=True, eq=False)
class DrawnFrames:
    """The frames of one draw.

    Attributes:
        instance_id: the instance drawn.
        parts: its K part names.
        points: (T, N, 3) float32, metres, camera frame.
        labels: (T, N) uint8 part of every point (K: none).
        poses: (T, K, 4, 4) float64 camera_from_part.
        extents: (T, K, 3) float64 metres.
    """

    instance_id: str
    parts: tuple[str, ...]
    points: np.ndarray
    labels: np.ndarray
    poses: np.ndarray
    extents: np.ndarray


def can_draw(store_attrs: dict) -> bool:
    """Whether a store was made by our generator (so its instances can be drawn again)."""
    return "config" in store_attrs and "splits" in store_attrs


class FrameSource:
    """Draws frames of one category's train-split instances of a generated store.

    Args:
        store_attrs: the store's root attributes (its generator configuration and splits).
        category: the category.
        instances: which train-split instances to draw (default: all of them).
    """

    def __init__(
        self, store_attrs: dict, category: str, instances: list[str] | None = None
    ) -> None:
        if not can_draw(store_attrs):
            raise FrameSourceError(
                "the store was not made by ppfbench's generator, so no new frames can be drawn "
                "(train with --source store)"
            )
        self.cfg: GeneratorConfig = from_dict(GeneratorConfig, store_attrs["config"])
        splits = store_attrs["splits"].get(category)
        if not splits or not splits.get("train"):
            raise FrameSourceError(f"the store's split has no train instances of {category!r}")
        self.category = category
        self.train_instances: list[str] = sorted(splits["train"])
        self.instances = list(instances) if instances is not None else self.train_instances
        outside = sorted(set(self.instances) - set(self.train_instances))
        if outside:
            raise FrameSourceError(f"instances {', '.join(outside)} are not in the train split")
        self._config_json = to_json(self.cfg)
        self._objects: dict[str, tuple[ArticulatedObject, SapienKinematics, str]] = {}
        self._tmp: tempfile.TemporaryDirectory | None = None

    def _object(self, instance: str) -> tuple[ArticulatedObject, SapienKinematics, str]:
        """The instance's object, kinematics and directory (made and loaded once)."""
        if instance in self._objects:
            return self._objects[instance]
        cfg = self.cfg
        if cfg.urdf is not None:
            path = resolve_urdf(cfg.urdf)
            obj = load_urdf(path, self.category, instance, None, cfg.merge_joints, cfg.package_path)
            directory = path
        elif cfg.partnet_root is not None:
            directory = str(Path(cfg.partnet_root) / instance)
            if not Path(directory).is_dir():
                raise FrameSourceError(
                    f"the store's PartNet-Mobility model {directory} is not on this machine"
                )
            obj = load_partnet(directory, self.category)
        else:
            if self._tmp is None:
                self._tmp = tempfile.TemporaryDirectory(prefix="ppfbench-objects-")
            spec = family(cfg.dataset).make_object(self.category, int(instance))
            directory = str(write_partnet_dir(spec, Path(self._tmp.name) / instance))
            obj = load_partnet(directory, self.category)
        self._objects[instance] = (obj, SapienKinematics(obj), directory)
        return self._objects[instance]

    def draw(self, seed: int, index: int, frames: int) -> DrawnFrames:
        """Draw number ``index`` of the stream ``seed``: a random instance of ``instances``,
        a new video of ``frames`` frames of it (render threads: 1)."""
        key = [seed, zlib.crc32(self.category.encode()), index]
        rng = np.random.default_rng(np.random.SeedSequence(key))
        instance = self.instances[int(rng.integers(len(self.instances)))]
        obj, kin, directory = self._object(instance)
        job = VideoJob(
            store="",
            video_id=f"draw-{index}",
            category=self.category,
            instance_id=instance,
            split="train",
            object_dir=directory,
            video_index=index,
            n_frames=frames,
            config_json=self._config_json,
            render_threads=1,
        )
        for _ in range(5):  # a view where clutter hides the object is drawn again
            try:
                attrs, obs, gt = draw_video(job, self.cfg, obj, kin, rng)
                break
            except ObjectNotVisible:
                continue
        else:
            raise FrameSourceError(f"{self.category} {instance}: the object stays hidden")
        return DrawnFrames(
            instance,
            tuple(attrs["parts"]),
            obs["points"],
            gt["part_labels"],
            gt["poses"],
            np.ascontiguousarray(gt["extents"]),
        )
