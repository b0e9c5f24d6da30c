"""Read a ReArt JSON file and check its values one at a time.

Each reader takes the value, the file it came from and the key it sits under, and either returns
the value in its checked form or raises :class:`~datasets.reart_errors.ReartImportError` naming
the file and the key.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from datasets.reart_errors import fail
from geometry.rigid import make_pose, orthonormalise


def load_json(path: Path):
    """The parsed content of the JSON file ``path``."""
    if not path.is_file():
        fail(f"{path} does not exist")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        fail(f"{path} is not valid JSON ({exc})")


def first_key(data: dict, keys: tuple[str, ...]) -> str | None:
    """The first of ``keys`` that ``data`` holds, else None."""
    for key in keys:
        if key in data:
            return key
    return None


def number(value, path: Path, key: str, positive: bool = False) -> float:
    """A finite number (an int or a float, not a bool), positive when asked."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        fail(f"{path}: {key} is not a finite number")
    if positive and value <= 0:
        fail(f"{path}: {key} must be positive")
    return float(value)


def positive_int(value, path: Path, key: str) -> int:
    """A positive integer (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
        fail(f"{path}: {key} is not a positive integer")
    return int(value)


def array(value, shape: tuple[int, ...], path: Path, key: str) -> np.ndarray:
    """A float64 array of exactly ``shape``, every entry finite."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != shape or not np.all(np.isfinite(arr)):
        fail(f"{path}: {key} is not a list of {'x'.join(map(str, shape))} finite numbers")
    return arr


def rigid(value, path: Path, key: str) -> np.ndarray:
    """(4, 4) float64 rigid transform; the rotation is re-orthonormalised (tolerance 1e-3)."""
    m = array(value, (4, 4), path, key)
    rot = m[:3, :3]
    if (
        np.abs(rot.T @ rot - np.eye(3)).max() > 1e-3
        or np.linalg.det(rot) <= 0
        or np.abs(m[3] - [0, 0, 0, 1]).max() > 1e-9
    ):
        fail(f"{path}: {key} is not a rigid transform (rotation with determinant +1, 0 0 0 1)")
    return make_pose(orthonormalise(rot), m[:3, 3])


def polygons(value, path: Path, key: str) -> tuple[np.ndarray, ...]:
    """A segmentation: one polygon, several, or COCO flat lists.

    Returns:
        One (V, 2) float64 array of [x, y] pixel vertices (x = column, y = row) per polygon,
        V >= 3.
    """
    if not isinstance(value, list) or not value:
        fail(f"{path}: {key} is not a non-empty list of polygons")
    first = value[0]
    if isinstance(first, list) and len(first) == 2 and all(_is_number(v) for v in first):
        return (_polygon(value, path, key),)  # one polygon of [x, y] vertices
    return tuple(_polygon(p, path, f"{key}[{i}]") for i, p in enumerate(value))


def _polygon(value, path: Path, key: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    if arr is not None and arr.ndim == 1 and len(arr) % 2 == 0:
        arr = arr.reshape(-1, 2)  # COCO's flat list
    if arr is None or arr.ndim != 2 or arr.shape[1] != 2 or not np.all(np.isfinite(arr)):
        fail(f"{path}: {key} is not a polygon of [x, y] pixel coordinates")
    if len(arr) < 3:
        fail(f"{path}: {key} is a polygon of fewer than 3 vertices")
    return arr


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)
