"""Procedural laptops: a base with a keyboard and a touchpad, and a lid with a bezel and a screen.

Canonical frame (the root link ``base``): x along the hinge, y towards the user (the front edge
of the base at +y, the hinge at -y), z up; the base's bottom lies on z = 0 and the object is
centred in x and y. One revolute joint, ``lid``, about +x at the top back edge of the base:
q = 0 is closed (the lid lying face down on the base, just clear of it), positive values open it.

The lid link's frame sits on the hinge axis; in it the closed lid spans y in [0, depth] and z in
[gap, gap + lid thickness], with the screen on its lower face.
"""

from __future__ import annotations

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.procedural.assembly import MovingPart, assemble
from datasets.spec import ObjectSpec


def _params(rng: np.random.Generator) -> dict:
    width = float(rng.uniform(0.29, 0.39))
    depth = float(np.clip(width * rng.uniform(0.62, 0.72), 0.195, 0.265))
    return {
        "width": width,
        "depth": depth,
        "base_thickness": float(rng.uniform(0.013, 0.024)),
        "lid_thickness": float(rng.uniform(0.0045, 0.0095)),
        "corner_radius": float(rng.uniform(0.003, 0.012)),
        "lid_gap": float(rng.uniform(0.001, 0.002)),
        "keyboard_width_frac": float(rng.uniform(0.80, 0.90)),
        "keyboard_depth_frac": float(rng.uniform(0.36, 0.46)),
        "keyboard_back_margin_frac": float(rng.uniform(0.05, 0.09)),
        "key_rows": int(rng.integers(5, 7)),
        "key_cols": int(rng.integers(12, 16)),
        "key_gap": float(rng.uniform(0.0015, 0.003)),
        "well_depth": float(rng.uniform(0.0012, 0.0025)),
        "key_drop": float(rng.uniform(0.0002, 0.0008)),
        "spacebar_frac": float(rng.uniform(0.3, 0.5)),
        "touchpad_width_frac": float(rng.uniform(0.28, 0.42)),
        "touchpad_depth_frac": float(rng.uniform(0.55, 0.75)),
        "touchpad_raise": 0.0003,
        "bezel": float(rng.uniform(0.006, 0.016)),
        "chin_ratio": float(rng.uniform(1.0, 2.2)),
        "screen_recess": float(rng.uniform(0.0006, 0.0015)),
        "open_limit": float(rng.uniform(1.95, 2.35)),
    }


def _keys(
    p: dict, well_lo: np.ndarray, well_hi: np.ndarray, z0: float, z1: float
) -> trimesh.Trimesh:
    """Key caps as boxes filling the keyboard well; the front row has a spacebar."""
    rows, cols, gap = p["key_rows"], p["key_cols"], p["key_gap"]
    pitch_x = (well_hi[0] - well_lo[0] - gap) / cols
    pitch_y = (well_hi[1] - well_lo[1] - gap) / rows
    lo, hi = [], []
    for r in range(rows):
        y0 = well_lo[1] + gap + r * pitch_y
        y1 = y0 + pitch_y - gap
        if r < rows - 1:
            spans = [(c, c + 1) for c in range(cols)]
        else:
            n_space = max(3, round(p["spacebar_frac"] * cols))
            left = (cols - n_space) // 2
            spans = [(c, c + 1) for c in range(left)]
            spans += [(left, left + n_space)]
            spans += [(c, c + 1) for c in range(left + n_space, cols)]
        for c0, c1 in spans:
            x0 = well_lo[0] + gap + c0 * pitch_x
            x1 = well_lo[0] + c1 * pitch_x
            lo.append((x0, y0, z0))
            hi.append((x1, y1, z1))
    return P.boxes_between(np.array(lo), np.array(hi))


def _base(p: dict) -> trimesh.Trimesh:
    w, d, t, r = p["width"], p["depth"], p["base_thickness"], p["corner_radius"]
    z_well = t - p["well_depth"]
    plate = P.rounded_plate(w, d, z_well, r, center=(0.0, 0.0, z_well / 2))
    kw, kd = w * p["keyboard_width_frac"], d * p["keyboard_depth_frac"]
    ky = -d / 2 + d * p["keyboard_back_margin_frac"] + kd / 2
    outer = P.rounded_rect_outline(w, d, r)
    inner = P.rounded_rect_outline(kw, kd, 0.0015) + np.array([0.0, ky])
    deck = P.ring(outer, inner, z_well, t)
    well_lo = np.array([-kw / 2, ky - kd / 2])
    well_hi = np.array([kw / 2, ky + kd / 2])
    keys = _keys(p, well_lo, well_hi, z_well, t - p["key_drop"])
    front = d / 2 - (ky + kd / 2)
    tw, td = w * p["touchpad_width_frac"], front * p["touchpad_depth_frac"]
    raise_ = p["touchpad_raise"]
    pad = P.rounded_plate(
        tw, td, raise_, 0.004, center=(0.0, ky + kd / 2 + front / 2, t + raise_ / 2)
    )
    return P.merge([plate, deck, pad, keys])


def _lid(p: dict) -> trimesh.Trimesh:
    """The lid in its link frame: hinge on the x axis, closed lid over y in [0, depth]."""
    w, d, t, r = p["width"], p["depth"], p["lid_thickness"], p["corner_radius"]
    z0, recess = p["lid_gap"], p["screen_recess"]
    centre = np.array([0.0, d / 2])
    cover = P.rounded_plate(
        w, d, t - recess, r, center=(0.0, d / 2, z0 + recess + (t - recess) / 2)
    )
    bezel, chin = p["bezel"], p["bezel"] * p["chin_ratio"]
    sw, sd = w - 2 * bezel, d - bezel - chin
    screen_centre = np.array([0.0, chin + sd / 2])
    outer = P.rounded_rect_outline(w, d, r) + centre
    inner = P.rounded_rect_outline(sw, sd, 0.001) + screen_centre
    frame = P.ring(outer, inner, z0, z0 + recess)
    screen = P.box((sw, sd, recess / 2), center=(0.0, screen_centre[1], z0 + recess * 0.75))
    return P.merge([cover, frame, screen])


def make(rng: np.random.Generator, instance_id: int) -> ObjectSpec:
    """One procedural laptop, a :data:`~datasets.procedural.registry.Maker`.

    Returns:
        Links ``base`` (root) and ``lid``; one revolute joint ``lid_hinge`` with limits
        [0, open_limit] radians.
    """
    p = _params(rng)
    base, lid = _base(p), _lid(p)
    hinge = np.array([0.0, -p["depth"] / 2, p["base_thickness"]])
    lid_part = MovingPart(
        "lid", lid, "lid_hinge", "revolute", (1.0, 0.0, 0.0), p["open_limit"], hinge
    )
    return assemble("laptop", instance_id, "base", base, [lid_part], p)
