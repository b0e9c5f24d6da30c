"""The validation curve of a training run, drawn beside its checkpoint (``CATEGORY.curve.png``)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402


def plot_curve(entry: dict, path: str | Path, title: str) -> Path:
    """Rotation error, centre error and mask accuracy against steps (minutes on the top axis),
    with the targets and the reference the votes start from as dashed lines.

    Args:
        entry: a manifest entry (``curve``: points with ``step``, ``minutes``,
            ``rotation_error_deg``, ``centre_error_m``, ``mask_accuracy``; ``targets``;
            ``validation`` with the reference sizes).
        path: the PNG to write (atomically).
    """
    curve = entry["curve"]
    steps = [p["step"] for p in curve]
    targets, v = entry["targets"], entry["validation"]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), constrained_layout=True)
    panels = (
        ("rotation_error_deg", "rotation error (deg)", 1.0, v["reference_rotation_deg"]),
        ("centre_error_m", "centre error (cm)", 100.0, 100 * v["reference_translation_m"]),
        ("mask_accuracy", "mask accuracy", 1.0, None),
    )
    per_step = curve[-1]["minutes"] / max(curve[-1]["step"], 1)
    for ax, (key, label, scale, reference) in zip(axes, panels, strict=True):
        ax.plot(steps, [scale * p[key] for p in curve], "o-", ms=3, label="validation")
        if key in targets:
            ax.axhline(scale * targets[key], color="tab:green", ls="--", label="target")
        if reference is not None:
            ax.axhline(reference, color="tab:red", ls=":", label="reference given")
        ax.set_xlabel("optimiser steps")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if len(curve) > 1 and per_step > 0:
            top = ax.secondary_xaxis(
                "top", functions=(lambda s: s * per_step, lambda m: m / per_step)
            )
            top.set_xlabel("minutes (mean rate)")
    axes[0].legend(fontsize=8)
    fig.suptitle(
        f"{title}: {entry['steps']} steps, {entry['train_seconds'] / 60:.0f} min, "
        f"{entry['validation']['frames']} validation frames",
        fontsize=10,
    )
    path = Path(path)
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=90)
    plt.close(fig)
    tmp.replace(path)
    return path
