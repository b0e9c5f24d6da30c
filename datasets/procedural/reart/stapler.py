"""Procedural desk staplers: a base plate with an anvil, and a hinged top arm with its magazine.

Canonical frame (the root link ``base``): y along the stapler, from the hinge at the back (-y) to
the rounded front (+y); x across it; z up; the base's bottom lies on z = 0 and the closed stapler
is centred in x and y. One revolute joint, ``arm_hinge``, about +x through the hinge pin at the
back: q = 0 is closed (the arm lying along the base, its nose a paper's gap above the anvil) and
positive values lift the arm's front, up to ``open_limit`` (0.5-1.2 rad).

The base is a plate with a rounded (or round) front, the anvil plate under the arm's nose, and at
the back a hinge block and two cheeks that carry the pin. The arm is a cover, high at the back and
sloping down to a round nose, over a narrower magazine channel; its knuckle is a ring around the
pin (with clearance) between the cheeks, so arm and base never touch at any angle in the limits.

The arm link's frame sits on the hinge axis, in the middle of the arm's width; in it the closed
arm reaches forward along +y, its underside at z = -(knuckle radius).
"""

from __future__ import annotations

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.procedural.assembly import MovingPart, assemble
from datasets.spec import ObjectSpec

# (x, y, z) -> (z, x, y): a profile drawn in xy (as the stapler's y, z) and extruded along z
# becomes a side profile in the yz plane extruded along x (a cyclic permutation, so a rotation).
_XY_TO_YZ = np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)


def _params(rng: np.random.Generator) -> dict:
    length = float(rng.uniform(0.12, 0.20))
    scale = length / 0.16
    width = float(np.clip(rng.uniform(0.03, 0.042) * scale, 0.026, 0.05))
    cheek, cheek_gap = float(rng.uniform(0.0015, 0.0025)), 0.0006
    r_out = float(rng.uniform(0.003, 0.0045))
    foot = bool(rng.random() < 0.5)
    return {
        "length": length,
        "width": width,
        "base_thickness": float(rng.uniform(0.005, 0.009)),
        "front_style": str(rng.choice(("round", "rounded"))),
        "front_radius_frac": float(rng.uniform(0.25, 0.42)),
        "back_radius": float(rng.uniform(0.001, 0.004)),
        "foot": foot,
        "foot_height": float(rng.uniform(0.001, 0.002)) if foot else 0.0,
        "anvil_length": float(rng.uniform(0.022, 0.034)),
        "anvil_width_frac": float(rng.uniform(0.45, 0.65)),
        "anvil_thickness": float(rng.uniform(0.0006, 0.0012)),
        "paper_gap": float(rng.uniform(0.002, 0.005)),
        "knuckle_radius": r_out,
        "knuckle_bore": float(r_out * rng.uniform(0.5, 0.65)),
        "rear_length": float(rng.uniform(0.018, 0.028) * scale),
        "cheek_thickness": cheek,
        "cheek_gap": cheek_gap,
        "arm_width": float(rng.uniform(0.7, 0.9) * (width - 2 * (cheek + cheek_gap) - 0.002)),
        "arm_shortfall": float(rng.uniform(0.0, 0.006)),
        "magazine_height": float(rng.uniform(0.005, 0.009)),
        "magazine_width_frac": float(rng.uniform(0.6, 0.8)),
        "cover_height": float(rng.uniform(0.014, 0.024) * np.sqrt(scale)),
        "cover_front_frac": float(rng.uniform(0.45, 0.75)),
        "cover_taper_power": float(rng.uniform(1.3, 2.5)),
        "rear_round_frac": float(rng.uniform(0.3, 0.6)),
        "open_limit": float(rng.uniform(0.5, 1.2)),
    }


def _plate_outline(width: float, length: float, r_back: float, r_front: float) -> np.ndarray:
    """Counter-clockwise outline of the base plate: y from -length/2 to length/2, x centred."""
    hw, hl = width / 2, length / 2
    corners = (  # (centre x, centre y, radius, start angle) per corner, counter-clockwise
        (hw - r_front, hl - r_front, r_front, 0.0),
        (-hw + r_front, hl - r_front, r_front, np.pi / 2),
        (-hw + r_back, -hl + r_back, r_back, np.pi),
        (hw - r_back, -hl + r_back, r_back, 1.5 * np.pi),
    )
    points = []
    for k, (cx, cy, r, a0) in enumerate(corners):
        n = 8 if k < 2 else 3
        angles = np.linspace(a0, a0 + np.pi / 2, n)
        points.append(np.c_[cx + r * np.cos(angles), cy + r * np.sin(angles)])
    outline = np.concatenate(points)
    # A semicircular front gives one point twice (the two front corners meet on the centre line).
    keep = np.r_[True, np.linalg.norm(np.diff(outline, axis=0), axis=1) > 1e-9]
    return outline[keep]


