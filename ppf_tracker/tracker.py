"""PPF-Tracker: per-frame weighted pair voting in keyframe windows, kinematic refinement and
keyframe policies (the paper's Algorithm 1). Numpy in, poses out; no harness types. The
settings named below are :class:`ppf_tracker.settings.TrackerConfig`'s fields (each
dataset's own in :data:`ppf_tracker.settings.DATASET_SETTINGS`).

Per frame:
0. Where the crop holds the support the object stands on, its plane's points are dropped
   (``remove_support``, ``support.py``) and the root part's estimate is levelled on it (its up
   axis along the plane's normal, ``level_root``). Each child part's last estimate is moved on by a
   fraction of its last motion (``velocity``): the frame's starting estimate.
1. The cloud is subsampled; normals (towards the camera) and neighbourhoods are built, and the
   SE(3)-invariant encoder runs once for all parts (features and mask logits).
2. Points are assigned to parts: the mask head's logits plus a geometric prior (distance to each
   part's model posed by the previous estimate).
3. Per part, pairs of its points are weighted (``v = 1 - 0.5 |cos|``) and the pair head predicts
   their voting distributions.
4. Quasi-canonicalisation: the pair points are moved by the inverse of the part's keyframe pose
   ``K``; the centre and the orientation are voted in windows around the previous estimate's
   increment ``K^-1 T_{t-1}``; the voted increment ``dT`` gives ``T = K dT`` (composed in the
   group, see ``lie.py``).
5. Each part's model is registered to its points by ICP from the previous estimate (a
   registration that turns the part by more than ``align_gate_deg`` is not used), and all
   parts are refined together from there (``refine.py``): keyframe models, the votes, the
   joints, and a prior on the root part's motion since the previous frame. A prismatic child
   is slid along its joint until its box's front lies on its points (``front_quantile``),
   and one that moved along its joint faster than ``max_slide_m_per_s`` is held back to it
   (and a registration that moves one faster is not used).
6. The keyframe policy (``keyframes.py``) decides, per part, whether this frame becomes its
   keyframe; a new keyframe's observation, moved into the part frame, grows the part's model
   (``model_update``: the points the model does not cover yet are added) or replaces it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import open3d as o3d
import torch
from scipy.spatial import cKDTree

from geometry.boxes import box_distance
from geometry.camera import Intrinsics
from geometry.joints import part_joint_groups
from geometry.rigid import apply, invert, make_pose
from infra.stage_clock import StageClock
from ppf_tracker.checkpoint import Checkpoint
from ppf_tracker.inference import encode_cloud, pair_distributions
from ppf_tracker.inputs import cloud_inputs, pair_inputs
from ppf_tracker.keyframes import (
    grown_spacing,
    is_new_keyframe,
    keyframe_energy,
    needs_energy,
    sample_spacing,
)
from ppf_tracker.kinematics import (
    Joint,
    constraint_residuals,
    descendants,
    joint_constraints,
    limit_slides,
    place_slide_fronts,
)
from ppf_tracker.lie import extrapolate_pose, rotation_angle_deg
from ppf_tracker.refine import (
    PartModel,
    RefineConfig,
    fuse_model,
    refine_poses,
    sigma_weights,
    thin_model,
)
from ppf_tracker.relocalise import (
    DepthView,
    best_placement,
    joint_placements,
)
from ppf_tracker.segmentation import assign_points
from ppf_tracker.settings import TrackerConfig
from ppf_tracker.stage_clock import STAGES
from ppf_tracker.support import Support, find_support, levelled
from ppf_tracker.voting import vote_pose


class PPFTracker:
    """Tracks every part of one articulated object (see the module docstring)."""

    def __init__(self, checkpoint: Checkpoint, config: TrackerConfig | None = None) -> None:
        self.ckpt = checkpoint
        self.cfg = config or TrackerConfig()
        self.clock = StageClock(STAGES)

    # -- network ---------------------------------------------------------------------------
    def _encode(self, points: np.ndarray):
        with self.clock("inputs"):
            cloud = cloud_inputs(points, self.cfg.points, self._rng, self.ckpt.net_config)
        with self.clock("encoder"):
            feat, mask = encode_cloud(self.ckpt.net, cloud)
        return cloud, feat, mask[:, self._net_parts]

    def _segment(self, mask: np.ndarray, distance: np.ndarray) -> np.ndarray:
        cfg = self.cfg
        return assign_points(
            mask, distance, cfg.segment_sigma_m, cfg.segment_max_m, cfg.segment_outliers
        )

    def _model_distance(self, points: np.ndarray) -> np.ndarray:
        """(N, K) metres from each point to each part's posed model; a part whose model has no
        points yet (none of its points were assigned to it so far) is its posed box, so that it
        can still be given points (with no distance it never would be), and a prismatic child
        the nearer of the two (``box_prior_sliding``)."""
        out = np.empty((len(points), self._n_parts))
        for k, model in enumerate(self._models):
            if model.tree is None or k in self._boxed:
                out[:, k] = box_distance(points, self._poses[[k]], self._extents[[k]])[:, 0]
            if model.tree is None:
                continue
            near, _ = model.tree.query(apply(invert(self._poses[k]), points))
            out[:, k] = np.minimum(out[:, k], near) if k in self._boxed else near
        return out

    # -- Tracker API -----------------------------------------------------------------------
    def reset(
        self,
        points: np.ndarray,
        part_names: tuple[str, ...],
        poses: np.ndarray,
        extents: np.ndarray,
        joints: list[Joint],
        timestamp: float | None = None,
        canonical_models: list[np.ndarray] | None = None,
        intrinsics: Intrinsics | None = None,
    ) -> None:
        """Start a video.

        Args:
            points: (N, 3) frame-0 cloud, camera frame, metres.
            part_names: K names; each must be one the checkpoint was trained on.
            poses: (K, 4, 4) initial camera_from_part poses.
            extents: (K, 3) initial extents, metres.
            joints: the kinematic tree, axes in the parent frames.
            timestamp: frame 0's time, seconds (None: no motion prior).
            canonical_models: per part, (M, 3) surface points in the part frame, metres: the
                part models, kept for the whole video (a privileged control: the paper's
                canonical clouds); None: the models are built from the observations.
            intrinsics: the camera of the depth images ``step`` gets (None: no
                re-localisation).
        """
        unknown = [n for n in part_names if n not in self.ckpt.part_names]
        if unknown:
            raise ValueError(
                f"the {self.ckpt.category} checkpoint has no part named {', '.join(unknown)}"
            )
        torch.set_num_threads(self.cfg.threads)
        self.clock = StageClock(STAGES)  # this video's stage times (reset's own work is not timed)
        self._rng = np.random.default_rng(self.cfg.seed)
        self._net_parts = np.array([self.ckpt.part_names.index(n) for n in part_names])
        self._n_parts = len(part_names)
        self._poses = np.asarray(poses, np.float64).copy()
        self._extents = np.asarray(extents, np.float64).copy()
        self._initial_extents = self._extents.copy()
        children = {j.child for j in joints}
        self._roots = np.array([k not in children for k in range(self._n_parts)])
        self._root = int(np.flatnonzero(self._roots)[0])
        support = self._support(points)
        self._level_root(support)
        self._keyframes = self._poses.copy()
        self._before: np.ndarray | None = None  # the estimates of the frame before the last
        self._since = np.zeros(self._n_parts, np.int64)
        self._keyframe_times = np.full(self._n_parts, np.nan if timestamp is None else timestamp)
        self._constraints = joint_constraints(list(joints), self._poses)
        self._intrinsics = intrinsics
        self._search_joints = _searchable_joints(list(joints))
        self._joints = list(joints)
        self._sliding = {j.child for j in self._search_joints if j.type == "prismatic"}
        self._boxed = self._sliding if self.cfg.box_prior_sliding else set()
        self._rest = {  # parent_from_child at frame 0: the joint states are counted from it
            j.child: invert(self._poses[j.parent]) @ self._poses[j.child]
            for j in self._search_joints
        }
        self.relocalise_log: list[tuple[int, int]] = []  # (frame, part) of every re-localisation
        self._vote_offsets: list[list[np.ndarray]] = [[] for _ in range(self._n_parts)]
        self._disagreed = np.zeros(self._n_parts, np.int64)  # frames in a row (takeover_deg)
        self._last_offset: list[np.ndarray | None] = [None] * self._n_parts
        self.takeover_log: list[tuple[int, int]] = []  # (frame, part) of every takeover
        self._time = timestamp
        points = self._without_support(points, support)
        cloud, _, mask = self._encode(points)
        labels = self._segment(mask, box_distance(cloud.points, self._poses, self._extents))
        self._models: list[PartModel] = [None] * self._n_parts  # type: ignore[list-item]
        self._thin_models: list[PartModel] = [None] * self._n_parts  # type: ignore[list-item]
        self._model_clouds: list[o3d.geometry.PointCloud] = [None] * self._n_parts  # type: ignore[list-item]
        self._spacings: list[np.ndarray | None] = [None] * self._n_parts
        self._fixed_models = canonical_models is not None
        for k in range(self._n_parts):
            if canonical_models is None:
                self._set_model(k, cloud.points[labels == k])
            else:
                self._set_model(k, apply(self._poses[k], np.asarray(canonical_models[k], float)))
        self.keyframe_log: list[list[int]] = [[0] for _ in range(self._n_parts)]
        self._frame = 0

    def _set_model(self, k: int, observed: np.ndarray) -> None:
        """Part k's model: its observed points moved into the part frame by the current pose
        (at most ``model_points``), with the open3d cloud ICP aligns (built once per model)."""
        if len(observed) > self.cfg.model_points:
            observed = observed[self._rng.choice(len(observed), self.cfg.model_points, False)]
        self._models[k] = PartModel.from_points(apply(invert(self._poses[k]), observed))
        self._thin_model(k)

    def _thin_model(self, k: int, grown: bool = False) -> None:
        """Part k's thinned model, which the refinement and ICP use, its open3d cloud, and the
        model's point spacing for the keyframe energy (derived once per model change, not per
        frame; ``grown``: the model is the previous one with points appended)."""
        model = self._models[k]
        self._thin_models[k] = thin_model(model, self.cfg.refine.model_points)
        self._model_clouds[k] = o3d.geometry.PointCloud(
            o3d.utility.Vector3dVector(self._thin_models[k].points)
        )
        keys = self.cfg.keyframes_of(k in self._sliding)
        if keys.mode != "dynamic" or keys.distance != "surface" or model.tree is None:
            self._spacings[k] = None
        elif grown and self._spacings[k] is not None:
            self._spacings[k] = grown_spacing(self._spacings[k], model.points, model.tree)
        else:
            self._spacings[k] = sample_spacing(model.points, model.tree)

    def _fuse_model(self, k: int, local: np.ndarray) -> None:
        """Grow part k's model by the (N, 3) part-frame points it does not cover yet."""
        before = self._models[k]
        self._models[k] = fuse_model(
            before, local, self.cfg.fuse_spacing, self.cfg.fused_points, self._rng
        )
        if self._models[k] is not before:
            self._thin_model(k, grown=True)

    def step(
        self,
        points: np.ndarray,
        timestamp: float | None = None,
        keyframe_poses: np.ndarray | None = None,
        depth: np.ndarray | None = None,
        object_mask: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Track one frame: (N, 3) camera-frame points and the frame's time (seconds; None:
        no motion prior) -> (K, 4, 4) poses, (K, 3) extents. ``depth`` (H, W) float32 metres
        and ``object_mask`` (H, W) bool, the frame's depth image and object mask, let a child
        part be re-localised along its joint (None: not searched).

        ``keyframe_poses`` (K, 4, 4), a privileged control (the authors' released evaluation):
        the frame's ground-truth poses, which become every part's pose and keyframe."""
        self._frame += 1
        if keyframe_poses is not None:
            self._poses = np.asarray(keyframe_poses, np.float64).copy()
            self._keyframes = self._poses.copy()
            self._before = None
            self._since[:] = 0
            self._keyframe_times[:] = np.nan if timestamp is None else timestamp
            self._time = timestamp if timestamp is not None else self._time
            for k in range(self._n_parts):
                self.keyframe_log[k].append(self._frame)
            return self._poses.copy(), self._extents.copy()
        dt = self._seconds_since_last_frame(timestamp)
        self._time = None if timestamp is None else float(timestamp)  # the clock on to this frame
        refine_cfg = self._refine_config(dt)
        clock = self.clock
        clock.new_frame()
        with clock("prediction"):
            estimated = self._poses
            if self.cfg.velocity > 0 and self._before is not None:
                self._poses = self._predicted()
            self._before = estimated
        with clock("support"):
            support = self._support(points)
            if self.cfg.level_root == "every":
                self._level_root(support)
            points = self._without_support(points, support)
        cloud, feat, mask = self._encode(points)
        with clock("segmentation"):
            labels = self._segment(mask, self._model_distance(cloud.points))
        with clock("pairs"):
            pairs = pair_inputs(
                cloud,
                labels,
                self._n_parts,
                self.cfg.pairs_per_part,
                self.cfg.min_part_points,
                self._rng,
            )
        votes = self._poses.copy()
        if len(pairs.part):
            with clock("pair_head"):
                dist = pair_distributions(
                    self.ckpt.net, self.ckpt.bins, feat, pairs, self._net_parts
                )
            with clock("voting"):
                for k in np.unique(pairs.part):
                    sel = pairs.part == k
                    votes[k] = self._vote(k, cloud.points, pairs.index[sel], dist, sel)
                    predicted = self.ckpt.mean_extents[self._net_parts[k]] * np.exp(
                        np.average(dist.gamma[sel], axis=0, weights=dist.weights[sel])
                    )
                    m = self.cfg.extent_momentum
                    self._extents[k] = m * self._extents[k] + (1 - m) * predicted
        with clock("observed"):
            observed = self._observed_parts(points, cloud, labels)
        start = self._poses if self.cfg.refine.start_from_previous else votes
        reach = self._slide_reach(dt)
        with clock("icp_align"):
            start = np.stack(
                [
                    self._align(k, start[k], observed[k], refine_cfg.max_correspondence_m, reach)
                    for k in range(self._n_parts)
                ]
            )
        previous = self._poses
        joint_reference = estimated if refine_cfg.joint_motion_reference == "estimate" else previous
        joint_weight = self._joint_motion_weight(dt)
        motion = self._motion_weights(dt)

        def refine(begin: np.ndarray) -> tuple[np.ndarray, float]:
            return refine_poses(
                votes,
                self._thin_models,
                observed,
                self._constraints,
                refine_cfg,
                begin,
                return_energy=True,
                previous=previous,
                motion_weights=motion,
                joint_reference=joint_reference,
                joint_motion_weight=joint_weight,
            )

        with clock("refinement"):
            self._poses, energy = refine(start)
            if self.cfg.restart_from_votes:  # a second start: the votes (a lost part is re-found)
                from_votes, energy_votes = refine(votes)
                if energy_votes < energy:
                    self._poses = from_votes
            if self.cfg.front_quantile is not None:
                self._poses, _ = place_slide_fronts(
                    self._poses,
                    observed,
                    self._initial_extents,
                    self._search_joints,
                    self.cfg.front_quantile,
                    self.cfg.front_margin_m,
                    self.cfg.front_lateral_m,
                    self.cfg.min_part_points,
                )
            if reach is not None:
                self._poses, _ = limit_slides(self._before, self._poses, self._search_joints, reach)
        if self.cfg.takeover_deg is not None:
            self._take_over(votes, np.unique(pairs.part), observed, timestamp)
        searched = self.cfg.relocalise.enabled and self._intrinsics is not None
        if searched and depth is not None and object_mask is not None:
            with clock("relocalise"):
                self._relocalise(depth, object_mask)
        reanchored = self.cfg.reanchor_frames > 0 and not self._fixed_models
        if reanchored and self._frame <= self.cfg.reanchor_frames:
            self._reanchor(votes, voted=np.unique(pairs.part))
        self._update_keyframes(observed, timestamp)
        return self._poses.copy(), self._extents.copy()

    def _take_over(
        self,
        votes: np.ndarray,
        voted: np.ndarray,
        observed: list[np.ndarray],
        timestamp: float | None,
    ) -> None:
        """Give a lost part its vote (``TrackerConfig.takeover_deg``): the pose, a model
        rebuilt from its ``observed`` points there, and a keyframe. Only the part moves (each
        part has its own vote); the kinematic term reconciles its neighbours next frame."""
        limit = self.cfg.takeover_deg
        for k in range(self._n_parts):
            offset = votes[k] @ invert(self._poses[k])  # camera_from_camera, vote from refined
            if k not in voted or rotation_angle_deg(offset, np.eye(4)) <= limit:
                self._disagreed[k], self._last_offset[k] = 0, None
                continue
            last = self._last_offset[k]
            steady = last is not None and rotation_angle_deg(offset, last) < limit / 2
            self._disagreed[k] = self._disagreed[k] + 1 if steady else 1
            self._last_offset[k] = offset
            if self._disagreed[k] < self.cfg.takeover_frames or not self._fits_joints(k, votes[k]):
                continue
            self._poses[k] = votes[k]
            if self._before is not None:
                self._before[k] = votes[k]
            if len(observed[k]) >= self.cfg.min_part_points and not self._fixed_models:
                self._set_model(k, observed[k])
            self._keyframes[k] = votes[k]
            self._since[k] = -1  # _update_keyframes counts this frame
            self._keyframe_times[k] = np.nan if timestamp is None else timestamp
            self._disagreed[k], self._last_offset[k] = 0, None
            self.keyframe_log[k].append(self._frame)
            self.takeover_log.append((self._frame, k))

    def _fits_joints(self, k: int, pose: np.ndarray) -> bool:
        """Part k at ``pose`` (4, 4) keeps every joint it is in within ``takeover_joint_m``
        (root mean square over the joint's points; the other parts at their estimates)."""
        poses = self._poses.copy()
        poses[k] = pose
        for c in self._constraints:
            if k in (c.joint.parent, c.joint.child):
                r = constraint_residuals(c, poses)
                if np.sqrt(np.mean(np.sum(r**2, axis=-1))) > self.cfg.takeover_joint_m:
                    return False
        return True

    def _reanchor(self, votes: np.ndarray, voted: np.ndarray) -> None:
        """Collect each voted part's centre vote in its own (refined) frame; at frame
        ``reanchor_frames`` move every part with votes in at least half of those frames to
        the median of them (``TrackerConfig.reanchor_frames``)."""
        for k in voted:
            self._vote_offsets[k].append(apply(invert(self._poses[k]), votes[k, :3, 3]))
        if self._frame < self.cfg.reanchor_frames:
            return
        for k in range(self._n_parts):
            if 2 * len(self._vote_offsets[k]) >= self.cfg.reanchor_frames:
                self._shift_frame(k, np.median(np.stack(self._vote_offsets[k]), axis=0))

    def _shift_frame(self, k: int, offset: np.ndarray) -> None:
        """Move part k's frame origin to ``offset`` (3,), given in its current frame: every
        pose of the part, its models and its joint points follow, so nothing it fits changes
        but where its origin is."""
        shift = make_pose(translation=offset)
        for poses in (self._poses, self._keyframes, self._before):
            if poses is not None:
                poses[k] = poses[k] @ shift
        self._models[k] = PartModel.from_points(self._models[k].points - offset)
        self._thin_model(k)
        self._constraints = [
            dataclasses.replace(
                c,
                parent_points=c.parent_points - offset if c.joint.parent == k else c.parent_points,
                child_points=c.child_points - offset if c.joint.child == k else c.child_points,
            )
            for c in self._constraints
        ]
        for j in self._search_joints:  # their parent_from_child at frame 0
            if j.parent == k:
                self._rest[j.child] = invert(shift) @ self._rest[j.child]
            if j.child == k:
                self._rest[j.child] = self._rest[j.child] @ shift
        self._search_joints = [
            dataclasses.replace(j, axis_point=j.axis_point - offset) if j.parent == k else j
            for j in self._search_joints
        ]

    def _relocalise(self, depth: np.ndarray, mask: np.ndarray) -> None:
        """Search every child part along its joint, parents first (``relocalise.py``); a part
        placed anew takes its descendants along and starts the next frame without a velocity."""
        cfg = self.cfg.relocalise
        view = None
        for j in self._search_joints:
            if j.type not in cfg.joint_types:
                continue
            view = view or DepthView.of(depth, mask, self._intrinsics, cfg)
            k = j.child
            placements = joint_placements(
                self._poses[j.parent],
                self._poses[k],
                j.type,
                j.axis_direction,
                j.axis_point,
                self._rest[k],
                cfg,
            )
            new = best_placement(
                self._thin_models[k].points,
                self._poses[k],
                placements,
                view,
                cfg,
            )
            if new is None:
                continue
            delta = new @ invert(self._poses[k])
            moved = descendants(self._joints, k)
            self._poses[moved] = delta @ self._poses[moved]
            if self._before is not None:
                self._before[moved] = self._poses[moved]
            self.relocalise_log.append((self._frame, k))

    def _predicted(self) -> np.ndarray:
        """(K, 4, 4) the last estimates, each child part moved on by ``velocity`` times its
        last frame-to-frame motion (in its own frame); roots are not extrapolated."""
        out = self._poses.copy()
        for k in np.flatnonzero(~self._roots):
            out[k] = extrapolate_pose(self._before[k], self._poses[k], self.cfg.velocity)
        return out

    def _seconds_since_last_frame(self, timestamp: float | None) -> float | None:
        """Seconds from the previous tracked frame (or frame 0) to a frame at ``timestamp``;
        None where either time is unknown. Every rate of the tracker's settings (the priors'
        sigmas, the correspondence limit, the slide limit) is multiplied by it."""
        if timestamp is None or self._time is None:
            return None
        return float(timestamp) - self._time

    def _motion_weights(self, dt: float | None) -> np.ndarray | None:
        """(K, 6) inverse sigmas of the root parts' motion prior over ``dt`` seconds since the
        previous frame (None: off, or no time to measure it by)."""
        cfg = self.cfg.refine
        if dt is None or cfg.root_motion_deg_per_s is None:
            return None
        dt = max(dt, 1e-3)
        weights = np.zeros((self._n_parts, 6))
        weights[self._roots] = sigma_weights(
            cfg.root_motion_deg_per_s * dt, cfg.root_motion_m_per_s * dt
        )
        return weights

    def _joint_motion_weight(self, dt: float | None) -> float:
        """The joint motion prior's inverse variance (1 / rad^2) over ``dt`` seconds since the
        previous tracked frame: ``refine.joint_motion_deg_per_s`` times ``dt`` is its sigma
        (0: off, or no time to measure it by)."""
        rate = self.cfg.refine.joint_motion_deg_per_s
        if rate is None or dt is None:
            return 0.0
        sigma = np.deg2rad(rate) * max(dt, 1e-3)
        return float(1 / sigma**2)

    def _support(self, points: np.ndarray) -> Support | None:
        """The support plane of the (N, 3) cloud under the current estimates (None: none
        found, or neither ``remove_support`` nor ``level_root`` asks for it)."""
        if self.cfg.level_root != "off":
            share = min(self.cfg.level_min_share, self.cfg.remove_min_share)
        elif self.cfg.remove_support:
            share = self.cfg.remove_min_share
        else:
            return None
        return find_support(
            np.asarray(points, np.float64),
            self._poses,
            self._extents,
            self._root,
            min_outside_share=share,
        )

    def _level_root(self, support: Support | None) -> None:
        """Level the root's current pose on ``support`` (``level_root``)."""
        enough = support is not None and support.outside_share >= self.cfg.level_min_share
        if self.cfg.level_root != "off" and enough:
            self._poses[self._root] = levelled(self._poses[self._root], support.normal)

    def _without_support(self, points: np.ndarray, support: Support | None) -> np.ndarray:
        """The (N, 3) cloud less the ``support`` plane's points (``remove_support``)."""
        enough = support is not None and support.outside_share >= self.cfg.remove_min_share
        if not self.cfg.remove_support or not enough:
            return points
        keep = ~support.on_plane
        return points[keep] if keep.sum() >= self.cfg.points // 4 else points

    def _refine_config(self, dt: float | None) -> RefineConfig:
        """The refinement's settings for a frame ``dt`` seconds after the last tracked one: the
        correspondence limit widened to ``correspondence_m_per_s`` times ``dt`` where that is
        farther (see :class:`TrackerConfig`)."""
        cfg = self.cfg.refine
        rate = self.cfg.correspondence_m_per_s
        if rate is None or dt is None:
            return cfg
        reach = rate * dt
        if reach <= cfg.max_correspondence_m:
            return cfg
        return dataclasses.replace(cfg, max_correspondence_m=reach)

    def _slide_reach(self, dt: float | None) -> float | None:
        """Metres a prismatic child may slide in the ``dt`` seconds since the previous tracked
        frame (``max_slide_m_per_s`` times ``dt``; None: no limit, no time, or the first
        tracked frame)."""
        rate = self.cfg.max_slide_m_per_s
        if rate is None or dt is None or self._frame <= 1:
            return None
        return rate * max(dt, 1e-3)

    def _align(
        self,
        k: int,
        pose: np.ndarray,
        observed: np.ndarray,
        max_corr: float,
        slide_reach: float | None = None,
    ) -> np.ndarray:
        """Part k's model registered to its observed points from ``pose`` (open3d point-to-point
        ICP, matches up to ``max_corr`` metres): the refinement's starting point. A registration
        that turns the part by more than ``align_gate_deg``, or moves a prismatic child farther
        than ``slide_reach`` metres, is not used (``pose`` is returned).
        Nearest-neighbour correspondences converge slowly along a part's sliding directions
        (about 30 iterations on a dishwasher, measured), which is too many for Gauss-Newton in
        numpy and cheap in open3d."""
        if self._models[k].tree is None or len(observed) < self.cfg.min_part_points:
            return pose
        result = o3d.pipelines.registration.registration_icp(
            self._model_clouds[k],
            o3d.geometry.PointCloud(o3d.utility.Vector3dVector(observed)),
            max_corr,
            pose,
            o3d.pipelines.registration.TransformationEstimationPointToPoint(),
            o3d.pipelines.registration.ICPConvergenceCriteria(
                max_iteration=self.cfg.align_iterations
            ),
        )
        aligned = np.asarray(result.transformation)
        if result.fitness <= 0 or rotation_angle_deg(aligned, pose) > self.cfg.align_gate_deg:
            return pose
        if slide_reach is not None and k in self._sliding:
            if np.linalg.norm(aligned[:3, 3] - pose[:3, 3]) > slide_reach:
                return pose
        return aligned

    def _observed_parts(self, points: np.ndarray, cloud, labels: np.ndarray) -> list[np.ndarray]:
        """Per part, up to ``refine_points`` points of the full cloud, each labelled like its
        nearest subsampled point (the refinement and the models use more points than the
        network needs)."""
        points = np.asarray(points, np.float64)
        if self.cfg.refine_points <= self.cfg.points:
            full, full_labels = cloud.points.astype(np.float64), labels
        else:
            keep = self._rng.choice(len(points), min(self.cfg.refine_points, len(points)), False)
            full = points[np.sort(keep)]
            _, nearest = cKDTree(cloud.points).query(full)
            full_labels = labels[nearest]
        return [full[full_labels == k] for k in range(self._n_parts)]

    def _vote(self, k: int, points: np.ndarray, index: np.ndarray, dist, sel) -> np.ndarray:
        """Vote part k's pose in its keyframe's quasi-canonical frame; returns camera_from_part.

        ``index`` (P_k, 2): part k's pairs; ``sel`` selects their rows of ``dist``.
        """
        key = self._keyframes[k]
        to_canonical = invert(key)
        increment = vote_pose(
            apply(to_canonical, points[index[:, 0]]),
            apply(to_canonical, points[index[:, 1]]),
            {name: p[sel] for name, p in dist.probs.items()},
            dist.sign[sel],
            dist.weights[sel],
            self.ckpt.bins,
            to_canonical @ self._poses[k],
            self.cfg.vote,
        )
        return key @ increment

    def _seconds_since_keyframe(self, k: int, timestamp: float | None) -> float:
        """Seconds from part k's keyframe to this frame; inf where either time is unknown."""
        if timestamp is None or np.isnan(self._keyframe_times[k]):
            return float("inf")
        return float(timestamp) - float(self._keyframe_times[k])

    def _update_keyframes(self, observed: list[np.ndarray], timestamp: float | None) -> None:
        self._since += 1
        for k in range(self._n_parts):
            if len(observed[k]) < self.cfg.min_part_points:
                continue
            keys = self.cfg.keyframes_of(k in self._sliding)
            elapsed = self._seconds_since_keyframe(k, timestamp)
            local, energy = None, float("inf")  # the observation in the part frame, if needed
            if needs_energy(keys, elapsed):
                with self.clock("keyframe_energy"):
                    local = apply(invert(self._poses[k]), observed[k])
                    model = self._models[k]
                    energy = keyframe_energy(model.points, local, model.tree, self._spacings[k])
            # under the dynamic rule a part whose model is empty (it had no points when its
            # model was made) takes its first frame with enough points as a keyframe: an empty
            # model's energy is inf, so the rule alone would never give it one, nor a model
            # (the fixed and none rules take their keyframes regardless of the model)
            empty = self._models[k].tree is None and not self._fixed_models
            first = keys.mode == "dynamic" and empty
            if first or is_new_keyframe(keys, int(self._since[k]), energy, elapsed):
                self._keyframes[k] = self._poses[k]
                with self.clock("model_fusion"):
                    if self._fixed_models:
                        pass  # the canonical model is the part's shape: nothing to add
                    elif self.cfg.model_update == "fuse":
                        if local is None:  # a fixed or kf-none keyframe: no energy was read
                            local = apply(invert(self._poses[k]), observed[k])
                        self._fuse_model(k, local)
                    else:
                        self._set_model(k, observed[k])
                self._since[k] = 0
                self._keyframe_times[k] = np.nan if timestamp is None else timestamp
                self.keyframe_log[k].append(self._frame)


def _searchable_joints(joints: list[Joint]) -> list[Joint]:
    """The joints of the child parts with one joint each (a slider+ part's two,
    ``geometry.joints.part_joint_groups``, are not searched), parents before children."""
    parent = {j.child: j.parent for j in joints}

    def depth(k: int) -> int:
        return 0 if k not in parent else 1 + depth(parent[k])

    single = [joints[g[0]] for g in part_joint_groups([j.child for j in joints]) if len(g) == 1]
    return sorted(single, key=lambda j: depth(j.child))
