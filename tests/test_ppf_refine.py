"""Kinematic refinement lowers its energy and pulls joint points together; part models fuse and
thin; the keyframe rule; the slide limit; drawer fronts placed on their points."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from geometry.rigid import apply
from ppf_tracker.keyframes import (
    KeyframeConfig,
    grown_spacing,
    is_new_keyframe,
    keyframe_energy,
    needs_energy,
    sample_spacing,
)
from ppf_tracker.kinematics import (
    AXIS_SPAN_M,
    Joint,
    constraint_residuals,
    joint_constraints,
    limit_slides,
    place_slide_fronts,
)
from ppf_tracker.lie import se3_exp, so3_exp, so3_log
from ppf_tracker.refine import (
    PartModel,
    RefineConfig,
    fuse_model,
    point_normal_equations,
    refine_poses,
    refinement_energy,
    thin_model,
)


def _laptop(open_rad: float):
    """Base and lid plates (part frames at their centres) and their true camera poses."""
    rng = np.random.default_rng(0)
    base = rng.uniform(-1, 1, (400, 3)) * [0.15, 0.11, 0.008]
    lid = rng.uniform(-1, 1, (400, 3)) * [0.15, 0.11, 0.004]
    cam_from_obj = np.eye(4)
    cam_from_obj[:3, :3] = so3_exp(np.array([2.2, 0.3, 0.1]))
    cam_from_obj[:3, 3] = [0.02, -0.03, 0.7]
    hinge = np.array([0.0, -0.11, 0.008])  # in the base frame, axis along x
    lid_rest = np.eye(4)
    lid_rest[:3, 3] = [0, 0, 0.012]
    swing = np.eye(4)
    swing[:3, :3] = so3_exp(np.array([open_rad, 0, 0]))
    to_hinge, back = np.eye(4), np.eye(4)
    to_hinge[:3, 3], back[:3, 3] = -hinge, hinge
    poses = np.stack([cam_from_obj, cam_from_obj @ back @ swing @ to_hinge @ lid_rest])
    joint = Joint("revolute", 0, 1, np.array([1.0, 0, 0]), hinge)
    return [base, lid], poses, joint


def _perturbed(poses, rng, deg=3.0, m=0.01):
    out = []
    for p in poses:
        w = rng.normal(size=3)
        v = rng.normal(size=3)
        xi = np.concatenate([w / np.linalg.norm(w) * np.deg2rad(deg), v / np.linalg.norm(v) * m])
        out.append(se3_exp(xi) @ p)
    return np.stack(out)


def test_joint_constraints_vanish_for_consistent_poses_and_move_with_the_joint() -> None:
    models, poses, joint = _laptop(0.8)
    constraints = joint_constraints([joint], poses)
    np.testing.assert_allclose(constraint_residuals(constraints[0], poses), 0, atol=1e-12)
    # turning the lid about its hinge keeps the constraint satisfied
    _, opened, _ = _laptop(1.3)
    np.testing.assert_allclose(constraint_residuals(constraints[0], opened), 0, atol=1e-12)
    # sliding it does not
    shifted = opened.copy()
    shifted[1, :3, 3] += [0, 0.02, 0]
    assert np.abs(constraint_residuals(constraints[0], shifted)).max() > 0.01


def test_a_part_that_slides_and_turns_is_one_constraint_free_in_both() -> None:
    """slider+: a slide along y, then a turn about the z axis through (0.02, 0, 0)."""
    _, poses, _ = _laptop(0.0)
    slide = Joint("prismatic", 0, 1, np.array([0.0, 1.0, 0.0]), np.zeros(3))
    turn = Joint("revolute", 0, 1, np.array([0.0, 0.0, 1.0]), np.array([0.02, 0.0, 0.0]))
    (constraint,) = joint_constraints([slide, turn], poses)

    def moved(q_s: float, q_t: float, axis=(0.0, 0.0, 1.0)) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = so3_exp(np.asarray(axis) * q_t)
        m[:3, 3] = [0.02, 0, 0] - m[:3, :3] @ [0.02, 0, 0]
        m[1, 3] += q_s
        out = poses.copy()
        out[1] = poses[0] @ m @ np.linalg.inv(poses[0]) @ poses[1]
        return out

    for q_s, q_t in ((0.0, 0.0), (0.05, 0.0), (0.0, 1.2), (-0.03, -2.0)):
        np.testing.assert_allclose(constraint_residuals(constraint, moved(q_s, q_t)), 0, atol=1e-12)
    # turning about another axis, or moving off the slide, breaks it; a small tilt of the turn
    # axis towards the slide (perpendicular to it here) is charged to first order
    tilted = constraint_residuals(constraint, moved(0.0, 0.05, (1.0, 0, 0)))
    assert np.linalg.norm(tilted, axis=1).max() > 0.8 * 0.05 * AXIS_SPAN_M
    off = moved(0.02, 0.3)
    off[1, :3, 3] += poses[0, :3, :3] @ [0.0, 0.0, 0.02]
    assert np.linalg.norm(constraint_residuals(constraint, off), axis=1).max() > 0.01


def test_refinement_lowers_the_energy_and_pulls_joint_points_together() -> None:
    models, truth, joint = _laptop(1.0)
    constraints = joint_constraints([joint], truth)
    rng = np.random.default_rng(3)
    observed = [apply(truth[k], m) + rng.normal(0, 0.001, m.shape) for k, m in enumerate(models)]
    part_models = [PartModel.from_points(m) for m in models]
    votes = _perturbed(truth, rng)
    # nearest-neighbour correspondences converge slowly: the tracker starts the refinement from
    # an ICP alignment; from the raw votes it takes more iterations than the default. The
    # plates' 400 points lie about 1 cm apart, so the scale from the spacing would weigh their
    # 1 mm noise as 1 cm; the fixed 4 mm scale tests what the geometry alone can pin down.
    cfg = RefineConfig(iterations=30, geo_sigma_spacing=None)
    refined = refine_poses(votes, part_models, observed, constraints, cfg)
    e0 = refinement_energy(votes, votes, part_models, observed, constraints, cfg)
    e1 = refinement_energy(refined, votes, part_models, observed, constraints, cfg)
    assert e1 < 0.2 * e0
    before = np.abs(constraint_residuals(constraints[0], votes)).max()
    after = np.abs(constraint_residuals(constraints[0], refined)).max()
    assert after < 0.3 * before
    for k in range(2):
        rot = np.rad2deg(np.linalg.norm(so3_log(refined[k, :3, :3].T @ truth[k, :3, :3])))
        assert rot < 1.0  # from 3 degrees
        # Along the plate's normal the geometry decides (from 1 cm to a few mm); sliding in the
        # plate's plane is left to the vote, which the test perturbed by 1 cm.
        err = refined[k, :3, 3] - truth[k, :3, 3]
        assert abs(err @ truth[k, :3, 2]) < 0.003
        assert np.linalg.norm(err) < np.linalg.norm(votes[k, :3, 3] - truth[k, :3, 3])


def test_without_kinematics_the_joint_term_is_ignored() -> None:
    models, truth, joint = _laptop(1.0)
    constraints = joint_constraints([joint], truth)
    part_models = [PartModel.from_points(m) for m in models]
    observed = [np.zeros((0, 3)), np.zeros((0, 3))]  # nothing seen: only the vote term is left
    votes = _perturbed(truth, np.random.default_rng(4))
    refined = refine_poses(
        votes, part_models, observed, constraints, RefineConfig(use_kinematics=False)
    )
    np.testing.assert_allclose(refined, votes, atol=1e-9)
    pulled = refine_poses(votes, part_models, observed, constraints, RefineConfig())
    assert (
        np.abs(constraint_residuals(constraints[0], pulled)).max()
        < np.abs(constraint_residuals(constraints[0], votes)).max()
    )


def test_keyframe_energy_and_policies() -> None:
    rng = np.random.default_rng(5)
    cloud = rng.uniform(-0.1, 0.1, (300, 3))
    assert keyframe_energy(cloud, cloud) == 0.0
    near = keyframe_energy(cloud + [0.001, 0, 0], cloud)
    far = keyframe_energy(cloud + [0.02, 0, 0], cloud)
    assert 0 < near < 0.01 < far  # metres; phi = 0.01 separates them
    assert keyframe_energy(np.zeros((0, 3)), cloud) == float("inf")
    dyn = KeyframeConfig()
    assert is_new_keyframe(dyn, 3, near) and not is_new_keyframe(dyn, 3, far)
    fixed = KeyframeConfig(mode="fixed", interval=15)
    assert [is_new_keyframe(fixed, n, 0.0) for n in (1, 14, 15)] == [False, False, True]
    assert is_new_keyframe(KeyframeConfig(mode="none"), 1, far)
    # dynamic keyframes at least a third of a second apart (the default), at 15 frames/s
    spaced = KeyframeConfig(min_interval_s=1 / 3)
    times = [(t - 1) / 15 - (t0 - 1) / 15 for t0 in (1, 3, 7) for t in (t0 + 4, t0 + 5)]
    assert [is_new_keyframe(spaced, 5, near, s) for s in times] == [False, True] * 3
    assert not is_new_keyframe(spaced, 9, far, 1.0)
    assert is_new_keyframe(spaced, 1, near)  # no timestamps: no minimum
    assert [needs_energy(spaced, s) for s in (0.3, 0.4)] == [False, True]
    assert is_new_keyframe(KeyframeConfig(min_interval_s=0.0), 1, near, 0.0)  # the paper's rule
    assert not needs_energy(fixed, 1.0)


def test_the_surface_energy_takes_a_sparse_model_on_its_surface_and_not_off_it() -> None:
    """A model sampled 3 cm apart (a drawer's first model) and a dense observation of the same
    plate: to the nearest sample the energy is over 1 cm even with the observation on the
    plate; to the sampled surface it is under 1 cm there and over it 5 cm in front (an offset
    within the spacing is not seen: the tolerance is the model's own sampling)."""
    grid = np.arange(-0.21, 0.2101, 0.03)
    model = np.stack(np.meshgrid(grid, grid, [0.0]), -1).reshape(-1, 3)
    spacing = sample_spacing(model)
    brute = np.sort(np.linalg.norm(model[:, None] - model[None], axis=-1), axis=1)[:, 1]
    np.testing.assert_allclose(spacing, brute)
    np.testing.assert_allclose(spacing, 0.03)
    assert sample_spacing(model[:1]).tolist() == [0.0]
    rng = np.random.default_rng(2)
    on_plate = rng.uniform(-0.18, 0.18, (500, 3)) * [1, 1, 0]
    in_front = on_plate + [0, 0, 0.05]
    assert keyframe_energy(model, on_plate) > 0.01  # the paper's rule read literally
    assert keyframe_energy(model, on_plate, spacing=spacing) < 0.01
    assert keyframe_energy(model, in_front, spacing=spacing) > 0.01
    fine = np.arange(-0.1, 0.1001, 0.002)  # a dense model: its spacing is all that changes
    dense = np.stack(np.meshgrid(fine, fine, [0.0]), -1).reshape(-1, 3)
    off = rng.uniform(-0.09, 0.09, (500, 3)) * [1, 1, 0] + [0, 0, 0.02]
    literal = keyframe_energy(dense, off)
    surface = keyframe_energy(dense, off, spacing=sample_spacing(dense))
    assert literal >= 0.02  # every distance and the largest one less the 2 mm spacing:
    np.testing.assert_allclose(surface, literal - 0.002 * (1 + 1 / len(off)), atol=1e-9)


def test_a_grown_model_s_spacing_is_its_spacing_searched_whole() -> None:
    """The spacing kept through a fusion equals the one computed afresh, with points added
    near old ones, far from them, and on top of one (a repeated point has spacing 0)."""
    rng = np.random.default_rng(8)
    old = rng.uniform(-0.1, 0.1, (400, 3))
    for added in (
        old[:50] + rng.normal(0, 0.001, (50, 3)),  # near old points: their spacing shrinks
        rng.uniform(0.2, 0.3, (30, 3)),  # far away
        np.concatenate([old[:1], rng.uniform(-0.1, 0.1, (5, 3))]),  # one repeated point
        np.zeros((0, 3)),
    ):
        points = np.concatenate([old, added])
        grown = grown_spacing(sample_spacing(old), points, cKDTree(points))
        np.testing.assert_array_equal(grown, sample_spacing(points))
    assert grown_spacing(np.zeros(1), old[:3], cKDTree(old[:3])).tolist() == (
        sample_spacing(old[:3]).tolist()
    )


def test_fusing_adds_only_uncovered_surface_and_keeps_the_old_points() -> None:
    rng = np.random.default_rng(3)
    plate = rng.uniform(-1, 1, (600, 3)) * [0.1, 0.1, 0.0]
    left, right = plate[plate[:, 0] < 0.02], plate[plate[:, 0] > -0.02]  # overlap 4 cm wide
    model = PartModel.from_points(left)
    fused = fuse_model(model, right, 2.0, 4000, rng)
    np.testing.assert_array_equal(fused.points[: len(left)], left)
    added = fused.points[len(left) :]
    assert len(added) and (added[:, 0] > 0.0).all()  # nothing from the covered overlap...
    assert (added[:, 0] > 0.03).mean() > 0.9  # ...which is close to all of right's new side
    assert fuse_model(fused, right, 2.0, 4000, rng) is fused  # nothing new the second time
    capped = fuse_model(model, right, 2.0, len(left) + 10, rng)
    assert len(capped.points) == len(left) + 10
    empty = PartModel.from_points(np.zeros((0, 3)))
    assert len(fuse_model(empty, right, 2.0, 50, rng).points) == 50


def test_thinning_keeps_an_even_subset() -> None:
    model = PartModel.from_points(np.arange(3000, dtype=float).reshape(1000, 3))
    thin = thin_model(model, 300)
    assert len(thin.points) <= 300 and len(thin.points) >= 250
    np.testing.assert_array_equal(thin.points, model.points[:: -(-1000 // 300)])
    assert thin_model(model, 1000) is model


def test_point_normal_equations_match_the_jacobian_by_finite_differences() -> None:
    """The closed-form (h, g) against a Jacobian of the increment's point motion
    ``y -> pivot + exp(omega) (y - pivot) + v`` taken by central differences."""
    rng = np.random.default_rng(4)
    y, pivot = rng.normal(size=(50, 3)) * 0.2, rng.normal(size=3) * 0.2
    w, r = rng.uniform(0.1, 1.0, 50), rng.normal(size=(50, 3)) * 0.01

    def moved(delta: np.ndarray) -> np.ndarray:
        return pivot + (y - pivot) @ so3_exp(delta[:3]).T + delta[3:]

    eps = 1e-6
    jac = np.stack(
        [(moved(e * eps) - moved(-e * eps)) / (2 * eps) for e in np.eye(6)], -1
    )  # (50, 3, 6)
    h, g = point_normal_equations(y, pivot, w, r)
    np.testing.assert_allclose(h, np.einsum("n,nij,nik->jk", w, jac, jac), atol=1e-8)
    np.testing.assert_allclose(g, np.einsum("n,nij,ni->j", w, jac, r), atol=1e-10)


def _cabinet(slide_m: float, knob_m: float = 0.0) -> np.ndarray:
    """(4, 4, 4) camera poses of a turned cabinet, a drawer slid out ``slide_m`` along the
    cabinet's x axis, a knob on the drawer (``knob_m`` along its own x) and a door hinged on
    the cabinet (not slid)."""
    cabinet = se3_exp(np.array([0.4, -0.3, 0.2, 0.05, -0.02, 0.8]))
    drawer = cabinet @ se3_exp(np.array([0, 0, 0, slide_m, 0, 0.1]))
    knob = drawer @ se3_exp(np.array([0, 0, 0, knob_m, 0, 0.02]))
    door = cabinet @ se3_exp(np.array([0, 0, 0.3, 0, 0.2, 0]))
    return np.stack([cabinet, drawer, knob, door])


_CABINET_JOINTS = [
    Joint("prismatic", 0, 1, np.array([1.0, 0, 0]), np.zeros(3)),
    Joint("prismatic", 1, 2, np.array([1.0, 0, 0]), np.zeros(3)),
    Joint("revolute", 0, 3, np.array([0, 0, 1.0]), np.zeros(3)),
]


def test_a_slide_within_the_limit_is_kept() -> None:
    before, now = _cabinet(0.10), _cabinet(0.115)
    now[3] = now[3] @ se3_exp(np.array([0, 0, 1.0, 0, 0, 0]))  # the door turns a radian
    out, held = limit_slides(before, now, _CABINET_JOINTS, 0.02)
    assert held == []
    np.testing.assert_array_equal(out, now)


def test_a_slide_past_the_limit_is_held_to_it_with_its_descendants() -> None:
    """A drawer that jumped 5 cm (and turned 6 degrees) in its cabinet is moved back along its
    own motion to 2 cm; the knob on it keeps its place on the drawer; the cabinet and the door
    do not move."""
    before, now = _cabinet(0.10, 0.03), _cabinet(0.15, 0.03)
    now[1:3] = now[1] @ se3_exp(np.array([0.1, 0, 0, 0, 0, 0])) @ np.linalg.inv(now[1]) @ now[1:3]
    out, held = limit_slides(before, now, _CABINET_JOINTS, 0.02)
    assert held == [1]
    was = np.linalg.inv(before[0]) @ before[1]
    got = np.linalg.inv(out[0]) @ out[1]
    assert np.linalg.norm(got[:3, 3] - was[:3, 3]) == pytest.approx(0.02)
    assert np.rad2deg(np.linalg.norm(so3_log(was[:3, :3].T @ got[:3, :3]))) == pytest.approx(
        5.73 * 0.02 / np.linalg.norm((np.linalg.inv(now[0]) @ now[1])[:3, 3] - was[:3, 3]),
        rel=0.05,
    )
    np.testing.assert_allclose(
        np.linalg.inv(out[1]) @ out[2], np.linalg.inv(now[1]) @ now[2], atol=1e-12
    )
    np.testing.assert_array_equal(out[[0, 3]], now[[0, 3]])


def test_a_slide_held_at_every_frame_stays_rigid() -> None:
    """A drawer held back at each of 300 frames (each frame's estimate the last one pushed 5 cm
    on) keeps an orthonormal rotation: the limit composes rigid transforms only."""
    poses = _cabinet(0.10, 0.03)
    push = se3_exp(np.array([0.01, 0.02, 0.0, 0.05, 0.0, 0.0]))
    for _ in range(300):
        now = poses.copy()
        now[1:3] = now[1] @ push @ np.linalg.inv(now[1]) @ now[1:3]
        poses, held = limit_slides(poses, now, _CABINET_JOINTS, 0.02)
        assert held == [1]
    for pose in poses:
        r = pose[:3, :3]
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-9)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-9)


_DRAWER_EXTENTS = np.array([[0.5, 0.5, 0.6], [0.3, 0.4, 0.1], [0.02, 0.02, 0.02], [0.02, 0.4, 0.5]])


def _front_points(poses: np.ndarray, front_x: float, up_m: float = 0.0) -> np.ndarray:
    """(200, 3) camera-frame points of a drawer's front face at ``front_x`` along its slide in
    the frame of the drawer posed at ``poses[1]`` (its box's front is at +0.15), ``up_m`` above
    its centre."""
    rng = np.random.default_rng(3)
    local = np.column_stack(
        [
            np.full(200, front_x),
            rng.uniform(-0.19, 0.19, 200),
            up_m + rng.uniform(-0.045, 0.045, 200),
        ]
    )
    return apply(poses[1], local)


def _placed(poses: np.ndarray, drawer_points: np.ndarray) -> tuple[np.ndarray, list[int]]:
    observed = [np.zeros((0, 3)), drawer_points, np.zeros((0, 3)), np.zeros((0, 3))]
    return place_slide_fronts(
        poses, observed, _DRAWER_EXTENTS, _CABINET_JOINTS, 0.9, 0.06, 0.01, 12
    )


def test_a_drawer_whose_points_lie_past_its_front_is_slid_out_to_them() -> None:
    """Estimated closed, the drawer shows its front 10 cm past its box: it slides out 10 cm
    along the cabinet's axis, the knob with it; the cabinet and the door stay; nothing turns."""
    estimate = _cabinet(0.10, 0.03)
    out, moved = _placed(estimate, _front_points(estimate, 0.25))
    assert moved == [1]
    np.testing.assert_allclose(out, _cabinet(0.20, 0.03), atol=1e-12)


def test_a_drawer_whose_points_lie_far_behind_its_front_is_slid_in_to_the_margin() -> None:
    """Estimated open, the drawer shows its front 20 cm inside its box: it slides in until
    its front is 6 cm past them (14 cm); points within 6 cm of the front move nothing."""
    estimate = _cabinet(0.30)
    out, moved = _placed(estimate, _front_points(estimate, -0.05))
    assert moved == [1]
    np.testing.assert_allclose(out, _cabinet(0.16), atol=1e-12)
    out, moved = _placed(estimate, _front_points(estimate, 0.10))
    assert moved == []
    np.testing.assert_array_equal(out, estimate)


def test_points_beside_the_drawer_across_its_slide_do_not_move_it() -> None:
    """A neighbouring drawer's front, 12 cm above this one (outside its 10 cm box across the
    slide) and 10 cm farther out, is not this drawer's: nothing moves; too few points neither."""
    estimate = _cabinet(0.10)
    out, moved = _placed(estimate, _front_points(estimate, 0.25, up_m=0.12))
    assert moved == []
    np.testing.assert_array_equal(out, estimate)
    out, moved = _placed(estimate, _front_points(estimate, 0.25)[:11])
    assert moved == []