def _geometry(p: dict) -> dict:
    """Derived positions (metres, base frame before centring): hinge axis, nose, heights."""
    length, width = p["length"], p["width"]
    z_top = p["foot_height"] + p["base_thickness"]
    axis_y = -length / 2 + p["rear_length"]
    axis_z = z_top + p["anvil_thickness"] + p["paper_gap"] + p["knuckle_radius"]
    arm_length = length / 2 - p["arm_shortfall"] - axis_y  # from the axis to the nose's front
    r_front = width / 2 if p["front_style"] == "round" else p["front_radius_frac"] * width
    return {
        "z_top": z_top,
        "axis_y": axis_y,
        "axis_z": axis_z,
        "arm_length": arm_length,
        "nose_y": arm_length - p["arm_width"] / 2,  # the nose's centre, in the hinge frame
        "r_front": r_front,
    }


def _base(p: dict, g: dict) -> trimesh.Trimesh:
    length, width, fh = p["length"], p["width"], p["foot_height"]
    z_top, axis_y, axis_z = g["z_top"], g["axis_y"], g["axis_z"]
    outline = _plate_outline(width, length, p["back_radius"], g["r_front"])
    parts = [P.prism(outline, fh, z_top)]
    if p["foot"]:
        inset = 0.0015
        foot = _plate_outline(
            width - 2 * inset,
            length - 2 * inset,
            max(p["back_radius"] - inset, 0.0005),
            g["r_front"] - inset,
        )
        parts.append(P.prism(foot, 0.0, fh + 0.0002))
    # The anvil under the nose, a thin stadium-ended plate.
    aw, al, at = p["anvil_width_frac"] * width, p["anvil_length"], p["anvil_thickness"]
    nose_y = axis_y + g["nose_y"]
    ay = min(nose_y - 0.15 * al, length / 2 - g["r_front"] + 0.2 * g["r_front"] - al / 2)
    parts.append(P.rounded_plate(aw, al, at, 0.45 * aw, center=(0.0, ay, z_top + at / 2)))
    # The hinge: a block behind the axis, two cheeks either side of the arm, the pin.
    r_out, r_pin = p["knuckle_radius"], p["knuckle_bore"] - 0.0004
    x_in = p["arm_width"] / 2 + p["cheek_gap"]
    x_out = x_in + p["cheek_thickness"]
    parts.append(
        P.box_between(
            (-width / 2 + 0.0015, -length / 2 + 0.0015, z_top),
            (width / 2 - 0.0015, axis_y - r_out - 0.0008, axis_z - 0.0005),
        )
    )
    for sign in (-1.0, 1.0):
        parts.append(
            P.box_between(
                (min(sign * x_in, sign * x_out), axis_y - r_out - 0.002, z_top),
                (max(sign * x_in, sign * x_out), axis_y + r_out + 0.002, axis_z + r_out + 0.0015),
            )
        )
    parts.append(P.cylinder(r_pin, 2 * x_out, center=(0.0, axis_y, axis_z), axis="x", sections=12))
    return P.merge(parts)


def _arm(p: dict, g: dict) -> trimesh.Trimesh:
    """The arm in its link frame: hinge axis on the x axis, the arm reaching along +y."""
    aw, r_out, r_in = p["arm_width"], p["knuckle_radius"], p["knuckle_bore"]
    nose_y = g["nose_y"]
    y_start = r_in + 0.4 * (r_out - r_in)  # everything but the knuckle ring clears the pin
    z_bottom = -r_out
    knuckle = P.annulus(r_in, r_out, aw, axis="x", sections=20)
    mh, mw = p["magazine_height"], p["magazine_width_frac"] * aw
    magazine = P.box_between((-mw / 2, y_start, z_bottom), (mw / 2, nose_y, z_bottom + mh))
    # The cover's side profile (y, z): high at the back with a rounded corner, sloping down.
    z0 = z_bottom + 0.5 * mh
    h_back, h_front = p["cover_height"], p["cover_front_frac"] * p["cover_height"]
    rc = p["rear_round_frac"] * h_back
    ys = np.linspace(y_start + rc, nose_y, 10)
    u = (ys - ys[0]) / (ys[-1] - ys[0])
    top = z0 + h_front + (h_back - h_front) * (1 - u ** p["cover_taper_power"])
    angles = np.linspace(np.pi / 2, np.pi, 6)[1:]
    corner = np.c_[y_start + rc + rc * np.cos(angles), z0 + h_back - rc + rc * np.sin(angles)]
    profile = np.concatenate([[[y_start, z0], [nose_y, z0]], np.c_[ys[::-1], top[::-1]], corner])
    cover = P.transformed(P.prism(profile, -aw / 2, aw / 2), _XY_TO_YZ)
    nose_h = z0 + h_front - z_bottom
    nose = P.cylinder(aw / 2, nose_h, center=(0.0, nose_y, z_bottom + nose_h / 2), sections=20)
    return P.merge([knuckle, magazine, cover, nose])


def make(rng: np.random.Generator, instance_id: int) -> ObjectSpec:
    """One procedural stapler, a :data:`~datasets.procedural.registry.Maker`.

    Returns:
        Links ``base`` (root) and ``arm``; one revolute joint ``arm_hinge`` about +x with limits
        [0, open_limit] radians.
    """
    p = _params(rng)
    g = _geometry(p)
    base, arm = _base(p, g), _arm(p, g)
    hinge = np.array([0.0, g["axis_y"], g["axis_z"]])
    arm_part = MovingPart(
        "arm", arm, "arm_hinge", "revolute", (1.0, 0.0, 0.0), p["open_limit"], hinge
    )
    return assemble("stapler", instance_id, "base", base, [arm_part], p)
