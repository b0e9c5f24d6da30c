"""Training a category's PPF network on a store's train split (``ppfbench train``).

Samples are single frames of training videos with their ground truth (allowed in training:
PROTOCOL.md restricts what reaches a tracker, not what a method learns from its train split).
The network is SE(3)-invariant, so a sample needs no quasi-canonicalisation: its targets are the
same in any frame. The last ``validation_instances`` train instances (by id) are held out for
the validation figures (a category with one instance, the robot, holds out its last videos);
the test split is never read.

Losses (the paper's Sec. 4.4): KL divergence on the binned ``mu``/``nu`` (translation) and
``alpha``/``beta`` (orientation, plus BCE on the sign bit), weighted by the pair weights; MSE on
the scale ``gamma``; BCE on the per-point part masks; total
``0.3 L_trans + 0.3 L_orient + 0.2 L_scale + 0.2 L_mask``.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch
import torch.nn.functional as F

from ppf_tracker.checkpoint import Checkpoint, build_net
from ppf_tracker.features import estimate_normals
from ppf_tracker.inference import encode_cloud, pair_distributions
from ppf_tracker.inputs import cloud_inputs, pair_inputs
from ppf_tracker.lie import so3_exp, so3_log
from ppf_tracker.network import NetConfig
from ppf_tracker.targets import BinSpec, pair_targets, soft_bins, split_outputs
from ppf_tracker.voting import VoteConfig, vote_pose


@dataclass(frozen=True)
class TrainConfig:
    """Training settings.

    Attributes:
        steps: optimiser steps (training also stops after ``max_minutes``).
        max_minutes: wall-clock budget, minutes.
        batch: clouds per step.
        points: points per cloud (as in tracking).
        pairs_per_part: pairs per part and cloud.
        lr: Adam learning rate (cosine-decayed to 5% over ``steps``).
        frames_per_video: frames taken from each training video (evenly spaced).
        validation_instances: train instances held out for validation.
        loss_weights: (trans, orient, scale, mask).
        threads: torch threads.
        seed: seeds torch and numpy; the same seed, data and threads give the same weights.
        net: the network's sizes.
    """

    steps: int = 3000
    max_minutes: float = 10.0
    batch: int = 4
    points: int = 512
    pairs_per_part: int = 256
    lr: float = 2e-3
    frames_per_video: int = 25
    validation_instances: int = 2
    loss_weights: tuple[float, float, float, float] = (0.3, 0.3, 0.2, 0.2)
    threads: int = 1
    seed: int = 0
    net: NetConfig = field(default_factory=NetConfig)


@dataclass(frozen=True, eq=False)
class Sample:
    """One training frame: (N, 3) points and normals, (N,) global part labels (>= K: none),
    (K, 4, 4) poses and (K, 3) extents in global part order (NaN for parts the instance lacks)."""

    points: np.ndarray
    normals: np.ndarray
    labels: np.ndarray
    poses: np.ndarray
    extents: np.ndarray


@dataclass(frozen=True, eq=False)
class TrainingData:
    """Samples of one category, split into training and validation."""

    dataset: str
    category: str
    part_names: tuple[str, ...]
    train: list[Sample]
    validation: list[Sample]


class TrainingError(ValueError):
    """A training request cannot run (one sentence)."""


def load_training_data(store, category: str, cfg: TrainConfig) -> TrainingData:
    """Read the category's train-split frames from an open :class:`datasets.store.Store`."""
    videos = store.videos(split="train", category=category)
    if not videos:
        cats = sorted({v.attrs["category"] for v in store.videos(split="train")})
        raise TrainingError(
            f"the store has no training videos of {category!r}; it has {', '.join(cats) or 'none'}"
        )
    part_names: list[str] = []
    for v in videos:
        part_names += [p for p in v.parts if p not in part_names]
    instances = sorted({v.attrs["instance_id"] for v in videos})
    if len(instances) > cfg.validation_instances:
        held = {
            v.video_id
            for v in videos
            if v.attrs["instance_id"] in instances[-cfg.validation_instances :]
        }
    elif len(videos) > cfg.validation_instances:  # one instance (the robot): hold out videos
        held = {v.video_id for v in videos[-cfg.validation_instances :]}
    else:
        held = set()
    train, validation = [], []
    n_parts = len(part_names)
    for v in videos:
        obs, gt = store.observations(v.video_id), store.ground_truth(v.video_id)
        frames = np.unique(np.linspace(0, v.n_frames - 1, cfg.frames_per_video).round().astype(int))
        points = np.asarray(obs["points"].get_orthogonal_selection((frames,)))
        labels = np.asarray(gt["part_labels"].get_orthogonal_selection((frames,)))
        poses = np.asarray(gt["poses"].get_orthogonal_selection((frames,)))
        extents = np.asarray(gt["extents"].get_orthogonal_selection((frames,)))
        to_global = np.full(256, n_parts, np.int64)
        to_global[: len(v.parts)] = [part_names.index(p) for p in v.parts]
        for f in range(len(frames)):
            g_poses = np.full((n_parts, 4, 4), np.nan)
            g_ext = np.full((n_parts, 3), np.nan)
            g_poses[to_global[: len(v.parts)]] = poses[f]
            g_ext[to_global[: len(v.parts)]] = extents[f]
            sample = Sample(
                points[f], estimate_normals(points[f]), to_global[labels[f]], g_poses, g_ext
            )
            (validation if v.video_id in held else train).append(sample)
    return TrainingData(store.attrs["dataset"], category, tuple(part_names), train, validation)


