"""Procedural small desk scissors (10-18 cm): two blades with handles of unequal rings or loops.

Canonical frame (the root link ``blade_a``): the scissors lie flat on the table, blades in the xy
plane with the tips towards +x and the handles at -x, z up (the thickness direction); the closed
scissors rest on z = 0 and are centred in x and y. ``blade_a`` (the lower layer) carries its
cutting blade on the -y side of the pivot and its handle on the +y side; ``blade_b`` (the upper
layer, with the pivot screw head) is its mirror image in y. The blade layers are stacked in z
with a small gap, so the blades never interpenetrate at any angle.

One revolute joint, ``pivot``, about +z through the screw: q = 0 is closed (the blades
overlapping) and positive values open the scissors (blade b's tip swings to +y, its handle to
-y, away from blade a's), up to ``open_limit`` (0.7-1.05 rad). The ``blade_b`` link's frame sits
on the pivot axis at the bottom of blade a.

Handle styles, unlike the PM-Videos scissors: a small thumb ring and a larger finger ring
(``sized``), a thumb ring and an elongated finger loop (``loop``), or two loops of different
sizes (``double_loop``); the thumb ring is on either blade. Metal handles lie in their blade's
layer; moulded plastic handles (``plastic``) are thicker and fill the whole stack height, so the
scissors rest on both handles (the handles only move apart as the scissors open).
"""

from __future__ import annotations

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.spec import JointSpec, LinkSpec, ObjectSpec

_STYLES = ("sized", "loop", "double_loop")


def _params(rng: np.random.Generator) -> dict:
    length = float(rng.uniform(0.10, 0.18))
    scale = length / 0.14
    blade_frac = float(rng.uniform(0.42, 0.55))
    style = str(rng.choice(_STYLES))
    material = str(rng.choice(("metal", "plastic")))
    rounded = bool(rng.random() < 0.4)
    thumb = float(rng.uniform(0.0095, 0.0125) * np.sqrt(min(scale, 1.15)))
    boss = float(rng.uniform(0.004, 0.0065) * np.sqrt(scale))
    # Ring outer semi-axes (along x, along y) of the thumb and finger handles.
    if style == "sized":
        finger_y = thumb * float(rng.uniform(1.2, 1.5))
        thumb_axes, finger_axes = (thumb, thumb), (finger_y, finger_y)
    elif style == "loop":
        finger_y = thumb * float(rng.uniform(0.9, 1.15))
        thumb_axes = (thumb, thumb)
        finger_axes = (finger_y * float(rng.uniform(1.7, 2.4)), finger_y)
    else:
        finger_y = thumb * float(rng.uniform(1.0, 1.25))
        thumb_axes = (thumb * float(rng.uniform(1.25, 1.5)), thumb)
        finger_axes = (finger_y * float(rng.uniform(1.6, 2.3)), finger_y)
    # A handle must leave room for a shank between the pivot boss and itself.
    max_ax = 0.5 * (length * (1 - blade_frac) - boss - 0.008)
    thumb_axes = (min(thumb_axes[0], max_ax), thumb_axes[1])
    finger_axes = (min(finger_axes[0], max_ax), finger_axes[1])
    wall_range = (0.0022, 0.0032) if material == "metal" else (0.0035, 0.005)
    return {
        "length": length,
        "blade_frac": blade_frac,
        "blade_width": float(rng.uniform(0.007, 0.011) * scale),
        "tip_style": "rounded" if rounded else "pointed",
        "tip_width": float(rng.uniform(0.0025, 0.004) if rounded else rng.uniform(0.0005, 0.0012)),
        "taper_power": float(rng.uniform(1.2, 2.2)),
        "edge_offset": float(rng.uniform(0.0004, 0.0012)),
        "thickness_a": float(rng.uniform(0.0012, 0.0022)),
        "thickness_b": float(rng.uniform(0.0012, 0.0022)),
        "layer_gap": 0.0003,
        "boss_radius": boss,
        "screw_radius": float(boss * rng.uniform(0.45, 0.65)),
        "shank_width": float(rng.uniform(0.004, 0.0065)),
        "handle_style": style,
        "handle_material": material,
        "thumb_on": str(rng.choice(("a", "b"))),
        "thumb_axes": [float(v) for v in thumb_axes],
        "finger_axes": [float(v) for v in finger_axes],
        "ring_wall": float(min(rng.uniform(*wall_range), 0.4 * min(*thumb_axes, *finger_axes))),
        "ring_spacing": float(rng.uniform(0.001, 0.004)),
        "open_limit": float(rng.uniform(0.7, 1.05)),
    }


