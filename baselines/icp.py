"""``icp`` and ``icp-oracle-seg``: per-part ICP with open3d, warm-started from the last estimate.

Each part's model is the frame-0 observation of that part, moved into the part frame by the
(perturbed) initial pose; it is never updated, so the initial error stays (measured before the
benchmark existed, on 20 synthetic two-box laptop videos: ICP's error was almost all the initial
perturbation, about 2.2 deg / 1.7 cm, and its own drift 0.5 deg / 3 mm over 100 frames). At
every frame the points are assigned to parts by the nearest posed model point (``icp``) or by
the ground-truth labels (``icp-oracle-seg``, privileged), then each part's model is registered
to its points. Extents stay at their initial values.

The variant (point-to-point or point-to-plane) is a configuration; the default is the one that
measured better on PM-Videos (see the README's baseline notes).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import open3d as o3d

from geometry.boxes import assign_by_boxes, assign_by_models
from trackers.protocol import InitInfo, Observation, PartEstimates


@dataclass(frozen=True)
class IcpConfig:
    """Per-part ICP settings.

    Attributes:
        variant: ``point_to_point`` or ``point_to_plane``.
        max_correspondence_m: correspondences farther than this are ignored, metres.
        max_iterations: ICP iterations per part and frame.
        normal_radius_m: radius of the normal estimation for point-to-plane, metres.
        min_points: a part with fewer assigned points keeps its previous pose.
        model_points: at most this many model points per part (random subset, seeded).
    """

    variant: Literal["point_to_point", "point_to_plane"] = "point_to_point"
    max_correspondence_m: float = 0.03
    max_iterations: int = 30
    normal_radius_m: float = 0.015
    min_points: int = 10
    model_points: int = 1500


def _cloud(points: np.ndarray) -> o3d.geometry.PointCloud:
    pc = o3d.geometry.PointCloud()
    pc.points = o3d.utility.Vector3dVector(np.asarray(points, dtype=np.float64))
    return pc


class IcpTracker:
    """Per-part ICP from the last estimate; points assigned to the nearest posed part model, or
    (``oracle_segmentation``, privileged) by their ground-truth labels.

    Args:
        variant: ``point_to_point`` or ``point_to_plane`` (the rest of :class:`IcpConfig` at
            its defaults unless ``config`` is given).
        oracle_segmentation: use the ground-truth part labels (declares ``part_labels``).
        config: every ICP setting; its ``variant`` wins over ``variant``.
    """

    def __init__(
        self,
        variant: Literal["point_to_point", "point_to_plane"] = "point_to_point",
        oracle_segmentation: bool = False,
        config: IcpConfig | None = None,
    ) -> None:
        self.config = config or IcpConfig(variant=variant)
        self.oracle_segmentation = oracle_segmentation
        self.uses: frozenset[str] = frozenset({"part_labels"} if oracle_segmentation else ())
        if self.config.variant == "point_to_point":
            self._estimation = o3d.pipelines.registration.TransformationEstimationPointToPoint()
        else:
            self._estimation = o3d.pipelines.registration.TransformationEstimationPointToPlane()
        self._criteria = o3d.pipelines.registration.ICPConvergenceCriteria(
            max_iteration=self.config.max_iterations
        )

    def _initial_labels(self, init: InitInfo) -> np.ndarray:
        if self.oracle_segmentation:
            return self._labels(init.observation)
        return assign_by_boxes(
            init.observation.points.astype(np.float64), self._poses, self._extents
        )

    def _labels(self, obs: Observation) -> np.ndarray:
        if not self.oracle_segmentation:
            return assign_by_models(obs.points.astype(np.float64), self._models, self._poses)
        labels = getattr(obs, "part_labels", None)
        if labels is None:
            raise TypeError("icp-oracle-seg needs part labels (it declares part_labels)")
        return labels.astype(np.int64)

    def reset(self, init: InitInfo) -> None:
        self._poses = init.part_poses.astype(np.float64).copy()
        self._extents = init.part_extents.astype(np.float64).copy()
        points = init.observation.points.astype(np.float64)
        labels = self._initial_labels(init)
        rng = np.random.default_rng(0)
        self._models = []
        for k in range(len(init.part_names)):
            own = points[labels == k]
            if len(own) > self.config.model_points:
                own = own[rng.choice(len(own), self.config.model_points, replace=False)]
            inv_rot, t = self._poses[k, :3, :3].T, self._poses[k, :3, 3]
            self._models.append((own - t) @ inv_rot.T)
        self._model_clouds = [_cloud(m) for m in self._models]

    def step(self, obs: Observation) -> PartEstimates:
        points = obs.points.astype(np.float64)
        labels = self._labels(obs)
        for k, model in enumerate(self._model_clouds):
            own = points[labels == k]
            if len(own) < self.config.min_points or len(self._models[k]) < self.config.min_points:
                continue
            target = _cloud(own)
            if self.config.variant == "point_to_plane":
                target.estimate_normals(
                    o3d.geometry.KDTreeSearchParamHybrid(
                        radius=self.config.normal_radius_m, max_nn=30
                    )
                )
                target.orient_normals_towards_camera_location(np.zeros(3))
            result = o3d.pipelines.registration.registration_icp(
                model,
                target,
                self.config.max_correspondence_m,
                self._poses[k],
                self._estimation,
                self._criteria,
            )
            if result.fitness > 0:
                self._poses[k] = np.asarray(result.transformation)
        return PartEstimates(self._poses.copy(), self._extents.copy())
