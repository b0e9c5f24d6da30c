"""The support plane is dropped only where it is one (below the object, outside its boxes);
the refinement never ends above the energy it started from; the root-motion and joint-motion
priors hold a part whose geometry cannot place it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from geometry.rigid import apply
from ppf_tracker.kinematics import Joint, joint_constraints
from ppf_tracker.lie import so3_exp, so3_log
from ppf_tracker.refine import (
    PartModel,
    RefineConfig,
    _add_joint_motion,
    _apply_increment,
    refine_poses,
    sigma_weights,
)
from ppf_tracker.support import find_support, fit_plane, levelled


def _box_on_floor(rng: np.random.Generator, tilt: np.ndarray):
    """A 20 cm box standing on a floor, seen from 1 m: (N, 3) points, is-floor flags, pose."""
    box = rng.uniform(-0.1, 0.1, (1500, 3))
    face = rng.integers(0, 3, len(box))
    box[np.arange(len(box)), face] = np.sign(box[np.arange(len(box)), face]) * 0.1
    floor = np.column_stack([rng.uniform(-0.4, 0.4, (500, 2)), np.full(500, -0.1)])
    pose = np.eye(4)
    pose[:3, :3] = so3_exp(tilt)
    pose[:3, 3] = [0, 0, 1.0]
    points = np.vstack([box, floor]) @ pose[:3, :3].T + pose[:3, 3]
    return points, np.r_[np.zeros(len(box), bool), np.ones(len(floor), bool)], pose


def test_the_plane_fit_finds_the_plane_and_repeats_itself() -> None:
    rng = np.random.default_rng(1)
    normal = np.array([0.2, -0.3, 0.93])
    normal /= np.linalg.norm(normal)
    u = np.cross(normal, [1.0, 0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    on = rng.uniform(-0.5, 0.5, (600, 2)) @ np.stack([u, v]) + 0.4 * normal
    on += rng.normal(0, 0.002, on.shape) * normal
    points = np.vstack([on, rng.uniform(-0.5, 0.5, (400, 3))])
    got, offset, inliers = fit_plane(points, 0.008, 100)
    assert abs(abs(got @ normal) - 1) < 1e-4 and abs(abs(offset) - 0.4) < 2e-3
    assert inliers[:600].mean() > 0.99 and inliers[600:].mean() < 0.05
    again = fit_plane(points, 0.008, 100)
    assert np.array_equal(again[0], got) and again[1] == offset
    assert np.array_equal(again[2], inliers)


def test_the_floor_is_dropped_and_the_object_kept() -> None:
    rng = np.random.default_rng(0)
    points, is_floor, pose = _box_on_floor(rng, np.array([1.9, 0.2, 0.3]))
    support = find_support(points, pose[None], np.full((1, 3), 0.2))
    drop = support.on_plane
    assert drop[is_floor].mean() > 0.95
    # the box's bottom face touches the floor; nothing else of the box goes
    box_bottom = np.abs((points - pose[:3, 3]) @ pose[:3, 2] + 0.1) < 0.01
    assert not drop[~is_floor & ~box_bottom].any()


def test_no_support_when_the_plane_is_a_part_face_or_above_the_object() -> None:
    rng = np.random.default_rng(1)
    points, is_floor, pose = _box_on_floor(rng, np.array([1.9, 0.2, 0.3]))
    box = points[~is_floor]
    assert find_support(box, pose[None], np.full((1, 3), 0.2)) is None
    # a plane standing on its side (the box's up axis lies in it) is no support
    sideways = pose.copy()
    sideways[:3, :3] = pose[:3, :3] @ so3_exp(np.array([np.pi / 2, 0, 0]))
    assert find_support(points, sideways[None], np.full((1, 3), 0.2)) is None


def _cylinder(rng: np.random.Generator) -> np.ndarray:
    """Points on a cylinder about the part's z axis: its turn about z cannot be observed."""
    phi = rng.uniform(0, 2 * np.pi, 800)
    return np.column_stack([0.08 * np.cos(phi), 0.08 * np.sin(phi), rng.uniform(-0.1, 0.1, 800)])


def test_refinement_never_ends_above_its_starting_energy() -> None:
    rng = np.random.default_rng(2)
    model = PartModel.from_points(rng.uniform(-0.1, 0.1, (300, 3)))
    truth = np.eye(4)
    truth[:3, 3] = [0, 0, 0.8]
    observed = [model.points @ truth[:3, :3].T + truth[:3, 3]]
    far = truth.copy()
    far[:3, :3] = so3_exp(np.array([0, 0, 1.2]))  # a vote 70 degrees off
    cfg = RefineConfig(iterations=6, vote_sigma_deg=0.5, vote_sigma_m=0.001, vote_cauchy=1e6)
    none = RefineConfig(iterations=0, vote_sigma_deg=0.5, vote_sigma_m=0.001, vote_cauchy=1e6)
    for start in (truth, far):
        begin, e0 = refine_poses(far[None], [model], observed, [], none, start[None], True)
        assert np.allclose(begin, start[None])
        _, end_energy = refine_poses(far[None], [model], observed, [], cfg, start[None], True)
        assert end_energy <= e0


