"""ppf_tracker's geometry: the Lie group maps against scipy, PPF invariance, pair weights."""

from __future__ import annotations

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from geometry.rigid import apply, invert
from ppf_tracker.features import (
    estimate_normals,
    least_spread_directions,
    pair_weights,
    point_pair_features,
)
from ppf_tracker.lie import extrapolate_pose, se3_exp, se3_log, so3_exp, so3_log


def _random_pose(rng: np.random.Generator) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
    t[:3, 3] = rng.normal(size=3)
    return t


def test_so3_matches_scipy_including_near_pi() -> None:
    rng = np.random.default_rng(0)
    vectors = [rng.normal(size=3) * s for s in (1e-8, 1e-3, 0.5, 2.0)]
    vectors.append(np.array([0.0, 0.0, np.pi - 1e-6]))
    for w in vectors:
        r = so3_exp(w)
        np.testing.assert_allclose(r, Rotation.from_rotvec(w).as_matrix(), atol=1e-9)
        np.testing.assert_allclose(so3_exp(so3_log(r)), r, atol=1e-8)


def test_se3_log_inverts_exp_and_composition_is_the_matrix_product() -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        xi = np.concatenate([rng.normal(size=3), rng.normal(size=3)])
        xi[:3] *= 2.5 / max(np.linalg.norm(xi[:3]), 2.5)  # angle below pi
        np.testing.assert_allclose(se3_log(se3_exp(xi)), xi, atol=1e-8)
    a, b = _random_pose(rng), _random_pose(rng)
    np.testing.assert_allclose(invert(a) @ a, np.eye(4), atol=1e-12)
    ra, rb = Rotation.from_matrix(a[:3, :3]), Rotation.from_matrix(b[:3, :3])
    np.testing.assert_allclose((a @ b)[:3, :3], (ra * rb).as_matrix(), atol=1e-12)
    # The paper's additive composition is exact only for commuting increments:
    x, y = np.array([0, 0, 0.3, 0.1, 0, 0]), np.array([0, 0, 0.2, 0, 0.2, 0])
    assert not np.allclose(se3_exp(x) @ se3_exp(y), se3_exp(x + y))
    about_z = np.array([0, 0, 0.3, 0, 0, 0]), np.array([0, 0, 0.2, 0, 0, 0])
    np.testing.assert_allclose(
        se3_exp(about_z[0]) @ se3_exp(about_z[1]), se3_exp(about_z[0] + about_z[1]), atol=1e-12
    )


def test_extrapolation_repeats_the_last_motion_in_the_part_frame() -> None:
    rng = np.random.default_rng(2)
    before = _random_pose(rng)
    step = se3_exp(np.array([0.0, 0.1, 0.05, 0.02, 0.0, -0.01]))  # one frame's motion
    last = before @ step
    np.testing.assert_allclose(extrapolate_pose(before, last, 1.0), last @ step, atol=1e-12)
    np.testing.assert_allclose(extrapolate_pose(before, last, 0.0), last, atol=1e-12)
    half = extrapolate_pose(before, last, 0.5)
    np.testing.assert_allclose(extrapolate_pose(last, half, 1.0), last @ step, atol=1e-12)


def test_ppf_is_unchanged_by_a_rigid_motion() -> None:
    rng = np.random.default_rng(2)
    grid = np.stack(np.meshgrid(np.linspace(-0.1, 0.1, 20), np.linspace(-0.05, 0.05, 10)), -1)
    pts = np.concatenate([grid.reshape(-1, 2), 0.02 * np.sin(grid.reshape(-1, 2)[:, :1] * 30)], 1)
    pts = pts + [0, 0, 0.7]
    normals = estimate_normals(pts)
    motion = _random_pose(rng)
    moved = apply(motion, pts)
    moved_normals = normals @ motion[:3, :3].T  # rotated, not re-estimated
    i, j = rng.integers(0, len(pts), 300), rng.integers(0, len(pts), 300)
    keep = i != j
    i, j = i[keep], j[keep]

    def feats(p, n):
        p, n = (
            torch.from_numpy(np.asarray(p, np.float32)),
            torch.from_numpy(np.asarray(n, np.float32)),
        )
        return point_pair_features(p[i], n[i], p[j], n[j]).numpy(), pair_weights(n[i], n[j]).numpy()

    (f0, w0), (f1, w1) = feats(pts, normals), feats(moved, moved_normals)
    np.testing.assert_allclose(f0[:, 0], f1[:, 0], atol=1e-6)
    # the angles' cosines: arccos near 0 turns float32 rounding of two nearly parallel
    # normals (1e-7) into 3e-4 radians
    np.testing.assert_allclose(np.cos(f0[:, 1:]), np.cos(f1[:, 1:]), atol=1e-5)
    np.testing.assert_allclose(w0, w1, atol=1e-5)
    assert np.all((w0 >= 0.5 - 1e-6) & (w0 <= 1 + 1e-6))


