"""The perturbed initial state every tracker gets at frame 0 (PROTOCOL.md, "What a tracker
receives"), drawn from a generator seeded by (store seed, video id).

Order of draws (fixed, so every method gets the same state): for each part in table order, the
rotation axis (3 normals, normalised), the rotation angle factor, the translation direction
(3 normals, normalised), the translation factor, the extents factor; then for each joint in
order, the axis of the direction's tilt (3 normals, projected perpendicular to the direction),
the tilt factor, the point's offset direction (3 normals), the offset factor.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation


@dataclass(frozen=True)
class PerturbationConfig:
    """Magnitudes, as PROTOCOL.md fixes them (CAPTRA's perturbation of its initial state).

    Attributes:
        rotation_deg: rotation about a uniformly random axis by |N(0,1)| times this, degrees.
        translation_m: translation along a random unit direction by N(0,1) times this, metres.
        scale_sigma: the extents multiplied by one factor 1 + scale_sigma N(0,1) ...
        scale_clip: ... clipped to this range.
        axis_direction_deg: joint axis direction tilted by |N(0,1)| times this, degrees.
        axis_point_m: joint axis point moved by N(0,1) times this, metres.
    """

    rotation_deg: float = 3.0
    translation_m: float = 0.02
    scale_sigma: float = 0.05
    scale_clip: tuple[float, float] = (0.8, 1.2)
    axis_direction_deg: float = 3.0
    axis_point_m: float = 0.01


@dataclass(frozen=True, eq=False)
class InitialState:
    """The perturbed frame-0 state: poses (K, 4, 4), extents (K, 3), joint axes (J, 3) x 2."""

    poses: np.ndarray
    extents: np.ndarray
    axis_directions: np.ndarray
    axis_points: np.ndarray


def perturbation_rng(store_seed: int, video_id: str) -> np.random.Generator:
    """The generator of a video's initial state."""
    return np.random.default_rng(
        np.random.SeedSequence([store_seed, zlib.crc32(video_id.encode())])
    )


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def perturb_initial_state(
    poses: np.ndarray,
    extents: np.ndarray,
    axis_directions: np.ndarray,
    axis_points: np.ndarray,
    rng: np.random.Generator,
    cfg: PerturbationConfig = PerturbationConfig(),
) -> InitialState:
    """Perturb the ground-truth frame-0 state.

    Args:
        poses: (K, 4, 4) float64 ground-truth camera_from_part at frame 0.
        extents: (K, 3) float64 metres.
        axis_directions: (J, 3) unit vectors in the parent part frames.
        axis_points: (J, 3) metres in the parent part frames.
        rng: from :func:`perturbation_rng`.
        cfg: magnitudes.
    """
    out_poses = np.array(poses, dtype=np.float64, copy=True)
    out_extents = np.array(extents, dtype=np.float64, copy=True)
    for k in range(len(poses)):
        axis = _unit(rng)
        angle = np.deg2rad(abs(rng.normal()) * cfg.rotation_deg)
        direction = _unit(rng)
        shift = rng.normal() * cfg.translation_m
        scale = np.clip(1.0 + cfg.scale_sigma * rng.normal(), *cfg.scale_clip)
        out_poses[k, :3, :3] = Rotation.from_rotvec(axis * angle).as_matrix() @ poses[k, :3, :3]
        out_poses[k, :3, 3] = poses[k, :3, 3] + direction * shift
        out_extents[k] = extents[k] * scale
    out_dirs = np.array(axis_directions, dtype=np.float64, copy=True).reshape(-1, 3)
    out_points = np.array(axis_points, dtype=np.float64, copy=True).reshape(-1, 3)
    for j in range(len(out_dirs)):
        d = out_dirs[j] / np.linalg.norm(out_dirs[j])
        tilt_axis = rng.normal(size=3)
        tilt_axis -= tilt_axis.dot(d) * d
        tilt_axis /= np.linalg.norm(tilt_axis)
        tilt = np.deg2rad(abs(rng.normal()) * cfg.axis_direction_deg)
        out_dirs[j] = Rotation.from_rotvec(tilt_axis * tilt).apply(d)
        offset_dir = _unit(rng)
        out_points[j] = out_points[j] + offset_dir * rng.normal() * cfg.axis_point_m
    return InitialState(out_poses, out_extents, out_dirs, out_points)