def _blade_outline(p: dict) -> np.ndarray:
    """The blade's outline (N, 2), blade on +y: cutting edge on y = -edge_offset, tip at +x."""
    lb = p["length"] * p["blade_frac"]
    e, w, wt, k = p["edge_offset"], p["blade_width"], p["tip_width"], p["taper_power"]
    heel = p["boss_radius"]
    if p["tip_style"] == "rounded":
        r = wt / 2
        x_end = lb - r
        angles = np.linspace(-np.pi / 2, np.pi / 2, 7)
        tip = np.c_[x_end + r * np.cos(angles), -e + r + r * np.sin(angles)]
    else:
        x_end = lb
        tip = np.array([[lb, -e]])
    xs = np.linspace(0.0, x_end, 12)
    back = -e + wt + (w - wt) * (1 - (xs / x_end) ** k)
    top = np.c_[xs[::-1], back[::-1]][1:] if p["tip_style"] == "rounded" else np.c_[xs, back][::-1]
    return np.concatenate([tip, top, [[-heel, 0.8 * back[0]], [-heel, -e]]])


def _half(
    p: dict, axes: tuple[float, float], z0: float, z1: float, zr: tuple[float, float]
) -> trimesh.Trimesh:
    """A blade with its handle on -y: blade layer z0..z1, handle ring zr[0]..zr[1]."""
    ax, ay = axes
    lb = p["length"] * p["blade_frac"]
    centre = np.array([-(p["length"] - lb - ax), -(ay + p["ring_spacing"] / 2)])
    wall = p["ring_wall"]
    outer = P.ellipse_outline(ax, ay, 32)
    inner = P.ellipse_outline(ax - wall, ay - wall, 32)
    ring = P.translated(P.ring(outer, inner, zr[0], zr[1]), (*centre, 0.0))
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
    """One procedural pair of small scissors.

    Args:
        rng: the generator every shape parameter is drawn from.
        instance_id: the instance id recorded in the spec.

    Returns:
        Links ``blade_a`` (root) and ``blade_b``; one revolute joint ``pivot`` about +z with
        limits [0, open_limit] radians.
    """
    p = _params(rng)
    ta, tb, gap = p["thickness_a"], p["thickness_b"], p["layer_gap"]
    top = ta + gap + tb
    thumb, finger = tuple(p["thumb_axes"]), tuple(p["finger_axes"])
    axes_a, axes_b = (thumb, finger) if p["thumb_on"] == "a" else (finger, thumb)
    plastic = p["handle_material"] == "plastic"
    ring_a = (0.0, top) if plastic else (0.0, ta)
    ring_b = (0.0, top) if plastic else (ta + gap, top)
    blade_a = P.mirrored_y(_half(p, axes_a, 0.0, ta, ring_a))
    blade_b = _half(p, axes_b, ta + gap, top, ring_b)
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
        axis=(0.0, 0.0, 1.0),
        lower=0.0,
        upper=p["open_limit"],
    )
    links = (LinkSpec("blade_a", "blade_a", (blade_a,)), LinkSpec("blade_b", "blade_b", (blade_b,)))
    return ObjectSpec("scissors", instance_id, links, (joint,), params=p)
