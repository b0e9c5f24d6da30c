"""Per-point normals, point-pair features (PPF), the paper's pair weights and pair sampling.

Pure functions. Normals are numpy; the PPF and the weights are torch, because the
network consumes them and a test checks them on numpy data converted once.
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.spatial import cKDTree


def estimate_normals(
    points: np.ndarray,
    camera: np.ndarray | None = None,
    knn: int = 16,
    at: np.ndarray | None = None,
) -> np.ndarray:
    """Unit normals of a point cloud, oriented towards the camera.

    Each normal is the direction of least spread (the covariance's smallest eigenvector) of
    the point's ``knn`` nearest points, itself included: the plane fit open3d's
    ``estimate_normals`` makes (they agree to 1e-7).

    Args:
        points: (N, 3) metres, any frame.
        camera: (3,) the camera centre in the same frame (default: the origin, i.e. the
            points are in the camera frame).
        knn: neighbours of the local plane fit.
        at: (S,) int indices of the points whose normals are wanted (default: all); their
            neighbourhoods are still taken in the whole cloud. A tracker that keeps 512 of
            3,072 points pays for 512 plane fits instead of 3,072.

    Returns:
        (N, 3), or (S, 3) with ``at``, float32 unit normals with ``n . (camera - p) >= 0``.
    """
    camera = np.zeros(3) if camera is None else np.asarray(camera, dtype=np.float64)
    points = np.asarray(points, np.float64)
    query = points if at is None else points[at]
    if len(points) == 0 or len(query) == 0:
        return np.zeros((len(query), 3), np.float32)
    _, near = cKDTree(points).query(query, k=min(knn, len(points)))
    local = points[near.reshape(len(query), -1)]
    normals = least_spread_directions(local - local.mean(1, keepdims=True))
    flip = np.einsum("ij,ij->i", normals, camera - query) < 0
    normals[flip] *= -1
    return normals.astype(np.float32)


def least_spread_directions(local: np.ndarray) -> np.ndarray:
    """Unit eigenvectors of the smallest eigenvalue of each neighbourhood's scatter matrix.

    In closed form, as ``np.linalg.eigh`` would give them (up to sign) but about three times
    faster for thousands of 3 x 3 matrices: the smallest eigenvalue by the trigonometric
    solution of the characteristic cubic (Smith 1961), then the eigenvector as the longest cross
    product of two rows of ``S - lambda I``. Where the two smallest eigenvalues (nearly) coincide
    (points on a line, or one point repeated) no direction is singled out and ``eigh`` decides.

    Args:
        local: (N, k, 3) float64 neighbourhoods, each centred on its mean.

    Returns:
        (N, 3) float64 unit vectors, any sign.
    """
    x, y, z = local[..., 0], local[..., 1], local[..., 2]
    a, b, c = (x * x).sum(1), (y * y).sum(1), (z * z).sum(1)  # the scatter matrix [[a d e]
    d, e, f = (x * y).sum(1), (x * z).sum(1), (y * z).sum(1)  #  [d b f] [e f c]]
    q = (a + b + c) / 3
    a_, b_, c_ = a - q, b - q, c - q
    p = np.sqrt((a_ * a_ + b_ * b_ + c_ * c_ + 2 * (d * d + e * e + f * f)) / 6)
    det = a_ * (b_ * c_ - f * f) - d * (d * c_ - f * e) + e * (d * f - b_ * e)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.clip(np.nan_to_num(det / (2 * p**3)), -1.0, 1.0)
    lam = q + 2 * p * np.cos(np.arccos(r) / 3 + 2 * np.pi / 3)  # the smallest root
    al, bl, cl = a - lam, b - lam, c - lam
    crosses = np.stack(
        [
            np.stack([d * f - e * bl, e * d - al * f, al * bl - d * d], -1),  # row 0 x row 1
            np.stack([d * cl - e * f, e * e - al * cl, al * f - d * e], -1),  # row 0 x row 2
            np.stack([bl * cl - f * f, f * e - d * cl, d * f - bl * e], -1),  # row 1 x row 2
        ],
        1,
    )
    length2 = (crosses * crosses).sum(2)
    best = length2.argmax(1)
    rows = np.arange(len(local))
    vectors, length2 = crosses[rows, best], length2[rows, best]
    single = length2 > (1e-12 * q * q) ** 2
    vectors[single] /= np.sqrt(length2[single])[:, None]
    if not single.all():
        rest = local[~single]
        vectors[~single] = np.linalg.eigh(rest.transpose(0, 2, 1) @ rest)[1][:, :, 0]
    return vectors


def point_pair_features(
    p_i: torch.Tensor, n_i: torch.Tensor, p_j: torch.Tensor, n_j: torch.Tensor
) -> torch.Tensor:
    """The four-dimensional PPF of point pairs, invariant under rigid motions.

    ``F = (||d||, angle(n_i, d), angle(n_j, d), angle(n_i, n_j))`` with ``d = p_j - p_i``.

    Args:
        p_i, n_i, p_j, n_j: (..., 3) float32 tensors, positions (metres) and unit normals.

    Returns:
        (..., 4): the distance in metres, then three angles in radians, in [0, pi].
    """
    d = p_j - p_i
    dist = torch.linalg.norm(d, dim=-1)
    unit = d / dist.clamp_min(1e-9)[..., None]

    def angle(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        return torch.arccos(torch.clamp((a * b).sum(-1), -1.0, 1.0))

    return torch.stack([dist, angle(n_i, unit), angle(n_j, unit), angle(n_i, n_j)], -1)


def pair_weights(n_i: torch.Tensor, n_j: torch.Tensor, lam: float = 0.5) -> torch.Tensor:
    """The paper's pair weight ``v = 1 - lam |cos(angle(n_i, n_j))|`` (its Eq. 5), shape (...,).

    Pairs with near-parallel normals (little shape information) weigh ``1 - lam``, pairs with
    perpendicular normals weigh 1.
    """
    return 1.0 - lam * (n_i * n_j).sum(-1).abs()


def sample_pairs(members: np.ndarray, n_pairs: int, rng: np.random.Generator) -> np.ndarray:
    """Uniformly sample ``n_pairs`` ordered pairs of distinct indices from ``members``.

    Args:
        members: (M,) int indices of the points of one part, M >= 2.
        n_pairs: pairs to draw.
        rng: the generator (seeded by the caller: results are deterministic).

    Returns:
        (n_pairs, 2) int64 indices into the original cloud.
    """
    m = len(members)
    a = rng.integers(0, m, n_pairs)
    b = (a + rng.integers(1, m, n_pairs)) % m  # never equal to a
    return np.stack([members[a], members[b]], -1).astype(np.int64)
