"""Training a category's PPF network (``ppfbench train``).

Samples are single frames of training instances with their ground truth (allowed in training:
PROTOCOL.md restricts what reaches a tracker, not what a method learns from its train split).
By default the frames are drawn afresh while training (``source="stream"``,
``training_stream.py``): new articulation states, viewpoints, sensor noise and point samples of
the store's train-split instances, rendered by the store's own generator. A store that was not
generated here (an import of real data) is trained on its own training frames
(``source="store"``). The network is SE(3)-invariant, so a sample needs no
quasi-canonicalisation: its targets are the same in any frame.

The last ``validation_instances`` train instances (by id) are held out for validation (a
category with one instance, the robot, is validated on other draws of it); the test split is
never read. A validation point (single-frame voted pose from a perturbed reference, and the mask
head's accuracy) is taken every ``validate_every`` steps on one fixed set of frames; the curve
is kept in the checkpoint and its manifest entry, and drawn beside the checkpoint.

Losses (the paper's Sec. 4.4): KL divergence on the binned ``mu``/``nu`` (translation) and
``alpha``/``beta`` (orientation, plus BCE on the sign bit), weighted by the pair weights; MSE on
the scale ``gamma``; BCE on the per-point part masks; total
``0.3 L_trans + 0.3 L_orient + 0.2 L_scale + 0.2 L_mask``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import torch
import torch.nn.functional as F

from datasets.training_frames import DrawnFrames, FrameSourceError, can_draw
from ppf_tracker.checkpoint import Checkpoint, CheckpointError, build_net, load_checkpoint
from ppf_tracker.inference import encode_cloud, pair_distributions
from ppf_tracker.inputs import cloud_inputs, pair_inputs
from ppf_tracker.lie import so3_exp, so3_log
from ppf_tracker.network import NetConfig
from ppf_tracker.samples import Sample
from ppf_tracker.targets import BinSpec, pair_targets, soft_bins, split_outputs
from ppf_tracker.training_stream import SampleRing, SampleStream, draw_all, samples_of
from ppf_tracker.voting import VoteConfig, vote_pose


@dataclass(frozen=True)
class TrainConfig:
    """Training settings.

    Attributes:
        steps: optimiser steps of the whole schedule (a run also stops after ``max_minutes``;
            a resumed run continues the same schedule).
        max_minutes: wall-clock budget of one run, minutes.
        batch: clouds per step.
        points: points per cloud (as in tracking).
        pairs_per_part: pairs per part and cloud.
        lr: Adam's peak learning rate (:func:`learning_rate`: linear warm-up over
            ``warmup_steps``, then a cosine decay to 5% at ``steps``).
        warmup_steps: see ``lr``.
        source: ``stream`` (new frames of the train instances drawn while training, see
            ``training_stream.py``; needs a store made by our generator) or ``store`` (the
            store's own training frames, ``frames_per_video`` per video).
        fresh_per_step: new frames per step (``stream``); the rest of a batch comes from the
            ring of the last ``ring_frames`` frames.
        frames_per_draw: frames per drawn video (``stream``).
        ring_frames: see ``fresh_per_step``.
        data_workers: processes that render the stream (one core each).
        frames_per_video: frames taken from each training video (``store``, evenly spaced).
        validation_instances: train instances held out for validation (a category with one
            instance, the robot, is validated on other draws of it).
        validation_draws: drawn videos of the validation instances (``stream``; seeded by the
            store's seed, the same for every training run on that store).
        validate_every: steps between the validation points of the curve (the checkpoint is
            saved at each).
        loss_weights: (trans, orient, scale, mask).
        threads: torch threads of the optimiser's process.
        device: ``cpu`` or ``cuda`` (never required).
        seed: seeds torch, numpy and the stream; one uninterrupted run with the same seed,
            data and threads gives the same weights.
        net: the network's sizes.
    """

    steps: int = 3000
    max_minutes: float = 10.0
    batch: int = 8
    points: int = 512
    pairs_per_part: int = 256
    lr: float = 2e-3
    warmup_steps: int = 200
    source: Literal["stream", "store"] = "stream"
    fresh_per_step: int = 4
    frames_per_draw: int = 8
    ring_frames: int = 1024
    data_workers: int = 1
    frames_per_video: int = 25
    validation_instances: int = 2
    validation_draws: int = 12
    validate_every: int = 500
    loss_weights: tuple[float, float, float, float] = (0.3, 0.3, 0.2, 0.2)
    threads: int = 1
    device: str = "cpu"
    seed: int = 0
    net: NetConfig = field(default_factory=NetConfig)


TARGETS = {
    "default": {"rotation_error_deg": 2.0, "centre_error_m": 0.01, "mask_accuracy": 0.95},
    "robotarm_videos": {"rotation_error_deg": 3.0, "mask_accuracy": 0.85},
}
"""Validation targets of a checkpoint (single-frame voted pose from the 5 deg / 2 cm
reference): errors at most, mask accuracy at least."""

VALIDATION_SEED = 104729
"""Seeds the validation draws (with the store's seed), independent of the training seed."""


def targets_of(dataset: str) -> dict[str, float]:
    """The validation targets of a dataset's checkpoints."""
    return TARGETS.get(dataset, TARGETS["default"])


def targets_met(figures: dict, dataset: str) -> dict[str, bool]:
    """Which targets the validation figures meet."""
    return {
        name: bool(figures[name] >= t if name == "mask_accuracy" else figures[name] <= t)
        for name, t in targets_of(dataset).items()
    }


@dataclass(frozen=True, eq=False)
class TrainingData:
    """What one category is trained and validated on.

    Attributes:
        dataset, category, part_names: the category (global part order).
        train: the training frames (``store`` source; empty for ``stream``).
        validation: the fixed validation frames.
        stream: for ``stream``: (store attributes, training instances) to draw from.
    """

    dataset: str
    category: str
    part_names: tuple[str, ...]
    train: list[Sample]
    validation: list[Sample]
    stream: tuple[dict, list[str]] | None = None


class TrainingError(ValueError):
    """A training request cannot run (one sentence)."""


def _category_videos(store, category: str, split: str | None):
    videos = store.videos(split=split, category=category)
    if not videos:
        cats = sorted({v.category for v in store.videos(split=split)})
        raise TrainingError(
            f"the store has no {'training ' if split else ''}videos of {category!r}; "
            f"it has {', '.join(cats) or 'none'}"
        )
    return videos


def _part_names(videos) -> tuple[str, ...]:
    names: list[str] = []
    for v in videos:
        names += [p for p in v.parts if p not in names]
    return tuple(names)


def load_training_data(store, category: str, cfg: TrainConfig) -> TrainingData:
    """The category's training and validation data from an open :class:`datasets.store.Store`:
    a stream of new frames (``cfg.source == "stream"``) or the store's own frames."""
    if cfg.source == "stream":
        return _stream_data(store, category, cfg)
    if cfg.source != "store":
        raise TrainingError(f"unknown training source {cfg.source!r}; known: stream, store")
    videos = _category_videos(store, category, "train")
    part_names = _part_names(videos)
    instances = sorted({v.instance_id for v in videos})
    if len(instances) > cfg.validation_instances:
        held = {
            v.video_id for v in videos if v.instance_id in instances[-cfg.validation_instances :]
        }
    elif len(videos) > cfg.validation_instances:  # one instance (the robot): hold out videos
        held = {v.video_id for v in videos[-cfg.validation_instances :]}
    else:
        held = set()
    train, validation = [], []
    for v in videos:
        obs, gt = store.observations(v.video_id), store.ground_truth(v.video_id)
        frames = np.unique(np.linspace(0, v.n_frames - 1, cfg.frames_per_video).round().astype(int))
        drawn = DrawnFrames(
            v.instance_id,
            tuple(v.parts),
            *(
                np.asarray(group[name].get_orthogonal_selection((frames,)))
                for group, name in (
                    (obs, "points"),
                    (gt, "part_labels"),
                    (gt, "poses"),
                    (gt, "extents"),
                )
            ),
        )
        (validation if v.video_id in held else train).extend(samples_of(drawn, part_names))
    return TrainingData(store.attrs["dataset"], category, part_names, train, validation)


def _stream_data(store, category: str, cfg: TrainConfig) -> TrainingData:
    """Validation frames drawn once from the held-out instances; training frames streamed."""
    if not can_draw(store.attrs):
        raise TrainingError(
            "the store was not made by ppfbench's generator, so no new frames can be drawn; "
            "train on its own frames with --source store"
        )
    part_names = _part_names(_category_videos(store, category, None))
    split = store.attrs["splits"].get(category, {})
    instances = sorted(split.get("train", []))
    if not instances:
        raise TrainingError(f"the store's split has no train instances of {category!r}")
    if len(instances) > cfg.validation_instances:
        train_ids = instances[: -cfg.validation_instances]
        held = instances[-cfg.validation_instances :]
    else:  # one instance (the robot): validated on other draws of it
        train_ids = held = instances
    seed = VALIDATION_SEED + int(store.attrs.get("seed", 0))
    try:
        validation = draw_all(
            store.attrs,
            category,
            held,
            part_names,
            seed,
            cfg.validation_draws,
            cfg.frames_per_draw,
            workers=max(1, cfg.data_workers),
        )
    except (FrameSourceError, ValueError) as exc:
        raise TrainingError(str(exc)) from None
    return TrainingData(
        store.attrs["dataset"], category, part_names, [], validation, (store.attrs, train_ids)
    )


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
        cloud = cloud_inputs(s.points, cfg.points, rng, cfg.net)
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
    device = next(net.parameters()).device

    def dev(array) -> torch.Tensor:
        return torch.as_tensor(array).to(device)

    pts = dev(np.stack([c.points for c, _ in clouds]))
    nrm = dev(np.stack([c.normals for c, _ in clouds]))
    nbr = dev(np.stack([c.neighbours for c, _ in clouds]))
    feat, mask = net.encode(pts, nrm, nbr)
    labels = dev(np.stack([lab for _, lab in clouds]))
    n_parts = mask.shape[-1]
    onehot = F.one_hot(labels.clamp_max(n_parts), n_parts + 1)[..., :n_parts].float()
    l_mask = F.binary_cross_entropy_with_logits(mask, onehot)
    s = pts.shape[1]
    flat = feat.reshape(-1, feat.shape[-1])
    i = dev(np.concatenate([p.index[:, 0] + b * s for b, p in enumerate(pairs)]))
    j = dev(np.concatenate([p.index[:, 1] + b * s for b, p in enumerate(pairs)]))
    part = dev(np.concatenate([p.part for p in pairs]))
    ppf = torch.cat([p.ppf for p in pairs]).to(device)
    w = torch.cat([p.weights for p in pairs]).to(device)
    w = w / w.sum()
    out = split_outputs(net.pairs(flat[i], flat[j], ppf, part), bins)

    def cat(name: str) -> torch.Tensor:
        return dev(np.concatenate([t[name] for t in targets]).astype(np.float32))

    l_trans = (w * (_kl(out["mu"], cat("mu")) + _kl(out["nu"], cat("nu")))).sum()
    sign = F.binary_cross_entropy_with_logits(out["sign"], cat("sign"), reduction="none")
    l_orient = (w * (_kl(out["alpha"], cat("alpha")) + _kl(out["beta"], cat("beta")) + sign)).sum()
    l_scale = (w[:, None] * (out["gamma"] - cat("gamma")) ** 2).sum() / 3
    return {"trans": l_trans, "orient": l_orient, "scale": l_scale, "mask": l_mask}


def learning_rate(cfg: TrainConfig, step: int) -> float:
    """The learning rate of optimiser step ``step`` (0-based): linear warm-up, cosine decay to
    5% of ``cfg.lr`` at ``cfg.steps``; a closed form, so a resumed run continues it exactly."""
    if step < cfg.warmup_steps:
        return cfg.lr * (step + 1) / cfg.warmup_steps
    span = max(cfg.steps - cfg.warmup_steps, 1)
    progress = min((step - cfg.warmup_steps) / span, 1.0)
    return cfg.lr * (0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * progress)))


def state_path(checkpoint: str | Path) -> Path:
    """Where the optimiser's state of a checkpoint lives (beside it; not committed)."""
    checkpoint = Path(checkpoint)
    return checkpoint.with_name(checkpoint.stem + ".state.pt")


class _Batches:
    """Training batches: the ring of a stream, or random frames of a fixed set."""

    def __init__(self, data: TrainingData, cfg: TrainConfig, start_draw: int) -> None:
        self.stream = self.ring = None
        if data.stream is not None:
            attrs, instances = data.stream
            self.stream = SampleStream(
                attrs,
                data.category,
                instances,
                data.part_names,
                cfg.seed,
                cfg.frames_per_draw,
                cfg.data_workers,
                start=start_draw,
            )
            self.ring = SampleRing(self.stream, cfg.ring_frames, cfg.fresh_per_step)
        self.data, self.cfg = data, cfg

    def first(self, n: int) -> list[Sample]:
        """Frames for the category's statistics (and the ring's first fill)."""
        return self.ring.fill(n) if self.ring else self.data.train

    def batch(self, rng: np.random.Generator) -> list[Sample]:
        if self.ring:
            return self.ring.batch(self.cfg.batch, rng)
        return [self.data.train[i] for i in rng.integers(0, len(self.data.train), self.cfg.batch)]

    @property
    def draws(self) -> int:
        return self.stream.draws_consumed if self.stream else 0

    def close(self) -> None:
        if self.stream:
            self.stream.close()


def train(
    data: TrainingData,
    cfg: TrainConfig,
    bins: BinSpec | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    resume: Checkpoint | None = None,
    optimiser_state: dict | None = None,
    on_validation: Callable[[Checkpoint, dict], None] | None = None,
) -> Checkpoint:
    """Train a network (from scratch, or on from ``resume``); returns the checkpoint with its
    training record (steps, time, draws consumed, loss history, validation curve).

    Args:
        bins: the voting bins (default: ``BinSpec`` with the radius from the training data).
        progress: called as ``progress(step, steps, loss)`` after every step.
        resume: a checkpoint of an earlier run of the same schedule; training goes on from its
            step, draw and weights.
        optimiser_state: the optimiser's saved state of ``resume`` (else Adam starts afresh).
        on_validation: called with the checkpoint so far and its optimiser state after every
            validation point (the caller saves them).
    """
    if cfg.device == "cuda" and not torch.cuda.is_available():
        raise TrainingError("--device cuda was asked for, but torch sees no CUDA device")
    if data.stream is None and not data.train:
        raise TrainingError(f"no training frames of {data.category!r} after holding out validation")
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    record = copy.deepcopy(resume.record) if resume else {}
    step = int(record.get("steps", 0))
    rng = np.random.default_rng([cfg.seed, step])
    batches = _Batches(data, cfg, int(record.get("draws", 0)))
    n_parts = len(data.part_names)
    try:
        # 256 frames for the statistics and the ring, fewer when the whole schedule takes fewer
        first = batches.first(min(cfg.ring_frames, 256, cfg.batch + cfg.steps * cfg.fresh_per_step))
        net_config = resume.net_config if resume else cfg.net
        if resume:
            net, mean_extents, bins = resume.net, resume.mean_extents, resume.bins
        else:
            mean_extents, radius = category_statistics(first, n_parts)
            bins = bins or BinSpec(radius_m=radius)
            net = build_net(n_parts, bins, net_config)
        net.to(cfg.device)
        opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
        if optimiser_state:
            opt.load_state_dict(optimiser_state)
        weights = dict(zip(("trans", "orient", "scale", "mask"), cfg.loss_weights, strict=True))
        start = time.monotonic()
        seconds_before = float(record.get("train_seconds", 0.0))
        history: list[dict] = record.get("loss_history", [])
        curve: list[dict] = record.get("curve", [])
        recent: list[float] = []

        def snapshot() -> Checkpoint:
            cpu = copy.deepcopy(net).cpu().eval()
            record.update(
                {
                    "steps": step,
                    "draws": batches.draws,
                    "train_seconds": round(seconds_before + time.monotonic() - start, 1),
                    "train_frames": len(data.train) if data.stream is None else None,
                    "validation_frames": len(data.validation),
                    "source": "stream" if data.stream is not None else "store",
                    "config": json_safe(dataclasses.asdict(cfg)),
                    "loss_history": history,
                    "curve": curve,
                }
            )
            return Checkpoint(
                data.dataset,
                data.category,
                data.part_names,
                mean_extents,
                bins,
                net_config,
                cpu,
                record,
            )

        def validation_point() -> None:
            ckpt = snapshot()
            if data.validation:
                figures = validate(ckpt, data.validation, np.random.default_rng(cfg.seed + 1))
                curve.append(
                    {
                        "step": step,
                        "minutes": round(record["train_seconds"] / 60, 2),
                        "loss": float(np.mean(recent)) if recent else None,
                        **{k: figures[k] for k in CURVE_FIGURES},
                    }
                )
                recent.clear()
            if on_validation:
                on_validation(ckpt, opt.state_dict())

        net.train()
        while step < cfg.steps and time.monotonic() - start < 60 * cfg.max_minutes:
            for group in opt.param_groups:
                group["lr"] = learning_rate(cfg, step)
            batch = make_batch(batches.batch(rng), n_parts, mean_extents, bins, cfg, rng)
            terms = loss_terms(net, *batch, bins)
            loss = sum(weights[k] * v for k, v in terms.items())
            opt.zero_grad()
            loss.backward()
            opt.step()
            step += 1
            recent.append(float(loss.detach()))
            if step % 50 == 0 or step == 1:
                history.append(
                    {
                        "step": step,
                        "loss": float(loss.detach()),
                        **{k: float(v.detach()) for k, v in terms.items()},
                    }
                )
            if step % cfg.validate_every == 0 and step < cfg.steps:
                net.eval()
                validation_point()
                net.train()
            if progress:
                progress(step, cfg.steps, float(loss.detach()))
        net.eval()
        if not curve or curve[-1]["step"] != step:
            validation_point()
        return snapshot()
    finally:
        batches.close()


CURVE_FIGURES = ("rotation_error_deg", "centre_error_m", "mask_accuracy")
"""The validation figures kept at every point of the training curve."""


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
        cloud = cloud_inputs(s.points, points, rng, ckpt.net_config)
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


def validate_checkpoints(
    store, category: str, paths: list[str | Path], cfg: TrainConfig
) -> list[dict[str, float]]:
    """Each checkpoint's :func:`validate` figures on the frames ``ppfbench train`` validates
    on for ``cfg`` (the store's held-out train instances, drawn with its seed, or its own
    frames; the same sampling seed as the training curve's), so that a retrained network can
    be compared with the one it would replace on the same frames.

    Raises:
        TrainingError: a checkpoint cannot be read, or was trained for another dataset,
            category or parts, or the store has no validation frames (one sentence).
    """
    dataset = store.attrs["dataset"]
    _category_videos(store, category, "train")  # a category the store lacks, before any file
    checkpoints = []
    for path in paths:
        try:
            ckpt = load_checkpoint(path)
        except CheckpointError as exc:
            raise TrainingError(str(exc)) from None
        if (ckpt.dataset, ckpt.category) != (dataset, category):
            raise TrainingError(
                f"{path} is a {ckpt.dataset}/{ckpt.category} network, not one for "
                f"{dataset}/{category}"
            )
        checkpoints.append(ckpt)
    data = load_training_data(store, category, cfg)
    if not data.validation:
        raise TrainingError(
            f"the store's train split has no held-out {category} frames to validate on"
        )
    for path, ckpt in zip(paths, checkpoints, strict=True):
        if ckpt.part_names != data.part_names:
            raise TrainingError(
                f"{path} was trained on the parts {', '.join(ckpt.part_names)}; the store's "
                f"{category} has {', '.join(data.part_names)}"
            )
    return [
        validate(ckpt, data.validation, np.random.default_rng(cfg.seed + 1)) for ckpt in checkpoints
    ]


def train_category(
    store,
    category: str,
    out,
    cfg: TrainConfig,
    progress: Callable[[int, int, float], None] | None = None,
    provenance: dict | None = None,
    resume: bool = False,
) -> dict:
    """Load, train, validate and save one category; returns its manifest entry.

    The checkpoint goes to ``out`` (and is saved at every validation point, with the
    optimiser's state beside it, so an interrupted run loses at most ``validate_every`` steps);
    ``manifest.json`` beside it gains the entry ``"<dataset>/<category>"`` with the command,
    data seed, revision, time, validation curve and targets; the curve is drawn to
    ``<category>.curve.png``. With ``resume`` an existing checkpoint at ``out`` is trained on
    (``commands`` lists every run that made it, ``command`` the last).
    When ``out`` holds a checkpoint that is replaced (not resumed), its figures on the same
    validation frames are recorded as ``replaced_validation``.
    """
    from ppf_tracker.checkpoint import CheckpointError, save_checkpoint, update_manifest
    from ppf_tracker.training_curve import plot_curve

    out = Path(out)
    data = load_training_data(store, category, cfg)
    previous = optimiser_state = None
    if out.is_file():
        try:
            previous = load_checkpoint(out)
        except CheckpointError:
            previous = None
    if resume and previous is not None:
        if previous.part_names != data.part_names or previous.dataset != data.dataset:
            raise TrainingError(f"{out} was trained on other parts; train it without --resume")
        if state_path(out).is_file():
            optimiser_state = torch.load(state_path(out), weights_only=True)
    commands = list(previous.record.get("commands", [])) if resume and previous else []
    if provenance and "command" in provenance:
        commands.append(provenance["command"])
    replaced = None
    if not resume and previous is not None and previous.part_names == data.part_names:
        replaced = validate(previous, data.validation, np.random.default_rng(cfg.seed + 1))

    def entry_of(ckpt: Checkpoint) -> dict:
        figures = ckpt.record["curve"][-1] if ckpt.record.get("curve") else {}
        figures = {k: figures[k] for k in CURVE_FIGURES if k in figures}
        return {
            "file": out.name,
            "size_bytes": out.stat().st_size,
            "store_dataset": data.dataset,
            "data_seed": store.attrs.get("seed"),
            "source": ckpt.record["source"],
            "steps": ckpt.record["steps"],
            "schedule_steps": cfg.steps,
            "train_seconds": ckpt.record["train_seconds"],
            "draws": ckpt.record["draws"],
            "train_frames": ckpt.record["train_frames"],
            "validation": {
                "frames": len(data.validation),
                **figures,
                "reference_rotation_deg": 5.0,
                "reference_translation_m": 0.02,
            },
            "targets": targets_of(data.dataset),
            "targets_met": targets_met(figures, data.dataset) if figures else {},
            "replaced_validation": replaced,
            "curve": ckpt.record.get("curve", []),
            "curve_png": out.with_suffix(".curve.png").name,
            "final_loss": ckpt.record["loss_history"][-1] if ckpt.record["loss_history"] else None,
            **(provenance or {}),
            "commands": commands,
        }

    def save(ckpt: Checkpoint, opt_state: dict | None) -> dict:
        ckpt.record.update(provenance or {})
        ckpt.record.update(
            {
                "data_seed": store.attrs.get("seed"),
                "replaced_validation": replaced,
                "commands": commands,
            }
        )
        save_checkpoint(ckpt, out)
        if opt_state is not None:
            tmp = state_path(out).with_suffix(".tmp")
            torch.save(opt_state, tmp)
            tmp.replace(state_path(out))
        entry = entry_of(ckpt)
        if entry["curve"]:
            plot_curve(entry, out.with_suffix(".curve.png"), f"{data.dataset}/{category}")
        update_manifest(f"{data.dataset}/{category}", entry, out.parent / "manifest.json")
        return entry

    ckpt = train(
        data,
        cfg,
        progress=progress,
        resume=previous if resume else None,
        optimiser_state=optimiser_state,
        on_validation=save,
    )
    return save(ckpt, None)
