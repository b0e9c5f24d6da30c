"""Kinematic-constrained refinement of all part poses together (Levenberg-Marquardt, analytic
Jacobians).

Minimises over the K part poses, starting from the voted poses ``V_k``:

    E = sum_k (1 / n_k) sum_m rho(||T_k m - p_m||) / sigma_geo^2       geometric term
      + sum_k c^2 log(1 + ||W log(T_k V_k^-1)||^2 / c^2)                stay near the vote
      + sum_joints sum_q ||T_child q_c - T_parent q_p||^2 / sigma_kin^2  kinematic term

The geometric term matches each point ``m`` of part k's model (built from its keyframe
observations, in the part frame; no ground-truth shape) with its nearest observed point ``p``
assigned to the part, with a Huber weight ``rho``. The vote term keeps the category-level
information of the vote (the keyframe model alone would carry the keyframe's error forward, as
ICP does). The kinematic term is ``kinematics.py``'s. Each pose is updated by an se(3) increment
``delta = (omega, v)`` applied about the part's own origin ``c`` (``y -> c + exp(omega)(y - c) +
v``): about the camera origin a rotation would be coupled to a large translation (the lever arm
of a part a metre or two away), and Gauss-Newton converged several times slower than ICP on
dishwashers.

The iterations are Levenberg-Marquardt's: a step is kept only when it lowers ``E`` (with fresh
correspondences), else the damping grows and a shorter step is tried. Plain Gauss-Newton steps
sometimes overshot into a pose far worse than the one they started from (measured: a laptop
validation video jumped from 2.6 to 36 degrees for one frame, which counts the track as lost).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.spatial import cKDTree

from geometry.rigid import apply, invert
from ppf_tracker.keyframes import sample_spacing
from ppf_tracker.kinematics import JointConstraint, constraint_residuals, turn_axis_rows
from ppf_tracker.lie import se3_exp, se3_log, skew, so3_log


@dataclass(frozen=True)
class RefineConfig:
    """Refinement weights.

    Attributes:
        iterations: Levenberg-Marquardt iterations (see above).
        geo_sigma_m: scale of the geometric term's mean residual, metres.
        geo_sigma_spacing: where set, each part's scale is the larger of ``geo_sigma_m`` and
            this many times the median spacing of its observed points (each point's distance to
            its nearest other one): a model point's residual cannot fall much below the gaps of
            a sparse observation, so a large part seen at 1-2 cm spacing is not held to 4 mm
            (None: ``geo_sigma_m`` for every part). 1.0 on every dataset, chosen on validation
            videos (``ppf_tracker.settings.DATASET_SETTINGS``' notes, docs/PPF_TRACKER.md).
        huber_m: Huber threshold of a point residual, metres.
        max_correspondence_m: model matches farther than this are dropped, metres.
        vote_sigma_deg, vote_sigma_m: how far the refinement may move from the vote.
        kin_sigma_m: scale of a joint point's disagreement, metres: about the uncertainty of
            the perturbed axes a tracker is given (point 1 cm, direction 3 degrees over the
            10 cm axis span); at 4 mm one badly registered part dragged its neighbours along
            (a laptop validation video: a good base turned 36 degrees to meet a lid 89 degrees
            off).
        use_kinematics: False drops the kinematic term (the ``no-kin`` ablation).
        vote_cauchy: scale of the vote term's Cauchy weight, in units of the vote sigmas (the
            weight halves at this distance; a huge value keeps the plain quadratic).
        start_from_previous: start the iterations at the previous frame's estimate (whose
            model correspondences are nearer at small inter-frame motion) instead of the vote.
        root_motion_deg_per_s, root_motion_m_per_s: a quadratic prior on the motion of every
            root part (one that is no joint's child: it moves only as the whole object does
            relative to the camera) from the previous frame's estimate, its sigmas these rates
            times the time between the two frames (None: off). It decides only where the other
            terms are flat: a rotationally symmetric root (a robot's base) turned about its
            axis under the kinematic pull of its neighbours without it.
        joint_motion_deg_per_s: a quadratic prior on every revolute joint's motion since the
            previous frame: the child's rotation relative to its parent, against that relative
            rotation in ``joint_motion_reference``, its sigma this rate times the time between
            the two frames (None: off; also off with ``use_kinematics`` False, as it reads the
            joints). A link that is nearly symmetric about its own joint axis (a robot's last
            link) is otherwise free to turn about it.
        joint_motion_reference: what the joint motion prior holds the joints to: the frame's
            ``"prediction"`` or the previous frame's ``"estimate"`` (the same where
            ``TrackerConfig.velocity`` is 0). The prediction carries a turn of the previous
            frames on; the estimate holds a joint where it was.
        damping: Levenberg-Marquardt damping added to the normal equations' diagonal.
        model_points: at most this many points of a part's model enter the geometric term (an
            even stride through the model; the term is a mean, so its scale is unchanged).
    """

    iterations: int = 4
    geo_sigma_m: float = 0.004
    geo_sigma_spacing: float | None = 1.0
    huber_m: float = 0.01
    max_correspondence_m: float = 0.03
    vote_sigma_deg: float = 3.0
    vote_sigma_m: float = 0.05
    kin_sigma_m: float = 0.01
    use_kinematics: bool = True
    start_from_previous: bool = True
    vote_cauchy: float = 1.0
    root_motion_deg_per_s: float | None = 30.0
    root_motion_m_per_s: float = 0.3
    joint_motion_deg_per_s: float | None = None
    joint_motion_reference: Literal["prediction", "estimate"] = "prediction"
    damping: float = 1e-6
    model_points: int = 600


@dataclass(frozen=True, eq=False)
class PartModel:
    """A part's model: (M, 3) points in the part frame, and their k-d tree."""

    points: np.ndarray
    tree: cKDTree

    @staticmethod
    def from_points(points: np.ndarray) -> PartModel:
        """Build from (M, 3) part-frame points (M may be 0)."""
        points = np.asarray(points, np.float64).reshape(-1, 3)
        return PartModel(points, cKDTree(points) if len(points) else None)


