"""Finding a lost child part again along its joint, scored against the depth image.

A tracker that has lost a part does not come back by itself: the vote windows, the ICP start
and the refinement all begin at the previous estimate. This module searches the whole range of
a child part's joint instead: given the parent's estimate, the child is placed at every state
of a grid over its joint (``parent @ M(q) @ rest``, ``geometry.joints.joint_motion``), and each
placement of the part's model is scored against what the camera sees (:func:`depth_support`).
A placement that explains the depth image clearly better than the current estimate replaces it.
No ground truth is used: the depth image, the object's mask and the camera are the tracker's
inputs (PROTOCOL.md), and the model is the tracker's own.

The score is a render-and-compare one: each model point is projected into the image and compared
with the depth measured at its pixel. A point on the observed surface supports the placement; a
point in front of the observed surface, or over a pixel that is not the object's, is in space
the camera sees through and counts against it; a point behind the observed surface is hidden and
counts neither way (a drawer's sides inside its cabinet, the far side of a part's model).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import binary_dilation

from geometry.camera import Intrinsics
from geometry.joints import joint_motion, joint_state_from_poses


@dataclass(frozen=True)
class RelocaliseConfig:
    """The joint search.

    Attributes:
        enabled: search at every frame (off by default: on validation videos it lost more
            parts than it found again; docs/PPF_TRACKER.md has the figures).
        surface_m: a model point within this of the measured depth at its pixel is on the
            observed surface, metres.
        front_m: a model point nearer than the measured depth by more than this is in space the
            camera sees through, metres (wider than ``surface_m``: a part model carries the
            error of the pose it was built at, about 2 cm).
        mask_px: a model point over a pixel within this many pixels of the object's mask is
            not counted as off the object (thin parts are a few pixels wide).
        revolute_step_deg: grid step over a revolute joint's full turn, degrees.
        prismatic_range_m, prismatic_step_m: a prismatic joint's grid, metres either side of
            the current state, and its step.
        lost_below: the current pose is searched from only when fewer than this share of the
            part's model points lie on the observed surface.
        found_above: a placement is taken only when at least this share lies on it ...
        margin: ... and its score beats the current pose's by this much.
        joint_types: the joint types searched.
    """

    enabled: bool = False
    surface_m: float = 0.015
    front_m: float = 0.03
    mask_px: int = 2
    revolute_step_deg: float = 5.0
    prismatic_range_m: float = 0.4
    prismatic_step_m: float = 0.01
    lost_below: float = 0.35
    found_above: float = 0.6
    margin: float = 0.3
    joint_types: tuple[str, ...] = ("revolute", "prismatic")


@dataclass(frozen=True, eq=False)
class DepthView:
    """What the search compares placements with: one frame's depth image, the object's mask
    grown by ``mask_px`` pixels, and the camera."""

    depth: np.ndarray
    near_mask: np.ndarray
    intrinsics: Intrinsics

    @classmethod
    def of(
        cls, depth: np.ndarray, mask: np.ndarray, intrinsics: Intrinsics, cfg: RelocaliseConfig
    ) -> DepthView:
        near = binary_dilation(mask, iterations=cfg.mask_px) if cfg.mask_px > 0 else mask
        return cls(np.asarray(depth, np.float32), near, intrinsics)


def depth_support(
    points: np.ndarray, view: DepthView, cfg: RelocaliseConfig
) -> tuple[np.ndarray, np.ndarray]:
    """How well placed model points explain a depth image.

    Args:
        points: (C, M, 3) camera-frame model points of C placements, metres.
        view: the frame's depth image (0: no return), grown object mask and camera.
        cfg: the bands (``surface_m``, ``front_m``).

    Returns:
        (C,) the share of points on the observed surface, and (C,) the score: that share less
        the share in seen-through space (nearer than the measured depth by ``front_m``, or
        over a pixel away from the object's mask with nothing nearer there). Points hidden
        behind the surface, outside the image or behind the camera count neither way.
    """
    intr, depth = view.intrinsics, view.depth
    z = points[..., 2]
    front = z > 1e-6
    zs = np.where(front, z, 1.0)
    u = np.floor(points[..., 0] / zs * intr.fx + intr.cx).astype(np.int64)
    v = np.floor(points[..., 1] / zs * intr.fy + intr.cy).astype(np.int64)
    inside = front & (u >= 0) & (u < depth.shape[1]) & (v >= 0) & (v < depth.shape[0])
    u, v = np.where(inside, u, 0), np.where(inside, v, 0)
    measured = depth[v, u].astype(np.float64)
    near_object = view.near_mask[v, u]
    residual = z - measured
    returned = measured > 0
    on_surface = inside & near_object & returned & (np.abs(residual) < cfg.surface_m)
    in_front = returned & (residual < -cfg.front_m)
    off_object = ~near_object & ~(returned & (residual > cfg.surface_m))
    seen_through = inside & (in_front | off_object)
    m = points.shape[-2]
    on = on_surface.sum(-1) / m
    return on, on - seen_through.sum(-1) / m


def joint_states(joint_type: str, current: float, cfg: RelocaliseConfig) -> np.ndarray:
    """(S,) the grid of joint states searched around the ``current`` state (radians or metres):
    a revolute joint's whole turn, a prismatic joint's ``prismatic_range_m`` either side."""
    if joint_type == "revolute":
        step = np.deg2rad(cfg.revolute_step_deg)
        return current + np.arange(-np.pi, np.pi, step)
    n = int(round(cfg.prismatic_range_m / cfg.prismatic_step_m))
    return current + cfg.prismatic_step_m * np.arange(-n, n + 1)


def joint_placements(
    parent_pose: np.ndarray,
    child_pose: np.ndarray,
    joint_type: str,
    axis_direction: np.ndarray,
    axis_point: np.ndarray,
    rest: np.ndarray,
    cfg: RelocaliseConfig,
) -> np.ndarray:
    """(S, 4, 4) camera_from_child placements over the joint's grid, given the parent's pose.

    Args:
        parent_pose, child_pose: (4, 4) the current camera_from_part estimates.
        joint_type, axis_direction, axis_point: the joint, axis in the parent frame.
        rest: (4, 4) parent_from_child at the joint state the states are counted from.
    """
    current = float(
        joint_state_from_poses(
            parent_pose, child_pose, joint_type, axis_direction, axis_point, rest
        )
    )
    states = joint_states(joint_type, current, cfg)
    return parent_pose @ joint_motion(joint_type, axis_direction, axis_point, states) @ rest


def best_placement(
    model: np.ndarray,
    current: np.ndarray,
    placements: np.ndarray,
    view: DepthView,
    cfg: RelocaliseConfig,
) -> np.ndarray | None:
    """The placement that replaces the ``current`` (4, 4) pose of a part, or None.

    Args:
        model: (M, 3) the part's model points, part frame, metres.
        placements: (S, 4, 4) camera_from_part candidates.
        view: the frame's depth image, mask and camera.

    Returns:
        The best-scoring placement, when the current pose looks lost (``lost_below``), the
        placement is well supported (``found_above``) and its score beats the current one's by
        ``margin``.
    """
    if len(model) == 0 or len(placements) == 0:
        return None
    poses = np.concatenate([current[None], placements])
    posed = np.einsum("cij,mj->cmi", poses[:, :3, :3], model) + poses[:, None, :3, 3]
    on, score = depth_support(posed, view, cfg)
    best = int(score[1:].argmax()) + 1
    lost = on[0] < cfg.lost_below
    taken = lost and on[best] >= cfg.found_above and score[best] >= score[0] + cfg.margin
    return poses[best] if taken else None
