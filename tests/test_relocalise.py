"""The joint search of ppf_tracker/relocalise.py against depth images rendered here (a z-buffer
of dense surface points), with a hinged plate: a base plate and a lid turning about its edge."""

import numpy as np
import pytest

from geometry.camera import Intrinsics
from geometry.joints import joint_motion, joint_state_from_poses
from geometry.rigid import make_pose
from ppf_tracker.relocalise import (
    DepthView,
    RelocaliseConfig,
    best_placement,
    depth_support,
    joint_placements,
)

INTR = Intrinsics()
CFG = RelocaliseConfig()
AXIS_D, AXIS_P = np.array([1.0, 0, 0]), np.array([0, 0.1, 0])  # lid hinge, base frame


def _plate(n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 3) points of a 20 x 20 cm plate in its frame's x-y plane, centred at its origin."""
    return np.column_stack([rng.uniform(-0.1, 0.1, (n, 2)), np.zeros(n)])


def _render(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) depth (nearest point per pixel) and mask of camera-frame points."""
    depth = np.full((INTR.height, INTR.width), np.inf)
    u = np.floor(points[:, 0] / points[:, 2] * INTR.fx + INTR.cx).astype(int)
    v = np.floor(points[:, 1] / points[:, 2] * INTR.fy + INTR.cy).astype(int)
    np.minimum.at(depth, (v, u), points[:, 2])
    mask = np.isfinite(depth)
    return np.where(mask, depth, 0).astype(np.float32), mask


def _scene(lid_angle: float, rng: np.random.Generator):
    """Base pose, lid pose at ``lid_angle`` (radians, 0: flat beside the base), the rest relation
    and the rendered view."""
    base = make_pose(translation=np.array([0.0, 0.0, 1.0]))  # facing the camera, 1 m away
    rest = make_pose(translation=np.array([0.0, 0.2, 0.0]))  # lid flat beside the base
    lid = base @ joint_motion("revolute", AXIS_D, AXIS_P, lid_angle) @ rest
    dense = [p @ pose[:3, :3].T + pose[:3, 3] for pose in (base, lid) for p in [_plate(60000, rng)]]
    depth, mask = _render(np.vstack(dense))
    return base, lid, rest, DepthView.of(depth, mask, INTR, CFG)


def test_depth_support_separates_on_surface_from_seen_through_and_hidden() -> None:
    rng = np.random.default_rng(0)
    base, _, _, view = _scene(0.0, rng)
    model = _plate(400, rng)
    placed = model @ base[:3, :3].T + base[:3, 3]
    towards = placed - [0, 0, 0.05]  # 5 cm nearer than the surface: in seen-through space
    behind = placed + [0, 0, 0.05]  # hidden behind the plate: neither way
    sideways = placed + [0.3, 0, 0]  # over pixels that are not the object's
    on, score = depth_support(np.stack([placed, towards, behind, sideways]), view, CFG)
    assert on[0] > 0.95 and score[0] > 0.95
    assert on[1] == 0 and score[1] < -0.95
    assert on[2] == 0 and score[2] == 0
    assert on[3] == 0 and score[3] < -0.95


def test_joint_placements_cover_the_turn_and_keep_the_joint() -> None:
    rng = np.random.default_rng(1)
    base, lid, rest, _ = _scene(0.4, rng)
    placements = joint_placements(base, lid, "revolute", AXIS_D, AXIS_P, rest, CFG)
    assert len(placements) == round(360 / CFG.revolute_step_deg)
    states = joint_state_from_poses(base, placements, "revolute", AXIS_D, AXIS_P, rest)
    offsets = np.angle(np.exp(1j * (states - 0.4)))
    assert np.allclose(np.sort(offsets), np.deg2rad(np.arange(-180, 180, CFG.revolute_step_deg)))
    # every placement turns about the hinge: the hinge's points stay where they were
    hinge = np.array([[0.0, 0.1, 0.0], [0.05, 0.1, 0.0]]) - rest[:3, 3]  # lid frame at rest
    hinge_cam = hinge @ lid[:3, :3].T + lid[:3, 3]
    for pose in placements:
        assert np.allclose(hinge @ pose[:3, :3].T + pose[:3, 3], hinge_cam, atol=1e-9)


@pytest.mark.parametrize("lost_by_deg", [60.0, 120.0, -90.0])
def test_best_placement_finds_a_lost_lid_again(lost_by_deg: float) -> None:
    rng = np.random.default_rng(2)
    truth = 0.5
    base, lid, rest, view = _scene(truth, rng)
    lost = base @ joint_motion("revolute", AXIS_D, AXIS_P, truth + np.deg2rad(lost_by_deg)) @ rest
    model = _plate(300, rng)
    placements = joint_placements(base, lost, "revolute", AXIS_D, AXIS_P, rest, CFG)
    found = best_placement(model, lost, placements, view, CFG)
    assert found is not None
    state = joint_state_from_poses(base, found, "revolute", AXIS_D, AXIS_P, rest)
    assert abs(np.rad2deg(state - truth)) <= CFG.revolute_step_deg


def test_best_placement_keeps_a_pose_that_is_not_lost() -> None:
    rng = np.random.default_rng(3)
    base, lid, rest, view = _scene(0.5, rng)
    model = _plate(300, rng)
    placements = joint_placements(base, lid, "revolute", AXIS_D, AXIS_P, rest, CFG)
    assert best_placement(model, lid, placements, view, CFG) is None
