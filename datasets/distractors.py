"""Clutter on the support: a few everyday-sized boxes and cylinders near the object."""

from __future__ import annotations

import numpy as np
import trimesh

from datasets.render.base import MeshArrays


def make_distractors(
    rng: np.random.Generator, n: int, centre_xy: np.ndarray, keep_out: float, spread: float
) -> list[MeshArrays]:
    """``n`` objects standing on the plane z = 0, world frame.

    Args:
        rng: the video's generator.
        n: how many.
        centre_xy: (2,) metres, the object's centre on the support.
        keep_out: metres; no distractor's centre comes closer to the object's centre.
        spread: metres; distractors lie within ``keep_out + spread`` of the object's centre.
    """
    out = []
    for _ in range(n):
        size = rng.uniform(0.03, 0.10, size=3)
        if rng.random() < 0.5:
            mesh = trimesh.creation.box(size)
        else:
            mesh = trimesh.creation.cylinder(radius=size[0] / 2, height=size[2], sections=24)
        angle = rng.uniform(0, 2 * np.pi)
        dist = keep_out + max(size[:2]) / 2 + rng.uniform(0, spread)
        rot = trimesh.transformations.rotation_matrix(rng.uniform(0, 2 * np.pi), [0, 0, 1])
        mesh.apply_transform(rot)
        offset = [*(centre_xy + dist * np.array([np.cos(angle), np.sin(angle)])), size[2] / 2]
        mesh.apply_translation(offset)
        out.append(MeshArrays(np.asarray(mesh.vertices), np.asarray(mesh.faces, np.int32)))
    return out
