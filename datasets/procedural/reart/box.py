"""Procedural hinged boxes (a jewellery box, a tin, a keepsake box): an open-top base and a lid.

Canonical frame (the root link ``base``): x along the hinge, y towards the front (the front wall
at +y, the hinge at the back, -y), z up; the base's bottom (its floor or its feet) lies on z = 0
and the closed object is centred in x and y. One revolute joint, ``lid_hinge``, about +x on the
back top edge of the base: q = 0 is closed (the lid resting on the walls, just clear of them) and
positive values open it, up to ``open_limit`` (1.6-2.2 rad, past the vertical).

Bases are square-cornered or rounded. Lids are either a plate with a plug lip underneath that
fits inside the walls (``plug``) or a plate that overhangs the front and sides with a skirt
hanging down outside them (``skirt``, square bases only). Some boxes have barrel hinges (knuckles
alternating between base and lid, the hinge axis a few millimetres behind the back wall), a
panel or a knob on the lid, feet, and a front clasp: a lift tab on the lid or a hasp on the lid
over a catch on the base.

The lid link's frame sits on the hinge axis, half the lid gap above the walls' top; in it the
closed lid spans y from the back wall's outer face (y = the hinge's setback, 0 without barrel
hinges) to the front, and z from half the gap up.
"""

from __future__ import annotations

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.procedural.assembly import MovingPart, assemble
from datasets.spec import ObjectSpec

_CLEARANCE = 0.0003  # what the plug lip keeps from the front wall at worst, metres


def _params(rng: np.random.Generator) -> dict:
    width = float(rng.uniform(0.06, 0.20))
    depth = float(np.clip(width * rng.uniform(0.6, 1.25), 0.06, 0.20))
    base_style = str(rng.choice(("square", "rounded")))
    lid_style = str(rng.choice(("plug", "skirt"))) if base_style == "square" else "plug"
    clasps = ("none", "tab", "hasp") if lid_style == "plug" else ("none", "tab")
    lid_top = str(rng.choice(("flat", "panel", "knob")))
    feet = bool(rng.random() < 0.35)
    p = {
        "width": width,
        "depth": depth,
        "height": float(rng.uniform(0.03, 0.12)),
        "base_style": base_style,
        "corner_radius": float(
            min(rng.uniform(0.004, 0.02), 0.3 * min(width, depth))
            if base_style == "rounded"
            else 0.0
        ),
        "wall": float(rng.uniform(0.002, 0.005)),
        "feet": feet,
        "foot_height": float(rng.uniform(0.002, 0.004)) if feet else 0.0,
        "foot_radius": float(rng.uniform(0.003, 0.006)),
        "lid_style": lid_style,
        "lid_thickness": float(rng.uniform(0.003, 0.008)),
        "lid_gap": float(rng.uniform(0.0006, 0.0012)),
        "lip_depth": float(rng.uniform(0.003, 0.007)),
        "lip_wall": float(rng.uniform(0.0012, 0.0025)),
        "lip_gap": float(rng.uniform(0.0006, 0.0012)),
        "skirt_depth": float(rng.uniform(0.004, 0.012)),
        "skirt_thickness": float(rng.uniform(0.0012, 0.0025)),
        "skirt_gap": float(rng.uniform(0.0006, 0.0012)),
        "lid_top": lid_top,
        "knob_height": float(rng.uniform(0.005, 0.01)) if lid_top == "knob" else 0.0,
        "panel_thickness": 0.0008 if lid_top == "panel" else 0.0,
        "knob_radius": float(rng.uniform(0.004, 0.008)),
        "hinge_style": str(rng.choice(("barrel", "plain"))),
        "knuckle_radius": float(rng.uniform(0.0018, 0.0032)),
        "knuckles": int(rng.choice((3, 5))),
        "hinge_span_frac": float(rng.uniform(0.4, 0.8)),
        "clasp": str(rng.choice(clasps)),
        "clasp_width": float(rng.uniform(0.01, 0.025)),
        "clasp_length": float(rng.uniform(0.008, 0.015)),
        "open_limit": float(rng.uniform(1.6, 2.2)),
    }
    # The walls take what is left of the closed height (at least 18 mm).
    rest = p["foot_height"] + p["lid_gap"] + p["lid_thickness"]
    rest += p["knob_height"] + p["panel_thickness"]
    p["wall_height"] = max(p["height"] - rest, 0.018)
    p["height"] = p["wall_height"] + rest
    p["lip_depth"] = min(p["lip_depth"], 0.4 * p["wall_height"])
    p["skirt_depth"] = min(p["skirt_depth"], 0.5 * p["wall_height"])
    p["clasp_length"] = min(p["clasp_length"], 0.6 * p["wall_height"])
    p["clasp_width"] = min(p["clasp_width"], 0.5 * (width - 2 * p["corner_radius"]))
    return p


