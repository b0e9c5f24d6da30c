"""metrics.joint_errors: joint states recovered from part poses, and their errors."""

from __future__ import annotations

import numpy as np
import pytest

from geometry.joints import (
    joint_motion,
    joint_state_from_poses,
    part_joint_groups,
    slide_state_from_poses,
)
from metrics import joint_state_error
from tests.geometry import axis_angle as _axis_angle
from tests.geometry import pose as _pose


def _random_pose(rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
    return _pose(_axis_angle(rng.normal(size=3), rng.uniform(0, np.pi)), rng.normal(size=3) * scale)


def _revolute_motion(d: np.ndarray, p: np.ndarray, q: float) -> np.ndarray:
    """Rotation by q about the line through p along d: Trans(p) Rot(d, q) Trans(-p)."""
    return _pose(t=p) @ _pose(_axis_angle(d, q)) @ _pose(t=-p)


@pytest.mark.parametrize("seed", range(5))
def test_revolute_state_recovered_for_any_parent_pose(seed):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    p = rng.normal(size=3) * 0.2  # the axis passes through p, not through any origin
    rest = _random_pose(rng, 0.3)  # parent_from_child at state 0
    states = np.concatenate([rng.uniform(-np.pi, np.pi, 20), [0.0, 1e-9, -1e-9, np.pi - 1e-9]])
    parents = np.stack([_random_pose(rng, 2.0) for _ in states])
    children = np.stack(
        [par @ _revolute_motion(d, p, q) @ rest for par, q in zip(parents, states, strict=True)]
    )
    got = joint_state_from_poses(parents, children, "revolute", d, p, rest)
    assert got.shape == states.shape
    np.testing.assert_allclose(got, states, rtol=0, atol=1e-12)
    # The child did rotate about the axis through p: p stays put in the parent frame.
    x = np.linalg.inv(parents[0]) @ children[0] @ np.linalg.inv(rest)
    np.testing.assert_allclose(x[:3, :3] @ p + x[:3, 3], p, atol=1e-12)


def test_revolute_half_turn_and_wrapping():
    rng = np.random.default_rng(10)
    d, p, rest = np.array([0.0, 0.0, 1.0]), np.array([0.1, 0.0, 0.0]), _random_pose(rng)
    parent = _random_pose(rng)
    for q in (np.pi, -np.pi, 3 * np.pi / 2, 2 * np.pi + 0.25):
        child = parent @ _revolute_motion(d, p, q) @ rest
        got = joint_state_from_poses(parent, child, "revolute", d, p, rest)
        assert -np.pi < got <= np.pi
        assert joint_state_error(got, q, "revolute") == pytest.approx(0.0, abs=1e-9)


def test_revolute_ignores_rotation_about_a_perpendicular_axis():
    rng = np.random.default_rng(11)
    d, p, rest, parent = np.array([1.0, 0.0, 0.0]), np.zeros(3), _random_pose(rng), np.eye(4)
    swing = parent @ _pose(_axis_angle([0.0, 1.0, 0.0], 0.3)) @ rest
    assert joint_state_from_poses(parent, swing, "revolute", d, p, rest) == pytest.approx(0.0)
    both = parent @ _pose(_axis_angle([0.0, 1.0, 0.0], 0.3) @ _axis_angle(d, 0.4)) @ rest
    assert joint_state_from_poses(parent, both, "revolute", d, p, rest) == pytest.approx(0.4)


@pytest.mark.parametrize("seed", range(5))
def test_prismatic_state_recovered_for_any_parent_pose(seed):
    rng = np.random.default_rng(100 + seed)
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    p = rng.normal(size=3)
    rest = _random_pose(rng, 0.3)
    states = rng.uniform(-0.5, 0.5, 15)
    parents = np.stack([_random_pose(rng, 2.0) for _ in states])
    children = np.stack(
        [par @ _pose(t=q * d) @ rest for par, q in zip(parents, states, strict=True)]
    )
    got = joint_state_from_poses(parents, children, "prismatic", d, p, rest)
    np.testing.assert_allclose(got, states, rtol=0, atol=1e-12)
    # A non-unit direction is normalised.
    got2 = joint_state_from_poses(parents, children, "prismatic", 3 * d, p, rest)
    np.testing.assert_allclose(got2, states, rtol=0, atol=1e-12)


def test_joint_motion_is_the_constructed_motion():
    rng = np.random.default_rng(12)
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    p = rng.normal(size=3)
    qs = np.array([-2.0, 0.0, 0.7])
    np.testing.assert_allclose(
        joint_motion("revolute", d, p, qs), [_revolute_motion(d, p, q) for q in qs], atol=1e-14
    )
    np.testing.assert_allclose(
        joint_motion("prismatic", d, p, qs), [_pose(t=q * d) for q in qs], atol=1e-15
    )
    rest = _random_pose(rng)
    parent = _random_pose(rng)
    child = parent @ joint_motion("revolute", d, p, 0.7) @ rest
    assert joint_state_from_poses(parent, child, "revolute", d, p, rest) == pytest.approx(0.7)


def test_joint_state_error_units_and_wrapping():
    assert joint_state_error(np.radians(179.0), np.radians(-179.0), "revolute") == pytest.approx(
        2.0
    )
    assert joint_state_error(np.pi, 0.0, "revolute") == pytest.approx(180.0)
    assert joint_state_error(0.1 + 2 * np.pi, 0.1, "revolute") == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(
        joint_state_error(np.radians([10.0, -30.0]), np.radians([0.0, 0.0]), "revolute"),
        [10.0, 30.0],
    )
    assert joint_state_error(0.13, 0.1, "prismatic") == pytest.approx(0.03)
    assert joint_state_error(-0.1, 0.1, "prismatic") == pytest.approx(0.2)


def test_bad_arguments():
    rest = np.eye(4)
    with pytest.raises(ValueError):
        joint_state_from_poses(np.eye(4), np.eye(4), "fixed", [1.0, 0, 0], [0, 0, 0], rest)
    with pytest.raises(ValueError):
        joint_state_from_poses(np.eye(4), np.eye(4), "revolute", [0.0, 0, 0], [0, 0, 0], rest)
    with pytest.raises(ValueError):
        joint_state_from_poses(np.eye(4), np.eye(4), "revolute", [1.0, 0, 0], [0, 0], rest)
    with pytest.raises(ValueError):
        joint_state_error(0.0, 0.0, "spherical")


@pytest.mark.parametrize("seed", range(5))
def test_a_part_that_slides_and_turns_gives_back_both_states(seed):
    """slider+: X = Trans(q_s d_s) Rot_p(d_t, q_t) rest, with axes that need not be parallel."""
    rng = np.random.default_rng(seed)
    d_s, d_t = (v / np.linalg.norm(v) for v in rng.normal(size=(2, 3)))
    p_t = rng.normal(size=3) * 0.2
    rest = _random_pose(rng, 0.3)
    slides, turns = rng.uniform(-0.3, 0.3, 20), rng.uniform(-3.1, 3.1, 20)
    parents = np.stack([_random_pose(rng, 2.0) for _ in slides])
    children = np.stack(
        [
            par @ _pose(t=q_s * d_s) @ _revolute_motion(d_t, p_t, q_t) @ rest
            for par, q_s, q_t in zip(parents, slides, turns, strict=True)
        ]
    )
    got_slide = slide_state_from_poses(parents, children, d_s, p_t, rest)
    got_turn = joint_state_from_poses(parents, children, "revolute", d_t, p_t, rest)
    np.testing.assert_allclose(got_slide, slides, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got_turn, turns, rtol=0, atol=1e-12)
    # Without a turn the slide is the prismatic reading; with one, the prismatic reading is off.
    still = parents @ _pose(t=0.1 * d_s) @ rest
    prismatic = joint_state_from_poses(parents, still, "prismatic", d_s, p_t, rest)
    np.testing.assert_allclose(slide_state_from_poses(parents, still, d_s, p_t, rest), prismatic)
    wrong = joint_state_from_poses(parents, children, "prismatic", d_s, p_t, rest)
    assert np.max(np.abs(wrong - slides)) > 1e-3


def test_joints_group_by_child_part_a_slider_plus_pair_together():
    assert part_joint_groups([1, 2, 2, 3]) == [[0], [1, 2], [3]]
    assert part_joint_groups([]) == []
