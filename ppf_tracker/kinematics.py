"""Joint constraints between part poses, built from the tracker's initial state.

A tracker knows each joint's axis in the parent part's frame (perturbed, from ``InitInfo``) and
the initial part poses (perturbed). From them each constraint fixes points that must map to the
same camera-frame point under the parent's and the child's poses:

- revolute: two points on the axis (the child may only turn about it);
- prismatic: the child's origin and three axis tips, compared after projecting out the sliding
  direction (the child may only slide along it, without turning);
- a part that slides and turns (two joints with the same child, the slide first: PROTOCOL.md's
  slider+ parts): two points on the turn's axis; the first is compared after projecting out the
  slide direction, the axis direction (second minus first) as it is (the child may turn about
  the axis and slide along the slide direction; projecting both points would leave the axis
  free to tilt towards the slide when it is perpendicular to it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from geometry.joints import part_joint_groups
from geometry.rigid import apply, invert
from ppf_tracker.lie import se3_exp, se3_log

AXIS_SPAN_M = 0.1
"""Distance between the two axis points of a revolute constraint, and the arm of the prismatic
constraint's tip points, metres."""


@dataclass(frozen=True, eq=False)
class Joint:
    """A joint as the tracker knows it.

    Attributes:
        type: ``"revolute"`` or ``"prismatic"``.
        parent, child: part indices.
        axis_direction: (3,) unit vector, parent frame.
        axis_point: (3,) metres, parent frame.
    """

    type: Literal["revolute", "prismatic"]
    parent: int
    child: int
    axis_direction: np.ndarray
    axis_point: np.ndarray


@dataclass(frozen=True, eq=False)
class JointConstraint:
    """Matched points of one joint.

    Attributes:
        joint: the joint.
        parent_points: (M, 3) metres, parent frame.
        child_points: (M, 3) metres, child frame; the same physical points.
        slide_direction: (3,) parent frame for a prismatic joint (projected out), else None.
        turn_axis: a slider+ part: the two points are its turn axis; the residual rows are the
            first point's disagreement without the slide and the axis direction's.
    """

    joint: Joint
    parent_points: np.ndarray
    child_points: np.ndarray
    slide_direction: np.ndarray | None
    turn_axis: bool = False


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def joint_constraints(joints: list[Joint], poses: np.ndarray) -> list[JointConstraint]:
    """Constraints from the joints and the (K, 4, 4) initial camera_from_part poses: one per
    child part (a slider+ part's slide and turn make one)."""
    out = []
    for group in part_joint_groups([j.child for j in joints]):
        j = joints[group[0]]
        child_from_parent = invert(poses[j.child]) @ poses[j.parent]
        d = _unit(j.axis_direction)
        if len(group) == 2:  # a slider+ part: slide, then turn
            turn = joints[group[1]]
            t = _unit(turn.axis_direction)
            parent_pts = np.stack([turn.axis_point, turn.axis_point + AXIS_SPAN_M * t]).astype(
                float
            )
            child_pts = apply(child_from_parent, parent_pts)
            out.append(JointConstraint(j, parent_pts, child_pts, d, turn_axis=True))
        elif j.type == "revolute":
            parent_pts = np.stack([j.axis_point, j.axis_point + AXIS_SPAN_M * d]).astype(float)
            out.append(JointConstraint(j, parent_pts, apply(child_from_parent, parent_pts), None))
        else:
            child_pts = np.vstack([np.zeros(3), AXIS_SPAN_M * np.eye(3)])
            parent_pts = apply(invert(child_from_parent), child_pts)
            out.append(JointConstraint(j, parent_pts, child_pts, d))
    return out


def constraint_residuals(c: JointConstraint, poses: np.ndarray) -> np.ndarray:
    """(M, 3) metres: child-mapped minus parent-mapped points (slide direction removed)."""
    a = apply(poses[c.joint.parent], c.parent_points)
    b = apply(poses[c.joint.child], c.child_points)
    r = b - a
    if c.slide_direction is not None:
        s = poses[c.joint.parent, :3, :3] @ c.slide_direction
        if c.turn_axis:
            return turn_axis_rows(r, np.eye(3) - np.outer(s, s))
        r = r - np.outer(r @ s, s)
    return r


def turn_axis_rows(per_point: np.ndarray, proj: np.ndarray) -> np.ndarray:
    """A slider+ constraint's two rows from its two points' rows (residuals (2, 3) or Jacobians
    (2, 3, n)): the axis base with the slide projected out (``proj``, (3, 3)), and the axis
    direction (second point minus first) as it is."""
    return np.stack([proj @ per_point[0], per_point[1] - per_point[0]])