def _hinge_setback(p: dict) -> float:
    """How far behind the back wall's outer face the hinge axis lies, metres."""
    return p["knuckle_radius"] + 0.0005 if p["hinge_style"] == "barrel" else 0.0


def _footprint(p: dict, width: float, depth: float, thickness: float, z0: float):
    """A plate of the base's plan shape (rounded or square), bottom at z0."""
    if p["base_style"] == "rounded":
        radius = p["corner_radius"] - (p["width"] - width) / 2
        return P.rounded_plate(
            width, depth, thickness, max(radius, 0.001), center=(0.0, 0.0, z0 + thickness / 2)
        )
    return P.box((width, depth, thickness), center=(0.0, 0.0, z0 + thickness / 2))


def _base(p: dict) -> list[trimesh.Trimesh]:
    """The base at rest: floor bottom on z = foot height, walls' top on z = top."""
    w, d, wall, fh, hb = p["width"], p["depth"], p["wall"], p["foot_height"], p["wall_height"]
    parts = []
    if p["base_style"] == "rounded":
        r = p["corner_radius"]
        parts.append(_footprint(p, w, d, wall, fh))
        parts.append(
            P.rounded_rim(w, d, r, wall, hb - wall, center=(0.0, 0.0, fh + wall + (hb - wall) / 2))
        )
    else:
        parts.append(P.open_box((w, d, hb), wall, "+z", center=(0.0, 0.0, fh + hb / 2)))
    if p["feet"]:
        fr = p["foot_radius"]
        inset = max(0.6 * p["corner_radius"], fr + 0.002)
        for x in (-w / 2 + inset, w / 2 - inset):
            for y in (-d / 2 + inset, d / 2 - inset):
                parts.append(P.cylinder(fr, fh, center=(x, y, fh / 2), sections=12))
    top = fh + hb
    if p["clasp"] == "hasp":
        cl = p["clasp_length"]
        r = min(0.0022, 0.25 * cl)
        parts.append(
            P.cylinder(
                r, 0.003, center=(0.0, d / 2 + 0.0015, top - 0.6 * cl), axis="y", sections=12
            )
        )
    if p["hinge_style"] == "barrel":
        for x0, x1 in _knuckle_spans(p)[0::2]:
            parts += _knuckle(p, x0, x1, top, leaf_down=True)
    return parts


def _knuckle_spans(p: dict) -> list[tuple[float, float]]:
    """The x ranges of the hinge knuckles, alternating base (even) and lid (odd), metres."""
    n, gap = p["knuckles"], 0.0005
    span = p["hinge_span_frac"] * (p["width"] - 2 * p["corner_radius"] - 0.004)
    seg = (span - (n - 1) * gap) / n
    return [(-span / 2 + i * (seg + gap), -span / 2 + i * (seg + gap) + seg) for i in range(n)]


def _knuckle(p: dict, x0: float, x1: float, top: float, leaf_down: bool) -> list[trimesh.Trimesh]:
    """One barrel knuckle on the hinge axis and its leaf on the back wall (down) or lid (up)."""
    d, rk, gap = p["depth"], p["knuckle_radius"], p["lid_gap"]
    axis_y, axis_z = -d / 2 - _hinge_setback(p), top + gap / 2
    barrel = P.cylinder(rk, x1 - x0, center=((x0 + x1) / 2, axis_y, axis_z), axis="x", sections=12)
    if leaf_down:
        leaf = P.box_between((x0, -d / 2 - 0.001, top - 2.5 * rk), (x1, -d / 2, top))
    else:
        z0 = top + gap
        leaf = P.box_between(
            (x0, -d / 2 - 0.001, z0), (x1, -d / 2 + 0.0005, z0 + min(p["lid_thickness"], 2 * rk))
        )
    return [barrel, leaf]


def _lip_gap(p: dict) -> float:
    """The plug lip's gap to the walls: the drawn gap, widened so that it clears the front wall.

    A lip point a distance ``a`` in front of the hinge axis and ``b`` below it swings out to
    ``sqrt(a^2 + b^2)`` before it rises above the walls' top, so the lip must start at least
    that far inside the front wall's inner face.
    """
    a0 = _hinge_setback(p) + p["depth"] - p["wall"]  # the front wall's inner face
    b = p["lip_depth"] - p["lid_gap"] / 2
    need = a0 - np.sqrt((a0 - _CLEARANCE) ** 2 - b**2)
    return float(max(p["lip_gap"], need))


