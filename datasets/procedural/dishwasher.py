"""Procedural dishwashers: a tub open at the front on a kick-plate base, and a drop-down door.

Canonical frame (the root link ``body``): x along the door hinge (across the front), y towards
the user (the door at +y), z up; the base stands on z = 0 and the object is centred in x and y.
One revolute joint, ``door_hinge``, about -x along the door's bottom front edge: q = 0 is closed
and positive values drop the door outward and down, to about horizontal at the upper limit.

The door link's frame sits on the hinge axis; in it the closed door spans y in
[-door thickness, 0] (front face on y = 0, with the handle and control panel in front of it) and
z in [0, door height]. Its inner liner reaches back into the tub's opening when closed.
"""

from __future__ import annotations

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.procedural.assembly import MovingPart, assemble
from datasets.spec import ObjectSpec

_HANDLES = ("bar", "square_bar", "lip")
_HANDLE_PROTRUSION = {"bar": (0.03, 0.045), "square_bar": (0.03, 0.045), "lip": (0.015, 0.025)}


def _params(rng: np.random.Generator) -> dict:
    handle = str(rng.choice(_HANDLES))
    return {
        "width": float(rng.uniform(0.56, 0.64)),
        "height": float(rng.uniform(0.81, 0.89)),
        "depth": float(rng.uniform(0.56, 0.64)),
        "wall": float(rng.uniform(0.012, 0.025)),
        "kick_height": float(rng.uniform(0.08, 0.13)),
        "kick_recess": float(rng.uniform(0.02, 0.05)),
        "door_thickness": float(rng.uniform(0.04, 0.07)),
        "door_gap": float(rng.uniform(0.002, 0.004)),
        "liner_depth": float(rng.uniform(0.01, 0.03)),
        "handle_style": handle,
        "handle_protrusion": float(rng.uniform(*_HANDLE_PROTRUSION[handle])),
        "handle_width_frac": float(rng.uniform(0.45, 0.85)),
        "panel_height": float(rng.uniform(0.06, 0.11)),
        "panel_protrusion": float(rng.uniform(0.004, 0.008)),
        "n_buttons": int(rng.integers(2, 7)),
        "has_display": bool(rng.random() < 0.5),
        "n_racks": int(rng.integers(1, 3)),
        "rack_wires": int(rng.integers(4, 9)),
        "open_limit": float(rng.uniform(1.38, 1.57)),
    }


def _rack(x_half: float, y0: float, y1: float, z: float, wires: int) -> list[trimesh.Trimesh]:
    """A dish rack: a rectangular frame of square wires with cross wires and a low rim."""
    s = 0.005
    bars = [
        P.box_between((-x_half, y0, z), (x_half, y0 + s, z + s)),
        P.box_between((-x_half, y1 - s, z), (x_half, y1, z + s)),
        P.box_between((-x_half, y0 + s, z), (-x_half + s, y1 - s, z + s)),
        P.box_between((x_half - s, y0 + s, z), (x_half, y1 - s, z + s)),
        P.box_between((-x_half, y0, z + 0.06), (x_half, y0 + s, z + 0.06 + s)),
        P.box_between((-x_half, y1 - s, z + 0.06), (x_half, y1, z + 0.06 + s)),
    ]
    for x in np.linspace(-x_half + s, x_half - 2 * s, wires):
        bars.append(P.box_between((x, y0 + s, z), (x + s, y1 - s, z + s)))
    for x in (-x_half, x_half - s):
        for y in (y0, y1 - s):
            bars.append(P.box_between((x, y, z + s), (x + s, y + s, z + 0.06)))
    return bars


def _spray_arm(y: float, z: float, length: float) -> list[trimesh.Trimesh]:
    hub = P.cylinder(0.02, 0.02, center=(0.0, y, z + 0.01), sections=12)
    arm = P.box((length, 0.035, 0.012), center=(0.0, y, z + 0.026))
    return [hub, arm]