def thin_model(model: PartModel, max_points: int) -> PartModel:
    """The model, or every s-th of its points when it has more than ``max_points``."""
    if len(model.points) <= max_points:
        return model
    step = -(-len(model.points) // max_points)
    return PartModel.from_points(model.points[::step])


def fuse_model(
    model: PartModel,
    new: np.ndarray,
    spacing_factor: float,
    max_points: int,
    rng: np.random.Generator,
) -> PartModel:
    """The model grown by the (N, 3) part-frame points it does not cover yet.

    A new point is added when it lies farther than ``spacing_factor`` times the new points' mean
    nearest-neighbour spacing from every model point; at most ``max_points`` in all (a random
    subset of the additions). The old points stay as they are, so a keyframe taken at a slightly
    wrong pose adds its error only where it shows new surface, instead of moving the whole model.
    """
    new = np.asarray(new, np.float64).reshape(-1, 3)
    if model.tree is None:
        return PartModel.from_points(new[:max_points])
    room = max_points - len(model.points)
    if len(new) < 2 or room <= 0:
        return model
    gap, _ = model.tree.query(new)
    new = new[gap > spacing_factor * float(np.mean(sample_spacing(new)))]
    if len(new) == 0:
        return model
    if len(new) > room:
        new = new[rng.choice(len(new), room, replace=False)]
    return PartModel.from_points(np.concatenate([model.points, new]))


_DIAG3 = np.arange(3)


def _point_jacobian(y: np.ndarray, pivot: np.ndarray) -> np.ndarray:
    """(N, 3) posed points -> (N, 3, 6) Jacobian of ``y`` under the increment ``delta`` applied
    about ``pivot`` (3,): ``y -> pivot + exp(omega) (y - pivot) + v``."""
    jac = np.zeros((len(y), 3, 6))
    jac[:, :, :3] = -skew(y - pivot)
    jac[:, :, 3:] = np.eye(3)
    return jac


def point_normal_equations(
    y: np.ndarray, pivot: np.ndarray, w: np.ndarray, r: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The weighted Gauss-Newton terms ``(sum w J^T J, sum w J^T r)``, (6, 6) and (6,), of
    point residuals ``r`` (N, 3) at posed points ``y`` (N, 3) with weights ``w`` (N,), where
    ``J`` is :func:`_point_jacobian`'s.

    In closed form: with ``q = y - pivot`` and ``J = [-[q]x, I]``, ``J^T J`` has the blocks
    ``|q|^2 I - q q^T``, ``[q]x``, ``-[q]x`` and ``I``, and ``J^T r = (q x r, r)``. Sums of
    weighted moments of ``q`` replace a (N, 3, 6) Jacobian and its products (a third of the
    refinement's time on 600 model points).
    """
    q = y - pivot
    wq = w[:, None] * q
    second = wq.T @ q  # sum w q q^T
    h = np.zeros((6, 6))
    h[:3, :3] = -second
    h[_DIAG3, _DIAG3] += np.trace(second)
    h[:3, 3:] = skew(wq.sum(0))
    h[3:, :3] = -h[:3, 3:]
    h[_DIAG3 + 3, _DIAG3 + 3] = w.sum()
    m = wq.T @ r  # sum w q r^T, whose antisymmetric part is sum w q x r
    g = np.zeros(6)
    g[:3] = m[1, 2] - m[2, 1], m[2, 0] - m[0, 2], m[0, 1] - m[1, 0]
    g[3:] = w @ r
    return h, g


def _about(pivots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Translations by ``+pivot`` and ``-pivot`` as (K, 4, 4) poses, from (K, 3) pivots."""
    to = np.tile(np.eye(4), (len(pivots), 1, 1))
    back = to.copy()
    to[:, :3, 3], back[:, :3, 3] = pivots, -pivots
    return to, back


def _offsets(poses: np.ndarray, references: np.ndarray) -> np.ndarray:
    """(K, 6) se(3) offsets of (K, 4, 4) poses from their references (votes, or the previous
    estimates), each about the pose's own origin (the part centre)."""
    to, back = _about(poses[:, :3, 3])
    return se3_log(back @ poses @ invert(references) @ to)


def geometric_residuals(
    pose: np.ndarray, model: PartModel, observed: np.ndarray, max_corr: float, tree=None
) -> tuple[np.ndarray, np.ndarray]:
    """Posed model points minus their nearest observed points (n, 3), and the posed model points.

    Correspondences run from the model to the observation (as ICP's do): a part seen from a new
    side has observed points the keyframe model lacks, and matching those to the model's edge
    would drag the part along (measured: 10-30 cm drift on dishwashers).
    """
    if model.tree is None or len(observed) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    posed = apply(pose, model.points)
    tree = cKDTree(observed) if tree is None else tree
    dist, idx = tree.query(posed, distance_upper_bound=max_corr)
    keep = np.isfinite(dist)
    return posed[keep] - observed[idx[keep]], posed[keep]


def refinement_energy(
    poses: np.ndarray,
    votes: np.ndarray,
    models: list[PartModel],
    observed: list[np.ndarray],
    constraints: list[JointConstraint],
    cfg: RefineConfig,
) -> float:
    """The objective E above at the given (K, 4, 4) poses (for tests and diagnostics)."""
    models = [thin_model(m, cfg.model_points) for m in models]
    trees = [cKDTree(o) if len(o) else None for o in observed]
    sigmas = geo_sigmas(observed, trees, cfg)
    return _linearise(poses, votes, models, observed, trees, constraints, cfg, geo=sigmas)[0]


def geo_sigmas(observed: list[np.ndarray], trees: list, cfg: RefineConfig) -> np.ndarray:
    """(K,) each part's geometric scale, metres (``RefineConfig.geo_sigma_spacing``)."""
    sigmas = np.full(len(observed), cfg.geo_sigma_m)
    if cfg.geo_sigma_spacing is None:
        return sigmas
    for k, (points, tree) in enumerate(zip(observed, trees, strict=True)):
        if tree is not None and len(points) >= 2:
            spacing = float(np.median(sample_spacing(points, tree)))
            sigmas[k] = max(cfg.geo_sigma_m, cfg.geo_sigma_spacing * spacing)
    return sigmas


def sigma_weights(sigma_deg: float, sigma_m: float) -> np.ndarray:
    """(6,) inverse sigmas of an se(3) offset: rotation (given in degrees) and translation."""
    return np.array([1 / np.deg2rad(sigma_deg)] * 3 + [1 / sigma_m] * 3)


def _vote_weights(cfg: RefineConfig) -> np.ndarray:
    return sigma_weights(cfg.vote_sigma_deg, cfg.vote_sigma_m)


def refine_poses(
    votes: np.ndarray,
    models: list[PartModel],
    observed: list[np.ndarray],
    constraints: list[JointConstraint],
    cfg: RefineConfig,
    start: np.ndarray | None = None,
    return_energy: bool = False,
    previous: np.ndarray | None = None,
    motion_weights: np.ndarray | None = None,
    joint_reference: np.ndarray | None = None,
    joint_motion_weight: float = 0.0,
) -> np.ndarray | tuple[np.ndarray, float]:
    """Refined (K, 4, 4) poses from the voted (K, 4, 4) ones (and the objective there, with
    ``return_energy``).

    Args:
        votes: voted camera_from_part poses.
        models: per part, its model in the part frame.
        observed: per part, (n_k, 3) observed points assigned to it, camera frame, metres.
        constraints: joint constraints (ignored when ``cfg.use_kinematics`` is False).
        start: (K, 4, 4) where the iterations start (default: the votes).
        previous: (K, 4, 4) the previous frame's estimates, and ``motion_weights`` (K, 6) the
            motion prior's inverse sigmas per part (rotation rad, translation m; 0: no prior).
        joint_reference: (K, 4, 4) the poses whose joint rotations the joint motion prior holds,
            and ``joint_motion_weight`` its inverse variance, 1 / rad^2 (0 or no reference: no
            prior; ``RefineConfig.joint_motion_deg_per_s``).
    """
    poses = (votes if start is None else start).copy()
    models = [thin_model(m, cfg.model_points) for m in models]
    trees = [cKDTree(o) if len(o) else None for o in observed]
    fixed = (
        votes,
        models,
        observed,
        trees,
        constraints,
        cfg,
        previous,
        motion_weights,
        joint_reference,
        joint_motion_weight,
        geo_sigmas(observed, trees, cfg),
    )
    energy, h, g = _linearise(poses, *fixed)
    lam = 0.0
    for _ in range(cfg.iterations):
        damped = h + np.diag(cfg.damping + lam * np.diag(h))
        candidate = _apply_increment(poses, np.linalg.solve(damped, -g))
        new = _linearise(candidate, *fixed)
        if new[0] <= energy:  # accept, and trust the Gauss-Newton model more
            poses, (energy, h, g) = candidate, new
            lam = 0.0 if lam < 1e-3 else lam / 10
        else:  # reject: a shorter, more gradient-like step next
            lam = 1e-2 if lam == 0 else 10 * lam
    return (poses, energy) if return_energy else poses


def _apply_increment(poses: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """Every pose moved by its se(3) block of ``delta``, about its own origin."""
    to, back = _about(poses[:, :3, 3])
    return to @ se3_exp(delta.reshape(-1, 6)) @ back @ poses


def _linearise(
    poses: np.ndarray,
    votes: np.ndarray,
    models: list[PartModel],
    observed: list[np.ndarray],
    trees: list,
    constraints: list[JointConstraint],
    cfg: RefineConfig,
    previous: np.ndarray | None = None,
    motion_weights: np.ndarray | None = None,
    joint_reference: np.ndarray | None = None,
    joint_motion_weight: float = 0.0,
    geo: np.ndarray | None = None,
) -> tuple[float, np.ndarray, np.ndarray]:
    """The objective at ``poses`` (Huber and Cauchy weighted, as iteratively reweighted least
    squares sees it) and its Gauss-Newton normal equations ``(h, g)``."""
    n_parts = len(poses)
    w_vote = _vote_weights(cfg) ** 2
    h = np.zeros((6 * n_parts, 6 * n_parts))
    g = np.zeros(6 * n_parts)
    energy = 0.0
    if previous is not None and motion_weights is not None:
        # from the votes and from the previous estimates in one call (scipy's cost is per call)
        both = _offsets(np.concatenate([poses, poses]), np.concatenate([votes, previous]))
        vote_offsets, moved = both[:n_parts], both[n_parts:]
    else:
        vote_offsets, moved = _offsets(poses, votes), None
    for k in range(n_parts):
        s = slice(6 * k, 6 * k + 6)
        r, y = geometric_residuals(
            poses[k], models[k], observed[k], cfg.max_correspondence_m, trees[k]
        )
        if len(r):
            n = np.linalg.norm(r, axis=1)
            rho = np.where(n < cfg.huber_m, n**2, 2 * cfg.huber_m * n - cfg.huber_m**2)
            sigma = cfg.geo_sigma_m if geo is None else geo[k]
            energy += rho.mean() / sigma**2
            w = np.minimum(1.0, cfg.huber_m / np.maximum(n, 1e-12))
            w = w / (len(r) * sigma**2)
            h_k, g_k = point_normal_equations(y, poses[k, :3, 3], w, r)
            h[s, s] += h_k
            g[s] += g_k
        off = vote_offsets[k]
        # Cauchy weight: a vote far from what the geometry supports counts less (an outlier)
        # (rotation and translation separately: one can be an outlier when the other is not)
        z = w_vote * off**2
        z_rt = np.array([z[:3].sum(), z[3:].sum()]) / cfg.vote_cauchy**2
        energy += float(cfg.vote_cauchy**2 * np.log1p(z_rt).sum())
        robust = 1.0 / (1.0 + np.repeat(z_rt, 3))
        h[s, s] += np.diag(robust * w_vote)
        g[s] += robust * w_vote * off
        if moved is not None and motion_weights[k].any():
            w_motion = motion_weights[k] ** 2
            energy += float(np.sum(w_motion * moved[k] ** 2))
            h[s, s] += np.diag(w_motion)
            g[s] += w_motion * moved[k]
    if cfg.use_kinematics:
        for c in constraints:
            energy += float(np.sum(constraint_residuals(c, poses) ** 2)) / cfg.kin_sigma_m**2
            _add_constraint(h, g, c, poses, 1 / cfg.kin_sigma_m**2)
        if joint_reference is not None and joint_motion_weight > 0:
            energy += _add_joint_motion(
                h, g, constraints, poses, joint_reference, joint_motion_weight
            )
    return energy, h, g


def _add_joint_motion(
    h: np.ndarray,
    g: np.ndarray,
    constraints: list[JointConstraint],
    poses: np.ndarray,
    reference: np.ndarray,
    weight: float,
) -> float:
    """Accumulate the joint motion prior of every revolute joint; returns its energy.

    The residual is ``r = log(R_p^T R_c M^T)`` (parent frame, radians), ``M`` the relative
    rotation in ``reference``. Under the increments ``R -> exp(omega) R`` it moves by
    ``R_p^T (omega_c - omega_p)`` to first order, so its Gauss-Newton blocks are ``+-w I`` on
    the two rotations and its gradient ``+-w R_p r``.
    """
    revolute = [c.joint for c in constraints if c.slide_direction is None and not c.turn_axis]
    if not revolute:
        return 0.0
    a = np.array([j.parent for j in revolute])
    b = np.array([j.child for j in revolute])
    rp, rc = poses[a, :3, :3], poses[b, :3, :3]
    before = np.swapaxes(reference[a, :3, :3], 1, 2) @ reference[b, :3, :3]
    r = so3_log(np.swapaxes(rp, 1, 2) @ rc @ np.swapaxes(before, 1, 2))
    eye = weight * np.eye(3)
    for i, (pa, ch) in enumerate(zip(a, b, strict=True)):
        grad = weight * (rp[i] @ r[i])
        for k, sign in ((ch, 1.0), (pa, -1.0)):
            g[6 * k : 6 * k + 3] += sign * grad
            for m, sign_m in ((ch, 1.0), (pa, -1.0)):
                h[6 * k : 6 * k + 3, 6 * m : 6 * m + 3] += sign * sign_m * eye
    return float(weight * np.sum(r * r))


def _add_constraint(
    h: np.ndarray, g: np.ndarray, c: JointConstraint, poses: np.ndarray, weight: float
) -> None:
    """Accumulate one joint's Gauss-Newton terms (the slide projection is held fixed)."""
    a, b = c.joint.parent, c.joint.child
    r = constraint_residuals(c, poses)
    ja = -_point_jacobian(apply(poses[a], c.parent_points), poses[a, :3, 3])
    jb = _point_jacobian(apply(poses[b], c.child_points), poses[b, :3, 3])
    if c.slide_direction is not None:
        s = poses[a, :3, :3] @ c.slide_direction
        proj = np.eye(3) - np.outer(s, s)
        if c.turn_axis:
            ja, jb = turn_axis_rows(ja, proj), turn_axis_rows(jb, proj)
        else:
            ja, jb = proj @ ja, proj @ jb
    blocks = {a: ja, b: jb}
    for i, ji in blocks.items():
        si = slice(6 * i, 6 * i + 6)
        g[si] += weight * np.einsum("nij,ni->j", ji, r)
        for k, jk in blocks.items():
            sk = slice(6 * k, 6 * k + 6)
            h[si, sk] += weight * np.einsum("nij,nik->jk", ji, jk)
