"""The typed metadata of one video: what a store's video group attributes hold.

Generators and importers build a :class:`VideoMeta` and write :meth:`VideoMeta.to_attrs`; readers
get one from :meth:`datasets.store.Store.video` and read its fields, never raw attribute keys.
Fields a generator adds beyond the common ones (support, distractors, sensor noise, the object's
folder, an importer's source) stay in ``extra``, in the order they were written. The store's
schema version (``ppfbench_schema``, root attribute) versions this layout.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from datasets.checksums import ALGORITHM_ATTRIBUTE, ATTRIBUTE, LEGACY
from geometry.camera import Intrinsics

COMMON_KEYS = (
    "video_id",
    "category",
    "instance_id",
    "split",
    "video_index",
    "n_frames",
    "n_points",
    "fps",
    "parts",
    "joints",
    "intrinsics",
    "depth_unit_m",
    "renderer",
)
"""The attribute keys every video has, in the order they are written."""


@dataclass(frozen=True)
class JointMeta:
    """One joint of the video's kinematic tree, as stored (ground truth: never for a tracker).

    Attributes:
        name: the joint's name.
        type: ``"revolute"`` or ``"prismatic"``.
        parent, child: part indices into :attr:`VideoMeta.parts`; a slider+ part is the child
            of two consecutive joints, the slide then the turn (docs/PROTOCOL.md "The kinematic
            tree").
        axis_direction: (3,) unit vector in the parent part's frame.
        axis_point: (3,) metres, a point on the axis in the parent part's frame.
        lower, upper: joint limits, radians or metres.
    """

    name: str
    type: Literal["revolute", "prismatic"]
    parent: int
    child: int
    axis_direction: tuple[float, float, float]
    axis_point: tuple[float, float, float]
    lower: float
    upper: float

    @classmethod
    def from_attrs(cls, attrs: Mapping[str, Any]) -> JointMeta:
        return cls(
            name=str(attrs["name"]),
            type=attrs["type"],
            parent=int(attrs["parent"]),
            child=int(attrs["child"]),
            axis_direction=tuple(float(x) for x in attrs["axis_direction"]),
            axis_point=tuple(float(x) for x in attrs["axis_point"]),
            lower=float(attrs["lower"]),
            upper=float(attrs["upper"]),
        )

    def to_attrs(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "type": self.type,
            "parent": self.parent,
            "child": self.child,
            "axis_direction": [float(x) for x in self.axis_direction],
            "axis_point": [float(x) for x in self.axis_point],
            "lower": self.lower,
            "upper": self.upper,
        }


@dataclass(frozen=True)
class VideoMeta:
    """One video's metadata.

    Attributes:
        video_id: the video's group name in the store.
        category: e.g. ``"laptop"``.
        instance_id: the object instance (or the imported sequence).
        split: ``"train"`` or ``"test"``.
        video_index: the video's index among its instance's videos.
        n_frames: T.
        n_points: N, points per frame.
        fps: frames per second.
        parts: the K part names, in table order.
        joints: the J joints.
        intrinsics: the camera.
        depth_unit_m: metres per unit of the stored uint16 depth.
        renderer: what made the depth (e.g. ``"raycast"``).
        extra: every other attribute the writer stored, JSON values.
    """

    video_id: str
    category: str
    instance_id: str
    split: str
    video_index: int
    n_frames: int
    n_points: int
    fps: float
    parts: tuple[str, ...]
    joints: tuple[JointMeta, ...]
    intrinsics: Intrinsics
    depth_unit_m: float
    renderer: str
    extra: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def from_attrs(cls, attrs: Mapping[str, Any]) -> VideoMeta:
        """From a video group's attributes (older stores may lack ``video_index``)."""
        return cls(
            video_id=str(attrs["video_id"]),
            category=str(attrs["category"]),
            instance_id=str(attrs["instance_id"]),
            split=str(attrs["split"]),
            video_index=int(attrs.get("video_index", 0)),
            n_frames=int(attrs["n_frames"]),
            n_points=int(attrs["n_points"]),
            fps=attrs["fps"],
            parts=tuple(attrs["parts"]),
            joints=tuple(JointMeta.from_attrs(j) for j in attrs["joints"]),
            intrinsics=Intrinsics(**attrs["intrinsics"]),
            depth_unit_m=attrs["depth_unit_m"],
            renderer=str(attrs.get("renderer", "")),
            extra={k: v for k, v in attrs.items() if k not in COMMON_KEYS},
        )

    def to_attrs(self) -> dict[str, Any]:
        """The attributes to write: the common keys first, then ``extra``."""
        return {
            "video_id": self.video_id,
            "category": self.category,
            "instance_id": self.instance_id,
            "split": self.split,
            "video_index": self.video_index,
            "n_frames": self.n_frames,
            "n_points": self.n_points,
            "fps": self.fps,
            "parts": list(self.parts),
            "joints": [j.to_attrs() for j in self.joints],
            "intrinsics": self.intrinsics.to_dict(),
            "depth_unit_m": self.depth_unit_m,
            "renderer": self.renderer,
            **self.extra,
        }

    @property
    def checksums(self) -> Mapping[str, list[str]]:
        """Per array, its per-frame checksums (:mod:`datasets.checksums`); empty in a store
        written before they existed."""
        return self.extra.get(ATTRIBUTE, {})

    @property
    def checksum_algorithm(self) -> str:
        """The digest of :attr:`checksums` (``datasets.checksums.ALGORITHMS``); a video written
        before the attribute existed has BLAKE2b's (``datasets.checksums.LEGACY``)."""
        return self.extra.get(ALGORITHM_ATTRIBUTE, LEGACY)

    @property
    def n_parts(self) -> int:
        """K."""
        return len(self.parts)
