"""A ReArt sequence's kinematics: the joints checked against the link motion, the estimated part
frames and boxes, the part poses and the joint states.

The canonical frame is the root link's frame in frame 0 (the rest state), and every joint state
is relative to frame 0 (so it is 0 there).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np
from scipy.spatial.transform import Rotation

from datasets.part_frames import compute_part_frames
from datasets.partnet_loader import ArticulatedObject, Joint, Part
from datasets.reart_errors import fail
from datasets.reart_sequence import Sequence
from datasets.reart_urdf import JointSpec
from datasets.render.base import MeshArrays
from geometry.joints import joint_state_from_poses
from geometry.rigid import apply, invert

AXIS_TOLERANCE_DEG = 10.0
"""Largest angle between the given joint axis and the axis the link transformations show."""
MIN_ROTATION_DEG = 5.0
MIN_TRANSLATION_M = 0.01
"""The axis is checked only when the joint moves at least this far in the sequence."""
FIXED_TOLERANCE_DEG = 2.0
FIXED_TOLERANCE_M = 0.01
"""How far the two links of a fixed joint may move relative to each other."""


@dataclass(frozen=True, eq=False)
class PartKinematics:
    """The ground truth of one sequence's parts and moving joints (K parts, J moving joints).

    Attributes:
        poses: (T, K, 4, 4) float64 camera_from_part, metres.
        extents: (K, 3) float64 box sizes, metres, part frames.
        joint_states: (T, J) float64, radians or metres, relative to frame 0.
        joints: the moving joints as a video's ``joints`` attribute holds them (name, type,
            parent, child, axis_direction, axis_point, lower, upper; axes in the parent part's
            frame, limits relative to frame 0).
    """

    poses: np.ndarray
    extents: np.ndarray
    joint_states: np.ndarray
    joints: list[dict]


def link_tracks(seq: Sequence) -> np.ndarray:
    """(T, K, 4, 4) float64 camera_from_link of every part's root link, metres."""
    return np.stack([seq.link_track(name) for name in seq.part_roots], axis=1)


def rest_poses(links: np.ndarray) -> np.ndarray:
    """(K, 4, 4) float64 object_from_link at rest (frame 0) of (T, K, 4, 4) camera_from_link."""
    return invert(links[0, 0]) @ links[0]


def check_joint(seq: Sequence, jt: JointSpec) -> dict:
    """Check a joint against the link motion; returns what was measured.

    A fixed joint must hold its links rigid; a moving joint's axis must agree with the motion
    the links show (when they show enough of it).

    Returns:
        ``joint``, ``type`` and, for a moving joint, ``checked`` (whether it moved enough) and,
        when checked, ``axis_deviation_deg`` and (revolute) ``axis_point_offset_m``.
    """
    rel = invert(seq.link_track(jt.parent)) @ seq.link_track(jt.child)  # parent_from_child
    motion = rel @ invert(rel[0])  # in the parent link's frame
    rotvec = Rotation.from_matrix(motion[:, :3, :3]).as_rotvec()
    angles = np.linalg.norm(rotvec, axis=1)
    shifts = np.linalg.norm(motion[:, :3, 3], axis=1)
    report: dict = {"joint": jt.name, "type": jt.type}
    if jt.type == "fixed":
        if np.degrees(angles.max()) > FIXED_TOLERANCE_DEG or (shifts.max() > FIXED_TOLERANCE_M):
            fail(
                f"{seq.urdf_path}: joint {jt.name!r} is fixed, but in {seq.directory} link "
                f"{jt.child!r} moves {np.degrees(angles.max()):.1f} deg / {shifts.max():.3f} m "
                f"relative to {jt.parent!r}"
            )
        return report
    axis = jt.origin[:3, :3] @ jt.axis  # parent link frame
    t = int(np.argmax(angles if jt.type == "revolute" else shifts))
    moved = (
        np.degrees(angles[t]) >= MIN_ROTATION_DEG
        if jt.type == "revolute"
        else shifts[t] >= MIN_TRANSLATION_M
    )
    report["checked"] = bool(moved)
    if moved:
        seen = rotvec[t] / angles[t] if jt.type == "revolute" else motion[t, :3, 3] / shifts[t]
        off = float(np.degrees(np.arccos(np.clip(abs(seen @ axis), 0.0, 1.0))))
        report["axis_deviation_deg"] = off
        if off > AXIS_TOLERANCE_DEG:
            fail(
                f"{seq.urdf_path}: the axis of joint {jt.name!r} is {off:.0f} deg from the "
                f"{'rotation' if jt.type == 'revolute' else 'translation'} that the link "
                f"transformations of {seq.directory} show (give joint_axis)"
            )
        if jt.type == "revolute":
            # M = Trans(p) R Trans(-p): how far the given axis line is from the one seen.
            rot, p = motion[t, :3, :3], jt.origin[:3, 3]
            residual = motion[t, :3, 3] - (np.eye(3) - rot) @ p
            residual -= (residual @ axis) * axis
            report["axis_point_offset_m"] = float(
                np.linalg.norm(residual) / (2 * np.sin(angles[t] / 2))
            )
    return report


