"""Trained PPF networks on disk: one file per (dataset, category), and the committed manifest.

A checkpoint is a ``torch.save`` of plain types only (loaded with ``weights_only=True``): the
network's state dict, its sizes, the bins, the category's part names, mean extents and scale,
and the training record. Committed checkpoints live under ``ppf_tracker/checkpoints/<dataset>/
<category>.pt``; ``manifest.json`` beside them records how each was made.
"""

from __future__ import annotations

import dataclasses
import functools
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from ppf_tracker.network import NetConfig, PPFNet
from ppf_tracker.targets import BinSpec

CHECKPOINT_DIR = Path(__file__).parent / "checkpoints"
MANIFEST = CHECKPOINT_DIR / "manifest.json"


class CheckpointError(ValueError):
    """A checkpoint is missing or unreadable (the message is one sentence)."""


@dataclass(frozen=True, eq=False)
class Checkpoint:
    """A trained network and what it was trained for.

    Attributes:
        dataset, category: what it was trained on.
        part_names: K part names in table order.
        mean_extents: (K, 3) metres, mean training extents (the scale head predicts relative to
            these).
        bins: the voting bins.
        net_config: the network's sizes.
        net: the network, in eval mode.
        record: training record (command, seed, revision, time, losses, validation).
    """

    dataset: str
    category: str
    part_names: tuple[str, ...]
    mean_extents: np.ndarray
    bins: BinSpec
    net_config: NetConfig
    net: PPFNet
    record: dict


def default_path(dataset: str, category: str) -> Path:
    """Where the committed checkpoint of a category lives."""
    return CHECKPOINT_DIR / dataset / f"{category}.pt"


def build_net(n_parts: int, bins: BinSpec, net_config: NetConfig) -> PPFNet:
    """A freshly initialised network for ``n_parts`` parts (seed torch before calling)."""
    return PPFNet(n_parts, bins.n_outputs, bins.radius_m, net_config)


def save_checkpoint(ckpt: Checkpoint, path: str | Path) -> None:
    """Write atomically (a temporary file renamed into place)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().clone() for k, v in ckpt.net.state_dict().items()}
    payload = {
        "format": 1,
        "dataset": ckpt.dataset,
        "category": ckpt.category,
        "part_names": list(ckpt.part_names),
        "mean_extents": ckpt.mean_extents.tolist(),
        "bins": dataclasses.asdict(ckpt.bins),
        "net_config": dataclasses.asdict(ckpt.net_config),
        "state_dict": state,
        "record": json.loads(json.dumps(ckpt.record)),
    }
    tmp = path.with_suffix(".tmp")
    torch.save(payload, tmp)
    tmp.replace(path)


def load_checkpoint(path: str | Path) -> Checkpoint:
    """Read a checkpoint; raises :class:`CheckpointError` with a sentence when it cannot."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(
            f"no PPF-Tracker checkpoint at {path}; train one with `ppfbench train`"
        )
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
        bins = BinSpec(**payload["bins"])
        net_config = NetConfig(**payload["net_config"])
        net = build_net(len(payload["part_names"]), bins, net_config)
        net.load_state_dict(payload["state_dict"])
    except Exception as exc:  # noqa: BLE001 - any corruption is the same user-facing error
        raise CheckpointError(f"{path} is not a readable PPF-Tracker checkpoint ({exc})") from exc
    net.eval()
    return Checkpoint(
        dataset=payload["dataset"],
        category=payload["category"],
        part_names=tuple(payload["part_names"]),
        mean_extents=np.asarray(payload["mean_extents"], np.float64),
        bins=bins,
        net_config=net_config,
        net=net,
        record=payload["record"],
    )


def update_manifest(key: str, entry: dict, manifest: Path = MANIFEST) -> None:
    """Set ``manifest[key] = entry`` (sorted keys, one entry per checkpoint)."""
    data = json.loads(manifest.read_text()) if manifest.is_file() else {}
    data[key] = entry
    manifest.parent.mkdir(parents=True, exist_ok=True)
    manifest.write_text(json.dumps(dict(sorted(data.items())), indent=2) + "\n")


def validation_rotation_deg(path: str | Path) -> float | None:
    """The rotation error (degrees) of a checkpoint's network on its validation frames, as the
    ``manifest.json`` beside it records it (:func:`update_manifest`); None where it records
    none. ``path`` is ``FOLDER/DATASET/CATEGORY.pt``."""
    path = Path(path)
    manifest = path.parent / "manifest.json"
    if not manifest.is_file():
        return None
    try:
        entry = json.loads(manifest.read_text()).get(f"{path.parent.name}/{path.stem}", {})
        value = entry.get("validation", {}).get("rotation_error_deg")
    except (ValueError, AttributeError):  # a manifest that is not ours: nothing to read
        return None
    return float(value) if isinstance(value, int | float) else None


def checkpoint_part_names(path: str | Path) -> tuple[str, ...]:
    """The part names a checkpoint was trained on (read without building its network).

    Raises:
        CheckpointError: no such file, or not a checkpoint.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no PPF-Tracker checkpoint at {path}")
    return _part_names(str(path), path.stat().st_mtime_ns)


@functools.lru_cache(maxsize=64)
def _part_names(path: str, mtime_ns: int) -> tuple[str, ...]:
    """Read once per file version: every PPF row of an evaluation checks the same files."""
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
        return tuple(payload["part_names"])
    except Exception as exc:  # noqa: BLE001 - any corruption is the same user-facing error
        raise CheckpointError(f"{path} is not a readable PPF-Tracker checkpoint ({exc})") from exc


def check_store_checkpoints(
    options: dict, dataset: str, parts: dict[str, tuple[str, ...]], store: str
) -> None:
    """Before an evaluation: every category of the store has a checkpoint in the folder of
    ``options["checkpoints"]`` (None: the committed one) that knows the category's parts.

    Raises:
        CheckpointError: naming the ``ppfbench train`` command that makes the missing one.
    """
    folder = Path(options.get("checkpoints") or CHECKPOINT_DIR)
    for category, names in sorted(parts.items()):
        path = folder / dataset / f"{category}.pt"
        make = (
            f"make one with `ppfbench train --data {store} --category {category} "
            f"--out CKPTS/{dataset}/{category}.pt` (a store with {category} train videos) and "
            "evaluate with `--checkpoints CKPTS`"
        )
        if not path.is_file():
            raise CheckpointError(
                f"no PPF-Tracker checkpoint for {dataset}/{category} ({path}); {make}"
            )
        known = checkpoint_part_names(path)
        unknown = [n for n in names if n not in known]
        if unknown:
            raise CheckpointError(
                f"the {dataset}/{category} checkpoint ({path}) has no part named "
                f"{', '.join(unknown)} (it knows {', '.join(known)}); {make}"
            )