def test_normals_face_the_camera() -> None:
    pts = np.stack(np.meshgrid(np.linspace(-0.1, 0.1, 15), np.linspace(-0.1, 0.1, 15)), -1)
    pts = np.concatenate([pts.reshape(-1, 2), np.full((225, 1), 0.8)], 1)
    n = estimate_normals(pts)
    np.testing.assert_allclose(n, np.tile([0, 0, -1.0], (225, 1)), atol=1e-4)


def _curved_cloud(rng: np.random.Generator, n: int = 2000) -> np.ndarray:
    """(n, 3) points on a wavy sheet about 0.8 m in front of the camera."""
    xy = rng.uniform(-0.15, 0.15, (n, 2))
    return np.concatenate([xy, 0.8 + 0.03 * np.sin(xy[:, :1] * 25) * np.cos(xy[:, 1:] * 15)], 1)


def test_normals_agree_with_open3d_and_at_picks_the_same_normals() -> None:
    import open3d as o3d

    rng = np.random.default_rng(3)
    pts = _curved_cloud(rng)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    pc.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(16))
    ref = np.asarray(pc.normals)
    n = estimate_normals(pts)
    # open3d's normals are unoriented: compare up to sign, then check the orientation
    assert np.abs(np.einsum("ij,ij->i", n, ref)).min() > 1 - 1e-5
    assert np.all(np.einsum("ij,ij->i", n, -pts) >= 0)
    at = np.sort(rng.choice(len(pts), 300, replace=False))
    np.testing.assert_allclose(estimate_normals(pts, at=at), n[at], atol=1e-6)


def test_least_spread_directions_match_eigh_and_survive_degenerate_neighbourhoods() -> None:
    rng = np.random.default_rng(5)
    sheets = rng.normal(size=(500, 16, 3)) * rng.uniform(1e-4, 1.0, (500, 1, 3))  # any shape
    line = np.zeros((16, 3))
    line[:, 0] = np.linspace(-1, 1, 16)  # two zero eigenvalues: eigh's choice
    flat = rng.normal(size=(16, 3)) * [1.0, 1.0, 0.0]  # an exact plane: the normal is z
    local = np.concatenate([sheets, [line, np.zeros((16, 3)), flat]])
    local -= local.mean(1, keepdims=True)
    scatter = local.transpose(0, 2, 1) @ local
    values, vectors = np.linalg.eigh(scatter)
    got = least_spread_directions(local)
    np.testing.assert_allclose(np.linalg.norm(got, axis=1), 1.0, atol=1e-12)
    # every one spans the least spread (on the line, any direction across it does) ...
    spread = np.einsum("ni,nij,nj->n", got, scatter, got)
    np.testing.assert_allclose(spread, values[:, 0], atol=1e-10 * values[:, 2].max())
    # ... and where that direction is unique, it is eigh's
    unique = values[:, 1] - values[:, 0] > 1e-6 * values[:, 2]
    assert unique.sum() >= 500
    dots = np.abs(np.einsum("ij,ij->i", got, vectors[:, :, 0]))[unique]
    np.testing.assert_allclose(dots, 1.0, atol=1e-9)
    np.testing.assert_allclose(np.abs(got[-1]), [0, 0, 1], atol=1e-12)


def test_box_distance_is_the_distance_to_each_posed_box_point_by_point() -> None:
    """Against the distance worked out per point and box: R^T (p - t), then the excess over
    the half extents along each axis."""
    from geometry.boxes import box_distance
    from tests.geometry import axis_angle

    rng = np.random.default_rng(5)
    poses = np.tile(np.eye(4), (3, 1, 1))
    for k, (axis, angle) in enumerate((([0, 0, 1], 0.3), ([1, 2, 0], 1.1), ([1, 1, 1], -2.0))):
        poses[k, :3, :3] = axis_angle(axis, angle)
        poses[k, :3, 3] = rng.normal(0, 0.2, 3)
    extents = rng.uniform(0.05, 0.4, (3, 3))
    points = rng.normal(0, 0.3, (200, 3))
    points[:3] = poses[:, :3, 3]  # box centres: inside, at distance 0
    want = np.empty((200, 3))
    for n, p in enumerate(points):
        for k in range(3):
            local = poses[k, :3, :3].T @ (p - poses[k, :3, 3])
            want[n, k] = np.linalg.norm(np.maximum(np.abs(local) - extents[k] / 2, 0.0))
    got = box_distance(points, poses, extents)
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert got[0, 0] == got[1, 1] == got[2, 2] == 0.0
