"""Procedural scissors: two tapered blades with ring handles, joined at a pivot screw.

Canonical frame (the root link ``blade_a``): the scissors lie flat on the table, blades in the xy
plane with the tips towards +x and the ring handles at -x, z up (the thickness direction); the
lower blade lies on z = 0 and the object is centred in x and y. ``blade_a`` (the lower layer)
carries its cutting blade on the +y side of the pivot and its ring handle on the -y side;
``blade_b`` (the upper layer, with the pivot screw head) is its mirror image in y. The two layers
are stacked in z with a small gap, so the parts never interpenetrate at any angle.

One revolute joint, ``pivot``, about -z through the screw: q = 0 is closed (the blades
overlapping) and positive values open the scissors (blade b's tip swings to -y, its ring to +y).
The ``blade_b`` link's frame sits on the pivot axis at the bottom of blade a.
"""

from __future__ import annotations

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.spec import JointSpec, LinkSpec, ObjectSpec

_RINGS = ("round", "oval")


def _params(rng: np.random.Generator) -> dict:
    length = float(rng.uniform(0.155, 0.245))
    scale = length / 0.2
    pointed = bool(rng.random() < 0.6)
    return {
        "length": length,
        "blade_frac": float(rng.uniform(0.45, 0.58)),
        "blade_width": float(rng.uniform(0.010, 0.016) * scale),
        "tip_style": "pointed" if pointed else "blunt",
        "tip_width": float(rng.uniform(0.0006, 0.0015) if pointed else rng.uniform(0.003, 0.005)),
        "taper_power": float(rng.uniform(1.2, 2.2)),
        "edge_offset": float(rng.uniform(0.0005, 0.0015)),
        "thickness_a": float(rng.uniform(0.0015, 0.003)),
        "thickness_b": float(rng.uniform(0.0015, 0.003)),
        "layer_gap": 0.0003,
        "boss_radius": float(rng.uniform(0.006, 0.009)),
        "screw_radius": float(rng.uniform(0.003, 0.0045)),
        "shank_width": float(rng.uniform(0.005, 0.009)),
        "ring_a": str(rng.choice(_RINGS)),
        "ring_b": str(rng.choice(_RINGS)),
        "ring_radius": float(rng.uniform(0.012, 0.018) * min(scale, 1.1)),
        "ring_wall": float(rng.uniform(0.003, 0.0055)),
        "oval_ratio": float(rng.uniform(1.2, 1.6)),
        "ring_spacing": float(rng.uniform(0.001, 0.006)),
        "open_limit": float(rng.uniform(0.75, 1.05)),
    }


def _ring_axes(p: dict, style: str) -> tuple[float, float]:
    """Outer semi-axes (along x, along y) of a ring handle, metres."""
    r = p["ring_radius"]
    return (r * p["oval_ratio"], r) if style == "oval" else (r, r)


def _blade_outline(p: dict) -> np.ndarray:
    """Blade a's outline (N, 2): cutting edge on y = -edge_offset, back edge tapering to the tip."""
    lb = p["length"] * p["blade_frac"]
    e, w, wt, k = p["edge_offset"], p["blade_width"], p["tip_width"], p["taper_power"]
    heel = p["boss_radius"]
    xs = np.linspace(0.0, lb, 12)
    back = -e + wt + (w - wt) * (1 - (xs / lb) ** k)
    top = np.c_[xs[::-1], back[::-1]]  # from the tip back to the pivot
    return np.concatenate([[[lb, -e]], top, [[-heel, 0.8 * back[0]], [-heel, -e]]])


def _half(p: dict, ring_style: str, z0: float, z1: float) -> trimesh.Trimesh:
    """Blade a's shape (blade on +y, ring on -y) between heights z0 and z1."""
    ax, ay = _ring_axes(p, ring_style)
    lb = p["length"] * p["blade_frac"]
    centre = np.array([-(p["length"] - lb - ax), -(ay + p["ring_spacing"] / 2)])
    wall = p["ring_wall"]
    if ring_style == "round":
        ring = P.annulus(ax - wall, ax, z1 - z0, center=(*centre, (z0 + z1) / 2), sections=32)
    else:
        outer = P.ellipse_outline(ax, ay, 32)
        inner = P.ellipse_outline(ax - wall, ay - wall, 32)
        ring = P.translated(P.ring(outer, inner, z0, z1), (*centre, 0.0))
    # Shank from the pivot to the ring, stopping inside the ring's wall.
    direction = centre / np.linalg.norm(centre)
    a_in, b_in = ax - wall, ay - wall
    phi = np.arctan2(-direction[1], -direction[0])
    r_in = a_in * b_in / np.hypot(b_in * np.cos(phi), a_in * np.sin(phi))
    end = centre - direction * (r_in + 0.5 * wall)
    shank = P.flat_bar((0.0, 0.0), end, p["shank_width"], z0, z1)
    blade = P.prism(_blade_outline(p), z0, z1)
    boss = P.cylinder(p["boss_radius"], z1 - z0, center=(0.0, 0.0, (z0 + z1) / 2), sections=20)
    return P.merge([blade, boss, shank, ring])


def make(rng: np.random.Generator, instance_id: int) -> ObjectSpec:
    """One procedural pair of scissors.

    Args:
        rng: the generator every shape parameter is drawn from.
        instance_id: the instance id recorded in the spec.

    Returns:
        Links ``blade_a`` (root) and ``blade_b``; one revolute joint ``pivot``, limits
        [0, open_limit] radians.
    """
    p = _params(rng)
    ta, tb, gap = p["thickness_a"], p["thickness_b"], p["layer_gap"]
    blade_a = _half(p, p["ring_a"], 0.0, ta)
    blade_b = P.mirrored_y(_half(p, p["ring_b"], ta + gap, ta + gap + tb))
    top = ta + gap + tb
    screw = P.cylinder(p["screw_radius"], 0.001, center=(0.0, 0.0, top + 0.0005), sections=16)
    blade_b = P.merge([blade_b, screw])
    offset = P.floor_centre_offset([blade_a, blade_b])
    blade_a = P.translated(blade_a, offset)
    joint = JointSpec(
        name="pivot",
        type="revolute",
        parent="blade_a",
        child="blade_b",
        origin_xyz=tuple(float(v) for v in offset),
        axis=(0.0, 0.0, -1.0),
        lower=0.0,
        upper=p["open_limit"],
    )
    links = (LinkSpec("blade_a", "blade_a", (blade_a,)), LinkSpec("blade_b", "blade_b", (blade_b,)))
    return ObjectSpec("scissors", instance_id, links, (joint,), params=p)