def category_statistics(samples: list[Sample], n_parts: int) -> tuple[np.ndarray, float]:
    """(K, 3) mean extents and the voting radius (1.1 x the 99.5th percentile of point-to-part-
    centre distances), metres."""
    ext = np.nanmean(np.stack([s.extents for s in samples]), axis=0)
    dists = []
    for s in samples[:: max(1, len(samples) // 200)]:
        for k in range(n_parts):
            own = s.points[s.labels == k]
            if len(own) and np.isfinite(s.poses[k]).all():
                dists.append(np.linalg.norm(own - s.poses[k, :3, 3], axis=1))
    return ext, float(1.1 * np.percentile(np.concatenate(dists), 99.5))


def _kl(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Per-row KL(target || softmax(logits))."""
    return (target * (torch.log(target.clamp_min(1e-12)) - F.log_softmax(logits, -1))).sum(-1)


def make_batch(
    samples: list[Sample],
    n_parts: int,
    mean_extents: np.ndarray,
    bins: BinSpec,
    cfg: TrainConfig,
    rng: np.random.Generator,
) -> tuple[list, list, list]:
    """Subsample clouds, sample pairs and compute their targets from the ground truth."""
    clouds, pairs, targets = [], [], []
    for s in samples:
        cloud = cloud_inputs(s.points, cfg.points, rng, cfg.net, normals=s.normals)
        labels = s.labels[cloud.index]
        pr = pair_inputs(cloud, labels, n_parts, cfg.pairs_per_part, 8, rng)
        p_i, p_j = cloud.points[pr.index[:, 0]], cloud.points[pr.index[:, 1]]
        pose = s.poses[pr.part]
        tg = pair_targets(
            p_i.astype(np.float64),
            p_j.astype(np.float64),
            pose[:, :3, 3],
            pose[:, :3, 2],
            pose[:, :3, 0],
        )
        ranges = bins.ranges()
        tg = {
            k: soft_bins(tg[k], *ranges[k], bins.smoothing_bins) if k in ranges else tg[k]
            for k in tg
        }
        tg["gamma"] = np.log(s.extents[pr.part]) - np.log(mean_extents[pr.part])
        clouds.append((cloud, labels))
        pairs.append(pr)
        targets.append(tg)
    return clouds, pairs, targets


def loss_terms(net, clouds, pairs, targets, bins: BinSpec) -> dict[str, torch.Tensor]:
    """The four losses of one batch (see the module docstring)."""
    pts = torch.from_numpy(np.stack([c.points for c, _ in clouds]))
    nrm = torch.from_numpy(np.stack([c.normals for c, _ in clouds]))
    nbr = torch.from_numpy(np.stack([c.neighbours for c, _ in clouds]))
    feat, mask = net.encode(pts, nrm, nbr)
    labels = torch.from_numpy(np.stack([lab for _, lab in clouds]))
    n_parts = mask.shape[-1]
    onehot = F.one_hot(labels.clamp_max(n_parts), n_parts + 1)[..., :n_parts].float()
    l_mask = F.binary_cross_entropy_with_logits(mask, onehot)
    s = pts.shape[1]
    flat = feat.reshape(-1, feat.shape[-1])
    i = torch.cat([torch.from_numpy(p.index[:, 0] + b * s) for b, p in enumerate(pairs)])
    j = torch.cat([torch.from_numpy(p.index[:, 1] + b * s) for b, p in enumerate(pairs)])
    part = torch.from_numpy(np.concatenate([p.part for p in pairs]))
    ppf = torch.cat([p.ppf for p in pairs])
    w = torch.cat([p.weights for p in pairs])
    w = w / w.sum()
    out = split_outputs(net.pairs(flat[i], flat[j], ppf, part), bins)

    def cat(name: str) -> torch.Tensor:
        return torch.from_numpy(np.concatenate([t[name] for t in targets]).astype(np.float32))

    l_trans = (w * (_kl(out["mu"], cat("mu")) + _kl(out["nu"], cat("nu")))).sum()
    sign = F.binary_cross_entropy_with_logits(out["sign"], cat("sign"), reduction="none")
    l_orient = (w * (_kl(out["alpha"], cat("alpha")) + _kl(out["beta"], cat("beta")) + sign)).sum()
    l_scale = (w[:, None] * (out["gamma"] - cat("gamma")) ** 2).sum() / 3
    return {"trans": l_trans, "orient": l_orient, "scale": l_scale, "mask": l_mask}


def train(
    data: TrainingData,
    cfg: TrainConfig,
    bins: BinSpec | None = None,
    progress: Callable[[int, int, float], None] | None = None,
) -> Checkpoint:
    """Train a network on ``data.train``; returns the checkpoint with its training record.

    Args:
        bins: the voting bins (default: ``BinSpec`` with the radius from the training data).
        progress: called as ``progress(step, steps, loss)`` after every step.
    """
    if not data.train:
        raise TrainingError(f"no training frames of {data.category!r} after holding out validation")
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    n_parts = len(data.part_names)
    mean_extents, radius = category_statistics(data.train, n_parts)
    bins = bins or BinSpec(radius_m=radius)
    net = build_net(n_parts, bins, cfg.net)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, cfg.steps, eta_min=0.05 * cfg.lr)
    weights = dict(zip(("trans", "orient", "scale", "mask"), cfg.loss_weights, strict=True))
    start = time.monotonic()
    history: list[dict] = []
    step = 0
    net.train()
    while step < cfg.steps and time.monotonic() - start < 60 * cfg.max_minutes:
        chosen = [data.train[i] for i in rng.integers(0, len(data.train), cfg.batch)]
        batch = make_batch(chosen, n_parts, mean_extents, bins, cfg, rng)
        terms = loss_terms(net, *batch, bins)
        loss = sum(weights[k] * v for k, v in terms.items())
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        step += 1
        if step % 50 == 0 or step == 1:
            history.append(
                {
                    "step": step,
                    "loss": float(loss.detach()),
                    **{k: float(v.detach()) for k, v in terms.items()},
                }
            )
        if progress:
            progress(step, cfg.steps, float(loss.detach()))
    net.eval()
    record = {
        "steps": step,
        "train_seconds": round(time.monotonic() - start, 1),
        "train_frames": len(data.train),
        "validation_frames": len(data.validation),
        "config": json_safe(dataclasses.asdict(cfg)),
        "loss_history": history,
    }
    return Checkpoint(
        data.dataset, data.category, data.part_names, mean_extents, bins, cfg.net, net, record
    )


def json_safe(obj):
    """Tuples to lists, recursively (JSON and ``torch.load(weights_only=True)`` friendly)."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def validate(
    ckpt: Checkpoint,
    samples: list[Sample],
    rng: np.random.Generator,
    rotation_deg: float = 5.0,
    translation_m: float = 0.02,
    pairs_per_part: int = 256,
    points: int = 512,
) -> dict[str, float]:
    """Single-frame figures on held-out frames: voted rotation and centre errors with the voting
    window centred on a perturbed true pose (rotation by ``rotation_deg`` about a random axis,
    translation by ``translation_m`` in a random direction; both sizes are returned beside the
    errors), and the mask head's point accuracy. Pairs are drawn with the true labels, so
    the figures isolate the network and the voting."""
    n_parts = len(ckpt.part_names)
    rot_err, cen_err, mask_ok, mask_n = [], [], 0, 0
    vote_cfg = VoteConfig()
    all_parts = np.arange(n_parts)
    for s in samples:
        cloud = cloud_inputs(s.points, points, rng, ckpt.net_config, normals=s.normals)
        labels = s.labels[cloud.index]
        feat, mask = encode_cloud(ckpt.net, cloud)
        pr = pair_inputs(cloud, labels, n_parts, pairs_per_part, 8, rng)
        if not len(pr.part):
            continue
        dist = pair_distributions(ckpt.net, ckpt.bins, feat, pr, all_parts)
        own = labels < n_parts
        mask_ok += int((mask.argmax(-1)[own] == labels[own]).sum())
        mask_n += int(own.sum())
        for k in np.unique(pr.part):
            sel = pr.part == k
            truth = s.poses[k]
            axis = rng.normal(size=3)
            axis *= np.deg2rad(rotation_deg) / np.linalg.norm(axis)
            reference = truth.copy()
            reference[:3, :3] = so3_exp(axis) @ truth[:3, :3]
            direction = rng.normal(size=3)
            reference[:3, 3] += translation_m * direction / np.linalg.norm(direction)
            voted = vote_pose(
                cloud.points[pr.index[sel, 0]].astype(np.float64),
                cloud.points[pr.index[sel, 1]].astype(np.float64),
                {name: p[sel] for name, p in dist.probs.items()},
                dist.sign[sel],
                dist.weights[sel],
                ckpt.bins,
                reference,
                vote_cfg,
            )
            rot_err.append(np.rad2deg(np.linalg.norm(so3_log(voted[:3, :3].T @ truth[:3, :3]))))
            cen_err.append(np.linalg.norm(voted[:3, 3] - truth[:3, 3]))
    return {
        "frames": len(samples),
        "rotation_error_deg": float(np.mean(rot_err)) if rot_err else float("nan"),
        "centre_error_m": float(np.mean(cen_err)) if cen_err else float("nan"),
        "reference_rotation_deg": rotation_deg,
        "reference_translation_m": translation_m,
        "mask_accuracy": mask_ok / max(mask_n, 1),
    }


def train_category(
    store,
    category: str,
    out,
    cfg: TrainConfig,
    progress: Callable[[int, int, float], None] | None = None,
    provenance: dict | None = None,
) -> dict:
    """Load, train, validate and save one category; returns its manifest entry.

    The checkpoint goes to ``out``; ``manifest.json`` beside it gains the entry
    ``"<dataset>/<category>"`` with the command, data seed, revision, time and validation.
    """
    from pathlib import Path

    from ppf_tracker.checkpoint import save_checkpoint, update_manifest

    out = Path(out)
    data = load_training_data(store, category, cfg)
    ckpt = train(data, cfg, progress=progress)
    figures = validate(ckpt, data.validation, np.random.default_rng(cfg.seed + 1))
    ckpt.record.update(
        {"validation": figures, "data_seed": store.attrs.get("seed"), **(provenance or {})}
    )
    save_checkpoint(ckpt, out)
    entry = {
        "file": out.name,
        "size_bytes": out.stat().st_size,
        "store_dataset": data.dataset,
        "data_seed": store.attrs.get("seed"),
        "steps": ckpt.record["steps"],
        "train_seconds": ckpt.record["train_seconds"],
        "train_frames": ckpt.record["train_frames"],
        "validation": figures,
        "final_loss": ckpt.record["loss_history"][-1] if ckpt.record["loss_history"] else None,
        **(provenance or {}),
    }
    update_manifest(f"{data.dataset}/{category}", entry, out.parent / "manifest.json")
    return entry