def test_the_motion_prior_holds_an_unobservable_turn() -> None:
    rng = np.random.default_rng(3)
    model = PartModel.from_points(_cylinder(rng))
    previous = np.eye(4)
    previous[:3, 3] = [0, 0, 1.0]
    observed = [model.points + previous[:3, 3]]
    vote = previous.copy()
    vote[:3, :3] = so3_exp(np.array([0, 0, 0.07]))  # the vote turns it about its own axis
    cfg = RefineConfig(iterations=6, vote_cauchy=1e6)
    free = refine_poses(vote[None], [model], observed, [], cfg, previous[None])
    held = refine_poses(
        vote[None],
        [model],
        observed,
        [],
        cfg,
        previous[None],
        previous=previous[None],
        motion_weights=sigma_weights(0.2, 0.002)[None],
    )

    def turn(p: np.ndarray) -> float:
        return float(np.degrees(np.arccos(np.clip(p[0, 0, 0], -1, 1))))

    assert turn(free) > 2.0 and turn(held) < 0.5 * turn(free)


def test_dataset_settings_apply_on_top_of_a_variant() -> None:
    from ppf_tracker.settings import TrackerConfig

    ablation = TrackerConfig().with_keyframes(mode="none")
    robot = ablation.for_dataset("robotarm_videos")
    assert robot.remove_support and robot.refine.root_motion_deg_per_s == 3.0
    assert robot.level_root == "every" and ablation.for_dataset("reart_videos").level_root == "off"
    assert robot.keyframes.mode == "none" and robot.keyframes.distance == "points"
    assert ablation.for_dataset("reart_videos").keyframes.distance == "surface"
    assert robot.keyframes.min_interval_s == 0.0
    assert ablation.for_dataset("reart_videos").keyframes.min_interval_s == pytest.approx(1 / 3)
    pm = ablation.for_dataset("pm_videos")
    assert pm.keyframes == ablation.keyframes
    for dataset in ("pm_videos", "reart_videos", "robotarm_videos"):  # the default, everywhere
        assert ablation.for_dataset(dataset).refine.geo_sigma_spacing == 1.0
    assert ablation.for_dataset("reart_videos").refine.root_motion_deg_per_s == 30.0
    assert ablation.for_dataset("reart_videos").refine.kin_sigma_m == 0.004
    assert robot.refine.kin_sigma_m == 0.004 and ablation.refine.kin_sigma_m == 0.01
    assert robot.velocity == 0.85 and ablation.for_dataset("pm_videos").velocity == 0.5


def test_levelling_removes_the_tilt_and_keeps_the_turn_and_position() -> None:
    rng = np.random.default_rng(4)
    points, _, pose = _box_on_floor(rng, np.array([1.9, 0.2, 0.3]))
    support = find_support(points, pose[None], np.full((1, 3), 0.2))
    assert abs(support.normal @ pose[:3, 2] - 1) < 1e-5  # the floor's normal is the box's up
    tilted = pose.copy()
    tilt = so3_exp(np.array([0.03, -0.04, 0.0]))  # 2.9 degrees about the box's own x and y
    tilted[:3, :3] = pose[:3, :3] @ tilt @ so3_exp(np.array([0.0, 0.0, 0.05]))  # and a turn
    level = levelled(tilted, support.normal)
    assert np.allclose(level[:3, 2], support.normal) and np.allclose(level[:3, 3], pose[:3, 3])
    between = pose[:3, :3].T @ level[:3, :3]  # only the turn about the up axis is left
    assert np.allclose(between[:, 2], [0, 0, 1], atol=1e-6)
    assert abs(np.arctan2(between[1, 0], between[0, 0]) - 0.05) < 5e-3
    assert np.allclose(levelled(pose, support.normal), pose, atol=1e-5)


def _arm_with_a_round_link(rng: np.random.Generator):
    """An observable base box and, on top of it, a cylinder turning about the joint's z axis:
    part models, their true camera poses and the joint constraint."""
    base = rng.uniform(-1, 1, (600, 3)) * [0.1, 0.06, 0.04]
    truth = np.tile(np.eye(4), (2, 1, 1))
    truth[:, :3, 3] = [0, 0, 1.0]
    truth[1, :3, 3] += [0, 0, 0.14]  # the cylinder's centre, 10 cm above the base's top
    joint = Joint("revolute", 0, 1, np.array([0.0, 0, 1]), np.array([0.0, 0, 0.04]))
    return [base, _cylinder(rng)], truth, joint_constraints([joint], truth)


