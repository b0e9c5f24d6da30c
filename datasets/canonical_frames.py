"""Which way a model faces: the quarter turn about the up axis that takes its root frame to the
canonical frame of docs/PROTOCOL.md ("Canonical frames of real models").

A PartNet-Mobility model stands z up in its root frame (after the URDF's fixed root joint), but
which horizontal axis its front faces is the dataset's choice per category, not ours. Each
category's front is read from its kinematics and parts at the rest state, without labels; the
quarter turn about z (0, 90, 180 or 270 degrees, an exact integer matrix) that points it closest
to the canonical axis of that front is the model's ``canonical_from_root``:

- laptop, ReArt box and stapler: from the hinge to the base's centre, to +y (the hinge is at
  the back);
- dishwasher: from the body's centre to the door's, to +y (the door is the front);
- drawer: the drawers' opening direction (their slide axes, towards positive states), to +y;
- eyeglasses: from the temples' centre to the frame's, to +y (the open temples reach back);
- ReArt cutter: the blade's slide direction (out of the front), to +x.

Scissors lie flat and are not turned: from their kinematics alone their tips cannot be told from
their handles. The procedural families are built in the canonical frame, so
every one of them gets the identity (tested).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

QUARTER_TURNS = tuple(
    np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=np.float64)
    for c, s in ((1, 0), (0, 1), (-1, 0), (0, -1))
)
"""Rotations about z by 0, 90, 180 and 270 degrees."""


def _hinge_to_root(centroids, axis_points, axis_directions, types) -> np.ndarray:
    return centroids[0] - axis_points[0]


def _root_to_children(centroids, axis_points, axis_directions, types) -> np.ndarray:
    return centroids[1:].mean(axis=0) - centroids[0]


def _children_to_root(centroids, axis_points, axis_directions, types) -> np.ndarray:
    return centroids[0] - centroids[1:].mean(axis=0)


def _slide_directions(centroids, axis_points, axis_directions, types) -> np.ndarray:
    slides = [d for d, t in zip(axis_directions, types, strict=True) if t == "prismatic"]
    return np.sum(slides, axis=0) if slides else np.zeros(3)


FRONT_RULES: dict[str, tuple[Callable[..., np.ndarray], int]] = {
    "laptop": (_hinge_to_root, 1),
    "box": (_hinge_to_root, 1),
    "stapler": (_hinge_to_root, 1),
    "dishwasher": (_root_to_children, 1),
    "drawer": (_slide_directions, 1),
    "eyeglasses": (_children_to_root, 1),
    "cutter": (_slide_directions, 0),
}
"""Per category: how to read the front, (3,) in the root frame, from (centroids (K, 3), the
joints' axis points (J, 3) and directions (J, 3), all in the root frame at rest, and the joint
types), and the canonical axis it points along (0: x, 1: y)."""


def canonical_turn(
    category: str,
    centroids: np.ndarray,
    axis_points: np.ndarray,
    axis_directions: np.ndarray,
    types: Sequence[str],
) -> np.ndarray:
    """(3, 3) ``canonical_from_root``: the quarter turn about z that faces the model's front
    along its canonical axis (the identity for a category without a rule, or without a
    horizontal front).

    Args:
        category: our category name.
        centroids: (K, 3) the parts' mean mesh vertices, root frame, rest state, metres.
        axis_points: (J, 3) a point on each joint's axis, root frame, rest state, metres.
        axis_directions: (J, 3) each joint's axis direction, root frame.
        types: the J joint types (``revolute`` or ``prismatic``).
    """
    if category not in FRONT_RULES or len(centroids) < 2:
        return QUARTER_TURNS[0]
    rule, axis = FRONT_RULES[category]
    front = np.asarray(rule(centroids, axis_points, axis_directions, types), np.float64)
    front[2] = 0.0
    if np.linalg.norm(front) < 1e-9:
        return QUARTER_TURNS[0]
    scores = [(turn @ front)[axis] for turn in QUARTER_TURNS]
    return QUARTER_TURNS[int(np.argmax(scores))]


__all__ = ["FRONT_RULES", "QUARTER_TURNS", "canonical_turn"]