def _body(p: dict, body_depth: float) -> trimesh.Trimesh:
    """The body; its open front on y = 0, the back at -body_depth."""
    w, h, wall, kick = p["width"], p["height"], p["wall"], p["kick_height"]
    base = P.box_between((-w / 2, -body_depth, 0.0), (w / 2, -p["kick_recess"], kick))
    tub = P.open_box((w, body_depth, h - kick), wall, "+y", (0.0, -body_depth / 2, (h + kick) / 2))
    parts = [base, tub]
    inner_half = w / 2 - wall - 0.02
    y_back = -body_depth + wall + 0.015
    y_front = -(p["liner_depth"] + 0.03)
    floor = kick + wall
    rack_z = [floor + 0.07, floor + 0.55 * (h - floor)][: p["n_racks"]]
    for z in rack_z:
        parts += _rack(inner_half, y_back, y_front, z, p["rack_wires"])
        parts += _spray_arm((y_back + y_front) / 2, z - 0.05, 0.7 * 2 * inner_half)
    return P.merge(parts)


def _door(p: dict) -> trimesh.Trimesh:
    """The door in its link frame (front face y = 0, bottom z = 0, hinge on the x axis)."""
    w, wall, gap = p["width"] - 0.004, p["wall"], p["door_gap"]
    t = p["door_thickness"]
    h = p["height"] - p["kick_height"] - gap
    slab = P.box_between((-w / 2, -t, 0.0), (w / 2, 0.0, h))
    # Inner liner: fits inside the tub opening with a clearance, clear of the tub floor.
    lx = p["width"] / 2 - wall - 0.006
    liner = P.box_between((-lx, -t - p["liner_depth"], wall + 0.006), (lx, -t, h - wall - 0.006))
    parts = [slab, liner]
    # Control panel strip along the top of the front face, with buttons and maybe a display.
    ph, pp = p["panel_height"], p["panel_protrusion"]
    parts.append(P.box_between((-w / 2 + 0.005, 0.0, h - ph), (w / 2 - 0.005, pp, h - 0.004)))
    zc = h - ph / 2 - 0.002
    xs = np.linspace(0.05, 0.05 + 0.035 * (p["n_buttons"] - 1), p["n_buttons"])
    for x in xs:
        parts.append(P.cylinder(0.008, 0.006, center=(x, pp + 0.002, zc), axis="y", sections=12))
    if p["has_display"]:
        parts.append(P.box_between((-0.16, pp, zc - 0.015), (-0.04, pp + 0.002, zc + 0.015)))
    # Handle just below the panel.
    hw = w * p["handle_width_frac"] / 2
    hp = p["handle_protrusion"]
    zh = h - ph - 0.04
    style = p["handle_style"]
    if style == "lip":
        parts.append(P.box_between((-hw, 0.0, zh - 0.012), (hw, hp, zh)))
        parts.append(P.box_between((-hw, hp - 0.005, zh - 0.03), (hw, hp, zh - 0.012)))
    else:
        r = 0.008 if style == "bar" else 0.007
        for x in (-hw + 0.02, hw - 0.02):
            parts.append(
                P.box_between((x - 0.007, 0.0, zh - 0.007), (x + 0.007, hp - r, zh + 0.007))
            )
        if style == "bar":
            parts.append(P.bar((-hw, hp - r, zh), (hw, hp - r, zh), r, sections=12))
        else:
            parts.append(P.box_between((-hw, hp - 2 * r, zh - r), (hw, hp, zh + r)))
    return P.merge(parts)


def make(rng: np.random.Generator, instance_id: int) -> ObjectSpec:
    """One procedural dishwasher, a :data:`~datasets.procedural.registry.Maker`.

    Returns:
        Links ``body`` (root) and ``door``; one revolute joint ``door_hinge``, limits
        [0, open_limit] radians.
    """
    p = _params(rng)
    front = max(p["handle_protrusion"], p["panel_protrusion"] + 0.008)
    body_depth = p["depth"] - p["door_gap"] - p["door_thickness"] - front
    p["body_depth"] = body_depth
    body, door = _body(p, body_depth), _door(p)
    hinge = np.array([0.0, p["door_gap"] + p["door_thickness"], p["kick_height"] + p["door_gap"]])
    door_part = MovingPart(
        "door", door, "door_hinge", "revolute", (-1.0, 0.0, 0.0), p["open_limit"], hinge
    )
    return assemble("dishwasher", instance_id, "body", body, [door_part], p)
