"""Joint motion, and joint states read from part poses (PROTOCOL.md "Scoring": joint state error):
one definition used by the generators, the importer and the scorer.

Conventions (those of the store's kinematic description): a joint's axis direction ``d`` and a
point ``p`` on it are given in the *parent part's* frame; the joint's zero is the rest state,
where the child sits at ``rest = parent_from_child`` (4, 4).

How the state is read from two poses (``camera_from_part``):

1. the child relative to the parent: ``X = inv(parent_pose) @ child_pose`` (``parent_from_child``);
2. the joint's motion, expressed in the parent frame: ``M = X @ inv(rest)``. A joint at state
   ``q`` moves the child rigidly in the parent frame, ``X(q) = M(q) @ rest`` with
   ``M(q) = Trans(p) Rot(d, q) Trans(-p)`` (revolute) or ``Trans(q d)`` (prismatic), so ``M`` is
   exactly that motion, whatever the parent's pose;
3. revolute: ``q`` is the signed angle of ``M``'s rotation ``R_X R_rest^T`` about ``d`` (the
   twist of its swing-twist decomposition, in (-pi, pi]; for a rotation about ``d``, as the
   ground truth always is, exactly its angle); prismatic: ``q = d . (t_X - t_rest)``, the
   displacement of the child's origin along the axis relative to rest (equal to the translation
   of ``M`` along ``d`` when ``M`` is a pure translation).

A part that slides and turns (PartNet-Mobility's ``slider+``: a prismatic joint to a massless
helper link, then a continuous or revolute joint) has two joints with the same parent and
child, the slide first. Both axes are given in the parent frame, the turn's point at slide 0:
``X(q_s, q_t) = Trans(q_s d_s) Rot_{p_t}(d_t, q_t) rest``. The turn is read as a revolute joint
(the slide does not rotate); the slide as ``q_s = d_s . (t_X - t_rest - (R - I)(t_rest - p_t))``
with ``R = R_X R_rest^T`` (:func:`slide_state_from_poses`), which is the prismatic reading above
when the part has not turned.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from geometry.rigid import invert

JointType = Literal["revolute", "prismatic"]


def _unit(v: ArrayLike, name: str) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    if v.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {v.shape}")
    norm = np.linalg.norm(v)
    if not np.isfinite(norm) or norm < 1e-12:
        raise ValueError(f"{name} must be a non-zero finite vector")
    return v / norm


def check_joint_type(joint_type: str) -> None:
    if joint_type not in ("revolute", "prismatic"):
        raise ValueError(f"joint_type must be 'revolute' or 'prismatic', got {joint_type!r}")


def joint_motion(
    joint_type: JointType, axis_direction: ArrayLike, axis_point: ArrayLike, state: ArrayLike
) -> np.ndarray:
    """The motion ``M(q)`` of a joint in its parent part's frame.

    ``Trans(p) Rot(d, q) Trans(-p)`` for a revolute joint (``q`` radians about the axis through
    ``p``), ``Trans(q d)`` for a prismatic one (``q`` metres). The child at state ``q`` sits at
    ``parent_from_child = M(q) @ rest``.

    Args:
        joint_type: ``"revolute"`` or ``"prismatic"``.
        axis_direction: (3,) axis direction in the parent part frame (normalised here).
        axis_point: (3,) a point on the axis in the parent part frame, metres.
        state: (...,) joint states, radians or metres.

    Returns:
        (..., 4, 4) float64 motions.
    """
    check_joint_type(joint_type)
    d = _unit(axis_direction, "axis_direction")
    p = np.asarray(axis_point, dtype=np.float64)
    if p.shape != (3,):
        raise ValueError(f"axis_point must have shape (3,), got {p.shape}")
    q = np.asarray(state, dtype=np.float64)
    out = np.zeros(q.shape + (4, 4))
    out[..., 3, 3] = 1.0
    if joint_type == "prismatic":
        out[..., :3, :3] = np.eye(3)
        out[..., :3, 3] = q[..., None] * d
        return out
    rot = Rotation.from_rotvec(q.reshape(-1, 1) * d).as_matrix().reshape(q.shape + (3, 3))
    out[..., :3, :3] = rot
    out[..., :3, 3] = p - rot @ p
    return out


def joint_state_from_poses(
    parent_pose: ArrayLike,
    child_pose: ArrayLike,
    joint_type: JointType,
    axis_direction: ArrayLike,
    axis_point: ArrayLike,
    rest_child_in_parent: ArrayLike,
) -> np.ndarray:
    """The joint state implied by a parent's and a child's pose (see the module docstring).

    Args:
        parent_pose: (..., 4, 4) ``camera_from_part`` of the parent part, metres.
        child_pose: (..., 4, 4) ``camera_from_part`` of the child part (broadcastable).
        joint_type: ``"revolute"`` or ``"prismatic"``.
        axis_direction: (3,) the joint axis in the parent part frame (normalised here).
        axis_point: (3,) a point on the axis in the parent part frame, metres. Neither the
            angle of a rotation nor a displacement along a direction depends on where the axis
            passes, so the state does not use it; it is taken (and checked) so that the call
            mirrors the kinematic description, as :func:`joint_motion` does.
        rest_child_in_parent: (4, 4) ``parent_from_child`` at the rest state (state 0).

    Returns:
        (...,) float64: radians in (-pi, pi] (revolute) or metres (prismatic).
    """
    check_joint_type(joint_type)
    d = _unit(axis_direction, "axis_direction")
    if np.asarray(axis_point).shape != (3,):
        raise ValueError(f"axis_point must have shape (3,), got {np.shape(axis_point)}")
    parent = np.asarray(parent_pose, dtype=np.float64)
    child = np.asarray(child_pose, dtype=np.float64)
    rest = np.asarray(rest_child_in_parent, dtype=np.float64)
    for name, arr in (("parent_pose", parent), ("child_pose", child)):
        if arr.shape[-2:] != (4, 4):
            raise ValueError(f"{name} must have shape (..., 4, 4), got {arr.shape}")
    if rest.shape != (4, 4):
        raise ValueError(f"rest_child_in_parent must have shape (4, 4), got {rest.shape}")
    x = invert(parent) @ child  # parent_from_child
    if joint_type == "prismatic":
        return (x[..., :3, 3] - rest[:3, 3]) @ d
    rot = x[..., :3, :3] @ rest[:3, :3].T  # rotation of M = X inv(rest)
    shape = rot.shape[:-2]
    if rot.size == 0:
        return np.zeros(shape)
    quat = Rotation.from_matrix(rot.reshape(-1, 3, 3)).as_quat()  # xyzw
    twist = 2.0 * np.arctan2(quat[:, :3] @ d, quat[:, 3])
    # The quaternion's sign is arbitrary: fold 2 atan2 from (-2 pi, 2 pi] into (-pi, pi].
    twist = np.where(twist > np.pi, twist - 2 * np.pi, twist)
    twist = np.where(twist <= -np.pi, twist + 2 * np.pi, twist)
    return twist.reshape(shape)


def part_joint_groups(children: Sequence[int]) -> list[list[int]]:
    """The indices of each child part's joints, in joint order: one joint, or a slider+ part's
    slide and turn (two consecutive joints with the same child, the slide first).

    Args:
        children: each joint's child part index, in joint order.
    """
    groups: list[list[int]] = []
    for i, child in enumerate(children):
        if groups and children[groups[-1][0]] == child:
            groups[-1].append(i)
        else:
            groups.append([i])
    return groups


def slide_state_from_poses(
    parent_pose: ArrayLike,
    child_pose: ArrayLike,
    slide_direction: ArrayLike,
    turn_point: ArrayLike,
    rest_child_in_parent: ArrayLike,
) -> np.ndarray:
    """The slide of a part that slides and turns, from a parent's and a child's pose.

    The turn's own state is :func:`joint_state_from_poses` of the turn joint (revolute).

    Args:
        parent_pose: (..., 4, 4) ``camera_from_part`` of the parent part, metres.
        child_pose: (..., 4, 4) ``camera_from_part`` of the child part (broadcastable).
        slide_direction: (3,) the slide's axis in the parent part frame (normalised here).
        turn_point: (3,) a point on the turn's axis in the parent part frame at slide 0, metres.
        rest_child_in_parent: (4, 4) ``parent_from_child`` with both joints at 0.

    Returns:
        (...,) float64 metres along the slide direction.
    """
    d = _unit(slide_direction, "slide_direction")
    p = np.asarray(turn_point, dtype=np.float64)
    if p.shape != (3,):
        raise ValueError(f"turn_point must have shape (3,), got {p.shape}")
    rest = np.asarray(rest_child_in_parent, dtype=np.float64)
    if rest.shape != (4, 4):
        raise ValueError(f"rest_child_in_parent must have shape (4, 4), got {rest.shape}")
    x = invert(np.asarray(parent_pose, dtype=np.float64)) @ np.asarray(child_pose, np.float64)
    rot = x[..., :3, :3] @ rest[:3, :3].T
    offset = np.einsum("...ij,j->...i", rot - np.eye(3), rest[:3, 3] - p)
    return (x[..., :3, 3] - rest[:3, 3] - offset) @ d


__all__ = [
    "JointType",
    "check_joint_type",
    "joint_motion",
    "joint_state_from_poses",
    "part_joint_groups",
    "slide_state_from_poses",
]