def _lid(p: dict, top: float) -> list[trimesh.Trimesh]:
    """The lid at rest, in the base's frame (converted to the hinge frame by the caller)."""
    w, d, wall, t, gap = p["width"], p["depth"], p["wall"], p["lid_thickness"], p["lid_gap"]
    z0 = top + gap
    parts = []
    if p["lid_style"] == "skirt":
        sg, st, sd = p["skirt_gap"], p["skirt_thickness"], p["skirt_depth"]
        hx, front = w / 2 + sg + st, d / 2 + sg + st
        parts.append(P.box_between((-hx, -d / 2, z0), (hx, front, z0 + t)))
        parts.append(P.box_between((-hx, d / 2 + sg, z0 - sd), (hx, front, z0)))
        for sign in (-1.0, 1.0):
            x_in, x_out = sign * (w / 2 + sg), sign * hx
            parts.append(
                P.box_between(
                    (min(x_in, x_out), -d / 2, z0 - sd), (max(x_in, x_out), d / 2 + sg, z0)
                )
            )
        lid_front, tab_z, tab_overlap = front, z0 - sd, st
        lid_w, lid_d, lid_cy = 2 * hx, front + d / 2, (front - d / 2) / 2
    else:
        lg, lw, ld = _lip_gap(p), p["lip_wall"], p["lip_depth"]
        parts.append(_footprint(p, w, d, t, z0))
        iw, idp = w - 2 * wall - 2 * lg, d - 2 * wall - 2 * lg
        radius = max(p["corner_radius"] - wall - lg, 0.0005)
        parts.append(P.rounded_rim(iw, idp, radius, lw, ld, center=(0.0, 0.0, z0 - ld / 2)))
        lid_front, tab_z, tab_overlap = d / 2, z0, 0.006
        lid_w, lid_d, lid_cy = w, d, 0.0
    z_top = z0 + t
    if p["lid_top"] == "panel":
        pw, pd = lid_w - 2 * max(0.006, 0.12 * lid_w), lid_d - 2 * max(0.006, 0.12 * lid_d)
        pt = p["panel_thickness"]
        parts.append(P.rounded_plate(pw, pd, pt, 0.003, center=(0.0, lid_cy, z_top + pt / 2)))
    elif p["lid_top"] == "knob":
        kh, kr = p["knob_height"], p["knob_radius"]
        neck = 0.45 * kh
        parts.append(P.cylinder(0.45 * kr, neck, center=(0.0, lid_cy, z_top + neck / 2)))
        parts.append(
            P.cylinder(kr, kh - neck, center=(0.0, lid_cy, z_top + neck + (kh - neck) / 2))
        )
    cw, cl = p["clasp_width"], p["clasp_length"]
    if p["clasp"] == "tab":
        tt, reach = min(t, 0.002), 0.006
        centre = (0.0, lid_front + (reach - tab_overlap) / 2, tab_z + tt / 2)
        parts.append(
            P.rounded_plate(cw, reach + tab_overlap, tt, 0.002, center=centre, corner_segments=3)
        )
    elif p["clasp"] == "hasp":
        ht, hg, cp = 0.0012, 0.0008, 0.003  # plate thickness, gap to the catch, catch length
        y0 = d / 2 + cp + hg
        parts.append(P.box_between((-cw / 2, d / 2 - 0.002, z0), (cw / 2, y0 + ht, z0 + ht)))
        parts.append(P.box_between((-cw / 2, y0, top - cl), (cw / 2, y0 + ht, z0)))
    if p["hinge_style"] == "barrel":
        for x0, x1 in _knuckle_spans(p)[1::2]:
            parts += _knuckle(p, x0, x1, top, leaf_down=False)
    return parts


def make(rng: np.random.Generator, instance_id: int) -> ObjectSpec:
    """One procedural hinged box, a :data:`~datasets.procedural.registry.Maker`.

    Returns:
        Links ``base`` (root) and ``lid``; one revolute joint ``lid_hinge`` about +x with limits
        [0, open_limit] radians.
    """
    p = _params(rng)
    top = p["foot_height"] + p["wall_height"]
    if p["lid_style"] == "plug":
        p["lip_gap"] = _lip_gap(p)
    base = _base(p)
    hinge = np.array([0.0, -p["depth"] / 2 - _hinge_setback(p), top + p["lid_gap"] / 2])
    lid = [P.translated(m, -hinge) for m in _lid(p, top)]
    base, lid = P.merge(base), P.merge(lid)
    lid_part = MovingPart(
        "lid", lid, "lid_hinge", "revolute", (1.0, 0.0, 0.0), p["open_limit"], hinge
    )
    return assemble("box", instance_id, "base", base, [lid_part], p)
