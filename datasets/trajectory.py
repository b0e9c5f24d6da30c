"""Smooth joint, object and camera trajectories for one video.

Every motion is a smooth interpolation between a few random knots: each segment eases in and out
(the quintic smoothstep, zero velocity and acceleration at the knots), so motion starts and stops
the way a person's or a robot's does. Joints open, close and reverse across a good share of their
range; the camera orbits the object by tens of degrees while its height, distance and aim drift
a little.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from geometry.camera import look_at
from geometry.rigid import make_pose


@dataclass(frozen=True)
class TrajectoryConfig:
    """How videos move.

    Attributes:
        joint_knots: knots of each joint's motion (at least 2); consecutive knots alternate
            between the lower and the upper part of the range, so a joint opens and closes.
        joint_min_sweep: each move between knots covers at least this share of the joint range.
        elevation_deg: range of the camera's elevation above the support plane, degrees.
        azimuth_deg: range of the camera's start azimuth around the object, degrees, 0 = in front
            of it (on the object's +y side); the orbit may leave this range.
        orbit_deg: range of the total orbit over the video, degrees (either direction).
        distance_factor: range of camera distance as a multiple of the distance at which the
            object's bounding sphere just fills the image's smaller field of view.
        distance_jitter: relative change of distance over the video (max).
        elevation_jitter_deg: change of elevation over the video (max), degrees.
        target_jitter: drift of the point the camera looks at, metres as a share of the
            object's radius (max).
        placement_offset: max offset of the object from the support's centre, metres.
    """

    joint_knots: int = 4
    joint_min_sweep: float = 0.5
    elevation_deg: tuple[float, float] = (20.0, 60.0)
    azimuth_deg: tuple[float, float] = (-110.0, 110.0)
    orbit_deg: tuple[float, float] = (20.0, 60.0)
    distance_factor: tuple[float, float] = (0.85, 1.25)
    distance_jitter: float = 0.1
    elevation_jitter_deg: float = 5.0
    target_jitter: float = 0.1
    placement_offset: float = 0.05


def smooth_knots(knots: np.ndarray, n_frames: int) -> np.ndarray:
    """Ease through ``knots`` (M, D) over ``n_frames`` frames; returns (n_frames, D) float64.

    Knots are evenly spaced in time, the first at frame 0 and the last at the final frame.
    """
    knots = np.asarray(knots, dtype=np.float64)
    s = np.linspace(0.0, len(knots) - 1, n_frames)
    seg = np.minimum(s.astype(int), len(knots) - 2)
    u = s - seg
    w = u**3 * (10 - 15 * u + 6 * u**2)  # quintic smoothstep
    return knots[seg] + w[:, None] * (knots[seg + 1] - knots[seg])


def joint_trajectory(
    limits: np.ndarray, n_frames: int, cfg: TrajectoryConfig, rng: np.random.Generator
) -> np.ndarray:
    """(T, J) joint states that open, close and reverse across the limits (J, 2)."""
    if len(limits) == 0:
        return np.zeros((n_frames, 0))
    lo, span = limits[:, 0], limits[:, 1] - limits[:, 0]
    # Knots alternate between the low band [0, (1 - s) / 2] and the high band [(1 + s) / 2, 1]
    # of each joint's range, so every move covers at least the share s of the range.
    band = (1.0 - cfg.joint_min_sweep) / 2
    frac = rng.uniform(0.0, band, size=(cfg.joint_knots, len(limits)))
    high = (np.arange(cfg.joint_knots)[:, None] % 2 == 1) ^ (rng.random(len(limits)) < 0.5)
    knots = lo + np.where(high, 1.0 - frac, frac) * span
    return smooth_knots(knots, n_frames)


def object_placement(cfg: TrajectoryConfig, rng: np.random.Generator) -> np.ndarray:
    """(4, 4) ``world_from_object``: a random yaw and a small offset on the support plane z = 0."""
    yaw = rng.uniform(0.0, 2 * np.pi)
    xy = rng.uniform(-cfg.placement_offset, cfg.placement_offset, size=2)
    return make_pose(Rotation.from_euler("z", yaw).as_matrix(), np.array([xy[0], xy[1], 0.0]))


def camera_trajectory(
    world_from_object: np.ndarray,
    centre_world: np.ndarray,
    radius: float,
    half_fov: float,
    n_frames: int,
    cfg: TrajectoryConfig,
    rng: np.random.Generator,
    distance_m: tuple[float, float] | None = None,
) -> np.ndarray:
    """(T, 4, 4) ``world_from_camera`` orbiting the object and looking at it.

    Args:
        world_from_object: the object's placement (its +y is the front the azimuth is taken from).
        centre_world: (3,) metres, the centre of the object's bounding box over the video.
        radius: metres, the radius of the object's bounding sphere.
        half_fov: radians, half the smaller field of view of the camera.
        n_frames: T.
        cfg: ranges.
        rng: the video's generator.
        distance_m: an absolute range of the start distance, metres, instead of one relative
            to the object's size (a hand-held camera's 0.3-0.7 m).
    """
    front_yaw = np.arctan2(world_from_object[1, 1], world_from_object[0, 1])
    az0 = front_yaw + np.deg2rad(rng.uniform(*cfg.azimuth_deg))
    orbit = np.deg2rad(rng.uniform(*cfg.orbit_deg)) * rng.choice([-1.0, 1.0])
    el0 = np.deg2rad(rng.uniform(*cfg.elevation_deg))
    el1 = el0 + np.deg2rad(rng.uniform(-cfg.elevation_jitter_deg, cfg.elevation_jitter_deg))
    el_lo, el_hi = np.deg2rad(cfg.elevation_deg[0]), np.deg2rad(cfg.elevation_deg[1])
    el1 = float(np.clip(el1, el_lo, el_hi))
    d0 = radius / np.sin(half_fov) * rng.uniform(*cfg.distance_factor)
    if distance_m is not None:  # an absolute range (a hand-held camera), drawn all the same
        d0 = rng.uniform(*distance_m)
    d1 = d0 * (1 + rng.uniform(-cfg.distance_jitter, cfg.distance_jitter))
    aim0 = rng.uniform(-1, 1, 3) * cfg.target_jitter * radius
    aim1 = rng.uniform(-1, 1, 3) * cfg.target_jitter * radius
    params = smooth_knots(
        np.array([[az0, el0, d0, *aim0], [az0 + orbit, el1, d1, *aim1]]), n_frames
    )
    poses = np.empty((n_frames, 4, 4))
    for t, (az, el, dist, ax, ay, az_) in enumerate(params):
        target = centre_world + np.array([ax, ay, az_])
        eye = target + dist * np.array(
            [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]
        )
        poses[t] = look_at(eye, target)
    return poses


@dataclass(frozen=True)
class RobotMotionConfig:
    """How a robot arm moves: random reaching motions and single-joint sweeps.

    Attributes:
        sweep_share: probability that a segment sweeps one joint (the others hold still)
            instead of reaching a random configuration with all joints.
        limit_margin: share of each joint's range kept clear of its limits.
        velocity_share: peak joint speed as a share of the URDF velocity limit.
        default_velocity: rad/s or m/s for a joint whose URDF gives no limit.
        pause_frames: frames held still between segments (at most).
    """

    sweep_share: float = 0.35
    limit_margin: float = 0.1
    velocity_share: float = 0.4
    default_velocity: float = 1.0
    pause_frames: int = 5


def robot_trajectory(
    limits: np.ndarray,
    velocity: np.ndarray,
    n_frames: int,
    fps: float,
    cfg: RobotMotionConfig,
    rng: np.random.Generator,
) -> np.ndarray:
    """(T, J) joint states of a robot at work, within joint and velocity limits.

    Segments ease between configurations (quintic smoothstep, whose peak speed is 15/8 of the
    mean); each lasts long enough that no joint exceeds ``velocity_share`` of its limit.

    Args:
        limits: (J, 2) lower and upper limits.
        velocity: (J,) URDF velocity limits (NaN where none is given).
        n_frames: T.
        fps: frames per second.
        cfg: the motion mix.
        rng: the video's generator.
    """
    lo, hi = limits[:, 0], limits[:, 1]
    margin = cfg.limit_margin * (hi - lo)
    lo, hi = lo + margin, hi - margin
    vmax = np.where(np.isfinite(velocity), velocity, cfg.default_velocity) * cfg.velocity_share
    q = rng.uniform(lo, hi)
    out = [q]
    while len(out) < n_frames:
        target = q.copy()
        if rng.random() < cfg.sweep_share:
            j = rng.integers(len(q))
            target[j] = lo[j] if q[j] - lo[j] > hi[j] - q[j] else hi[j]  # sweep to the far side
        else:
            target = rng.uniform(lo, hi)
        duration = float(np.max(15 / 8 * np.abs(target - q) / vmax))  # seconds
        steps = max(2, int(np.ceil(duration * fps)) + 1)
        segment = smooth_knots(np.stack([q, target]), steps)[1:]
        out.extend(segment)
        out.extend([target] * int(rng.integers(0, cfg.pause_frames + 1)))
        q = target
    return np.asarray(out[:n_frames])


def tripod_camera_trajectory(
    target: np.ndarray,
    distance_m: tuple[float, float],
    elevation_deg: tuple[float, float],
    azimuth_deg: tuple[float, float],
    jitter_m: float,
    n_frames: int,
    rng: np.random.Generator,
) -> np.ndarray:
    """(T, 4, 4) ``world_from_camera`` of a camera on a tripod, with small smooth jitter.

    Args:
        target: (3,) the point the camera looks at, world frame.
        distance_m, elevation_deg, azimuth_deg: ranges the fixed placement is drawn from
            (azimuth in the world frame, degrees).
        jitter_m: amplitude of the eye's and aim's smooth wobble, metres.
        n_frames: T.
        rng: the video's generator.
    """
    dist = rng.uniform(*distance_m)
    el, az = np.deg2rad(rng.uniform(*elevation_deg)), np.deg2rad(rng.uniform(*azimuth_deg))
    eye0 = target + dist * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    wobble = smooth_knots(rng.uniform(-jitter_m, jitter_m, size=(4, 6)), n_frames)
    poses = np.empty((n_frames, 4, 4))
    for t in range(n_frames):
        poses[t] = look_at(eye0 + wobble[t, :3], target + wobble[t, 3:])
    return poses


def handheld_jitter(poses: np.ndarray, jitter_m: float, jitter_deg: float, rng) -> np.ndarray:
    """A hand's tremor on a smooth camera path: small smooth random offsets of position and
    orientation (a few knots per second of video), applied in the camera frame."""
    n = len(poses)
    knots = max(4, n // 5)
    shift = smooth_knots(rng.uniform(-jitter_m, jitter_m, size=(knots, 3)), n)
    tilt = smooth_knots(np.deg2rad(rng.uniform(-jitter_deg, jitter_deg, size=(knots, 3))), n)
    out = poses.copy()
    for t in range(n):
        delta = make_pose(Rotation.from_rotvec(tilt[t]).as_matrix(), shift[t])
        out[t] = poses[t] @ delta
    return out