def limit_slides(
    before: np.ndarray, poses: np.ndarray, joints: list[Joint], max_slide_m: float
) -> tuple[np.ndarray, list[int]]:
    """Hold every prismatic child's slide since the previous frame to ``max_slide_m``.

    Args:
        before: (K, 4, 4) the previous frame's camera_from_part estimates.
        poses: (K, 4, 4) this frame's estimates.
        joints: the kinematic tree, parents before children (a part with two joints, a
            slider+ part, is not limited: pass only single joints).
        max_slide_m: the most a child's origin may move in its parent's frame, metres.

    Returns:
        The (K, 4, 4) poses, where each child whose origin moved farther in its parent's frame
        is moved back along its own motion since ``before`` (its parent-frame increment, in
        the group, scaled) until the move is ``max_slide_m``, its descendants with it; and the
        indices of the children held back. Revolute joints are left as they are.
    """
    out = np.array(poses, np.float64, copy=True)
    held = []
    for j in joints:
        if j.type != "prismatic":
            continue
        k, p = j.child, j.parent
        was = invert(before[p]) @ before[k]
        now = invert(out[p]) @ out[k]
        slide = float(np.linalg.norm(now[:3, 3] - was[:3, 3]))
        if slide <= max_slide_m:
            continue
        step = se3_log(invert(was) @ now) * (max_slide_m / slide)
        held_pose = out[p] @ was @ se3_exp(step)
        # the descendants keep their poses relative to k; k itself is set, not moved by
        # held_pose @ invert(out[k]) @ out[k]: a limit applied at every frame would compound
        # the rounding of invert(out[k]) @ out[k] ~ I into a pose that is no longer rigid
        below = descendants(joints, k)[1:]
        out[below] = held_pose @ invert(out[k]) @ out[below]
        out[k] = held_pose
        held.append(k)
    return out, held


def descendants(joints: list[Joint], k: int) -> list[int]:
    """Part k and every part below it in the tree of ``joints``."""
    out, todo = [], [k]
    while todo:
        out.append(todo.pop())
        todo.extend(j.child for j in joints if j.parent == out[-1])
    return out


def place_slide_fronts(
    poses: np.ndarray,
    observed: list[np.ndarray],
    extents: np.ndarray,
    joints: list[Joint],
    quantile: float,
    margin_m: float,
    lateral_m: float,
    min_points: int,
) -> tuple[np.ndarray, list[int]]:
    """Slide every prismatic child along its joint so that its box's front lies on its points.

    A drawer's front is its box's face on the positive side of its slide (the side it opens
    to: positive joint states open, docs/PROTOCOL.md "Canonical frames"), and the outermost of
    its points lie on it, whatever its state. So, along the slide direction in the child's
    frame: where the ``quantile`` of its points' coordinates lies beyond the front, the child
    is slid out until the front is there; where it lies more than ``margin_m`` behind the
    front, the child is slid in until it is ``margin_m`` behind. Only the points within its
    box across the slide (``lateral_m`` of slack) count: a neighbouring drawer's points, which
    the mask head may give it, lie above or below it.

    Args:
        poses: (K, 4, 4) camera_from_part estimates.
        observed: K arrays (N_k, 3), each part's assigned points, camera frame, metres.
        extents: (K, 3) box side lengths along the part axes, metres.
        joints: the single joints of the kinematic tree, parents before children.
        quantile: in (0.5, 1]: the share of a child's points taken to lie behind its front.
        margin_m: how far behind the front those points may lie before the child is slid in.
        lateral_m: slack of the box across the slide, metres.
        min_points: a child with fewer points within its box across the slide is not moved.

    Returns:
        The (K, 4, 4) poses, each moved child with its descendants; the indices moved.
    """
    out = np.array(poses, np.float64, copy=True)
    moved = []
    for j in joints:
        k = j.child
        if j.type != "prismatic" or len(observed[k]) < min_points:
            continue
        # the slide direction in the child's frame, and the box's reach along it
        axis = out[k, :3, :3].T @ out[j.parent, :3, :3] @ _unit(j.axis_direction)
        reach = 0.5 * float(np.abs(axis) @ extents[k])
        local = apply(invert(out[k]), observed[k])
        along = local @ axis
        across = local - along[:, None] * axis
        inside = np.all(np.abs(across) <= extents[k] / 2 + lateral_m, axis=1)
        if inside.sum() < min_points:
            continue
        gap = float(np.quantile(along[inside], quantile)) - reach  # > 0: points beyond the front
        shift = max(gap, 0.0) + min(gap + margin_m, 0.0)
        if shift == 0.0:
            continue
        move = np.eye(4)
        move[:3, 3] = shift * axis
        new = out[k] @ move
        below = descendants(joints, k)[1:]
        out[below] = new @ invert(out[k]) @ out[below]
        out[k] = new
        moved.append(k)
    return out, moved