def urdf_state(jt: JointSpec, rel0: np.ndarray) -> float:
    """The joint's state in URDF coordinates at frame 0 (parent_from_child = origin @ motion).

    Args:
        jt: the joint.
        rel0: (4, 4) float64 parent_link_from_child_link in frame 0, metres.
    """
    return float(joint_state_from_poses(jt.origin, rel0, jt.type, jt.axis, np.zeros(3), np.eye(4)))


def part_kinematics(
    seq: Sequence, links: np.ndarray, rest: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> PartKinematics:
    """Part frames from the observed boxes, the part poses and the moving joints' states.

    Args:
        seq: the sequence.
        links: (T, K, 4, 4) float64 camera_from_link of every part's root link, metres.
        rest: (K, 4, 4) float64 object_from_link at rest (frame 0), metres.
        lo, hi: (K, 3) float64 corners of every part's observed box, metres, canonical frame.
    """
    T = len(seq.frames)

    def parent_from_joint(jt: JointSpec) -> np.ndarray:
        root = seq.part_roots[seq.part_of_link[jt.parent]]
        root_from_link = invert(seq.link_track(root)[0]) @ seq.link_track(jt.parent)[0]
        return root_from_link @ jt.origin

    moving = [jt for jt in seq.joints if jt.type != "fixed"]
    parts = tuple(
        Part(
            name,
            name,
            tuple(n for n in seq.part_of_link if seq.part_of_link[n] == k),
            MeshArrays(apply(invert(rest[k]), _box_corners(lo[k], hi[k])), np.zeros((0, 3), int)),
        )
        for k, name in enumerate(seq.part_roots)
    )
    joints = tuple(
        Joint(
            jt.name,
            jt.type,
            seq.part_of_link[jt.parent],
            seq.part_of_link[jt.child],
            parent_from_joint(jt),
            jt.axis,
            0.0,
            0.0,
        )  # fmt: skip
        for jt in moving
    )
    obj = ArticulatedObject(seq.category, seq.name, seq.directory, seq.urdf_path, parts, joints)
    pf = compute_part_frames(obj, rest)
    poses = links @ pf.link_from_part[None]

    states = np.zeros((T, len(moving)))
    described = []
    for j, (jt, joint) in enumerate(zip(moving, joints, strict=True)):
        p, c = joint.parent, joint.child
        rest_pc = invert(poses[0, p]) @ poses[0, c]
        states[:, j] = joint_state_from_poses(
            poses[:, p], poses[:, c], jt.type, pf.axis_direction[j], pf.axis_point[j], rest_pc
        )
        states[0, j] = 0.0  # exactly, by definition of the rest state
        lower, upper = float(states[:, j].min()), float(states[:, j].max())
        if jt.limits is not None:
            rel0 = invert(seq.link_track(jt.parent)[0]) @ seq.link_track(jt.child)[0]
            q0 = urdf_state(jt, rel0)
            lower, upper = min(lower, jt.limits[0] - q0), max(upper, jt.limits[1] - q0)
        described.append(  # the keys of a video's "joints" attribute
            {
                "name": joint.name,
                "type": joint.type,
                "parent": p,
                "child": c,
                "axis_direction": [float(x) for x in pf.axis_direction[j]],
                "axis_point": [float(x) for x in pf.axis_point[j]],
                "lower": lower,
                "upper": upper,
            }
        )
    return PartKinematics(poses, pf.extents, states, described)


def _box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(8, 3) corners of the axis-aligned box [lo, hi]."""
    return np.array(
        [[(lo, hi)[i][axis] for axis, i in enumerate(c)] for c in product((0, 1), repeat=3)]
    )