def test_the_joint_motion_prior_holds_a_turn_about_the_joint() -> None:
    rng = np.random.default_rng(4)
    models, truth, constraints = _arm_with_a_round_link(rng)
    observed = [apply(truth[k], m) for k, m in enumerate(models)]
    votes = truth.copy()
    votes[1, :3, :3] = so3_exp(np.array([0, 0, 0.07]))  # the link's vote turns it about the joint
    cfg = RefineConfig(iterations=6, vote_cauchy=1e6, root_motion_deg_per_s=None)
    parts = [PartModel.from_points(m) for m in models]
    args = (votes, parts, observed, constraints, cfg, truth)
    free = refine_poses(*args, previous=truth)
    weight = 1 / np.deg2rad(0.2) ** 2
    held = refine_poses(*args, previous=truth, joint_reference=truth, joint_motion_weight=weight)

    def turn(p: np.ndarray) -> float:  # the link's turn relative to the base, degrees
        return float(np.degrees(np.linalg.norm(so3_log(p[0, :3, :3].T @ p[1, :3, :3]))))

    assert turn(free) > 2.0 and turn(held) < 0.5 * turn(free)
    # a prior that is off changes nothing
    off = refine_poses(*args, previous=truth, joint_reference=truth, joint_motion_weight=0.0)
    assert np.array_equal(off, free)
    # nor does it without the kinematic term (the no-kin ablation drops every joint term)
    no_kin = (votes, parts, observed, constraints, replace(cfg, use_kinematics=False), truth)
    assert np.array_equal(
        refine_poses(*no_kin, previous=truth, joint_reference=truth, joint_motion_weight=weight),
        refine_poses(*no_kin, previous=truth),
    )


def test_the_joint_motion_prior_s_gradient_is_its_energy_s() -> None:
    rng = np.random.default_rng(5)
    _, truth, constraints = _arm_with_a_round_link(rng)
    poses = truth.copy()
    poses[1, :3, :3] = so3_exp(np.array([0.01, -0.02, 0.3]))
    poses[0, :3, :3] = so3_exp(np.array([0.05, 0.02, -0.1]))

    def energy(p: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        h, g = np.zeros((12, 12)), np.zeros(12)
        return _add_joint_motion(h, g, constraints, p, truth, 2.0), h, g

    e0, h, g = energy(poses)
    assert e0 == pytest.approx(
        2.0 * np.linalg.norm(so3_log(poses[0, :3, :3].T @ poses[1, :3, :3])) ** 2
    )
    step = 1e-6
    numeric = np.zeros(12)
    for i in range(12):
        delta = np.zeros(12)
        delta[i] = step
        numeric[i] = (energy(_apply_increment(poses, delta))[0] - e0) / step
    # E = w |r|^2, so dE/d(delta) = 2 w J^T r = 2 g (first order in r: 0.3 rad here)
    assert np.allclose(numeric, 2 * g, atol=0.05 * np.abs(numeric).max())
    assert np.allclose(numeric[[3, 4, 5, 9, 10, 11]], 0.0, atol=1e-4)  # no translation in it


def test_the_geometric_scale_follows_a_sparse_observation_and_keeps_its_floor() -> None:
    """``geo_sigma_spacing``: a part seen at 2 cm spacing gets a 2 cm scale, one seen at 1 mm
    keeps ``geo_sigma_m``; off, every part has ``geo_sigma_m``; a part without points too."""
    from scipy.spatial import cKDTree

    from ppf_tracker.refine import RefineConfig, geo_sigmas

    grid = np.stack(np.meshgrid(np.arange(10), np.arange(10), [0.0]), -1).reshape(-1, 3)
    observed = [0.02 * grid, 0.001 * grid, np.zeros((0, 3))]
    trees = [cKDTree(o) if len(o) else None for o in observed]
    on = RefineConfig(geo_sigma_spacing=1.0)
    assert geo_sigmas(observed, trees, on) == pytest.approx([0.02, on.geo_sigma_m, on.geo_sigma_m])
    off = RefineConfig(geo_sigma_spacing=None)
    assert geo_sigmas(observed, trees, off) == pytest.approx([off.geo_sigma_m] * 3)


def test_settings_by_dotted_name_take_every_field_and_refuse_the_wrong_kind() -> None:
    """``TrackerConfig.with_settings``: every field set to its own value (a tuple as a list,
    as JSON gives it) leaves the config as it was; a choice outside a Literal is refused."""
    import dataclasses

    from ppf_tracker.settings import TrackerConfig

    base = TrackerConfig()

    def names(cfg, prefix=""):
        for f in dataclasses.fields(cfg):
            value = getattr(cfg, f.name)
            if dataclasses.is_dataclass(value):
                yield from names(value, f"{prefix}{f.name}.")
            else:
                yield f"{prefix}{f.name}", list(value) if isinstance(value, tuple) else value

    every = dict(names(base))
    assert "refine.joint_motion_reference" in every and "keyframes.mode" in every
    assert base.with_settings(every) == base
    changed = base.with_settings({"refine.iterations": 2, "sliding_keyframes": None})
    assert changed.refine.iterations == 2 and changed.sliding_keyframes is None
    with pytest.raises(ValueError, match="level_root takes one of"):
        base.with_settings({"level_root": "sometimes"})
    with pytest.raises(ValueError, match="takes a whole number"):
        base.with_settings({"refine.iterations": 2.5})
    for value in (float("nan"), float("inf")):  # what json.loads makes of NaN and Infinity
        with pytest.raises(ValueError, match="velocity takes a finite number"):
            base.with_settings({"velocity": value})
