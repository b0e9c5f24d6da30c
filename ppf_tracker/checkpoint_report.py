"""What checkpoint manifests say, one row per network: its training budget, its validation
figures against the targets (``training.TARGETS``), and whether its curve was still falling.

Pure functions over the manifests' JSON (``checkpoint.update_manifest`` writes them beside the
checkpoints); ``ppfbench checkpoints`` prints the rows.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ppf_tracker.training import CURVE_FIGURES, targets_met, targets_of


def curve_slope(curve: list[dict], figure: str, last_share: float = 0.25) -> float | None:
    """How fast ``figure`` still changed at the end of a training curve: the slope of the
    least-squares line through the curve's points in its last ``last_share`` of steps, per
    1000 steps (the figure's own unit: degrees, metres, a share).

    Args:
        curve: the manifest's ``curve``, dicts with ``step`` and the figures, steps rising.
        figure: e.g. ``"rotation_error_deg"``.
        last_share: in (0, 1]: the part of the steps, counted back from the last point.

    Returns:
        None where fewer than two points fall in that part.
    """
    points = [(c["step"], c[figure]) for c in curve if c.get(figure) is not None]
    if len(points) < 2:
        return None
    steps, values = np.array(points, float).T
    keep = steps >= steps[-1] * (1 - last_share)
    if keep.sum() < 2:
        return None
    return float(np.polyfit(steps[keep], values[keep], 1)[0] * 1000)


def manifest_rows(manifest: dict[str, dict]) -> list[dict]:
    """One row per network of a manifest (keys ``"<dataset>/<category>"``), sorted by key:
    ``network``, ``steps``, ``schedule_steps``, ``train_minutes``, the validation figures
    (:data:`training.CURVE_FIGURES`; None where not recorded), ``met`` (target name ->
    bool, from the figures) and ``rotation_per_1000_steps`` (:func:`curve_slope` over the
    last quarter of the curve)."""
    rows = []
    for key, entry in sorted(manifest.items()):
        dataset = key.split("/", 1)[0]
        validation = entry.get("validation") or {}
        figures = {name: validation.get(name) for name in CURVE_FIGURES}
        recorded = {k: v for k, v in figures.items() if v is not None}
        met = (
            targets_met(recorded, dataset)
            if set(targets_of(dataset)) <= set(recorded)
            else {name: False for name in targets_of(dataset)}
        )
        seconds = entry.get("train_seconds")
        rows.append(
            {
                "network": key,
                "steps": entry.get("steps"),
                "schedule_steps": entry.get("schedule_steps"),
                "train_minutes": None if seconds is None else seconds / 60,
                **figures,
                "met": met,
                "rotation_per_1000_steps": curve_slope(
                    entry.get("curve") or [], "rotation_error_deg"
                ),
            }
        )
    return rows


def folder_manifests(folder: str | Path) -> dict[str, dict]:
    """Every ``manifest.json`` under ``folder`` (one per dataset folder, or one at its top),
    merged; empty where there is none.

    Raises:
        ValueError: a manifest that is not JSON, or an entry that is not an object.
    """
    folder = Path(folder)
    merged: dict[str, dict] = {}
    for path in [folder / "manifest.json", *sorted(folder.glob("*/manifest.json"))]:
        if not path.is_file():
            continue
        try:
            manifest = json.loads(path.read_text())
        except ValueError as exc:
            raise ValueError(f"{path} is not JSON ({exc})") from None
        bad = (
            [k for k, v in manifest.items() if not isinstance(v, dict)]
            if isinstance(manifest, dict)
            else ["(the whole file)"]
        )
        if bad:
            raise ValueError(f"{path}: {bad[0]} is not a manifest entry (a JSON object)")
        merged.update(manifest)
    return merged
