"""Procedural chests of three drawers: a hollow cabinet open at the front and three sliding drawers.

Canonical frame (the root link ``body``): x across the front, y towards the user (the drawer
fronts at +y), z up; the cabinet stands on z = 0 and the object is centred in x and y. Three
prismatic joints along +y, ``drawer_0_slide`` .. ``drawer_2_slide``, for the drawers from top to
bottom: q = 0 is closed and positive values pull the drawer out, up to a fraction
(``open_frac``) of its depth, in metres.

Each drawer is an open-top tray (bottom, sides, back, front wall) behind a front panel, with a
handle. Its link frame sits at the bottom centre of the front panel's back face; in it the tray
reaches back to -y and the handle sticks out to +y.
"""

from __future__ import annotations

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.spec import JointSpec, LinkSpec, ObjectSpec

N_DRAWERS = 3
_HANDLES = ("bar", "knob", "knob_pair", "edge")
_HANDLE_PROTRUSION = {
    "bar": (0.025, 0.04),
    "knob": (0.022, 0.035),
    "knob_pair": (0.022, 0.035),
    "edge": (0.012, 0.02),
}


def _params(rng: np.random.Generator) -> dict:
    handle = str(rng.choice(_HANDLES))
    base = str(rng.choice(("plinth", "feet", "flat")))
    return {
        "width": float(rng.uniform(0.42, 0.78)),
        "height": float(rng.uniform(0.52, 0.98)),
        "depth": float(rng.uniform(0.42, 0.58)),
        "wall": float(rng.uniform(0.015, 0.025)),
        "rail": float(rng.uniform(0.012, 0.02)),
        "base_style": base,
        "base_height": 0.0 if base == "flat" else float(rng.uniform(0.03, 0.08)),
        "front_style": str(rng.choice(("inset", "overlay"))),
        "layout": str(rng.choice(("equal", "graduated"))),
        "front_thickness": float(rng.uniform(0.016, 0.022)),
        "front_gap": float(rng.uniform(0.002, 0.004)),
        "drawer_wall": float(rng.uniform(0.008, 0.014)),
        "slide_gap": float(rng.uniform(0.006, 0.012)),
        "tray_height_frac": float(rng.uniform(0.6, 0.85)),
        "handle_style": handle,
        "handle_protrusion": float(rng.uniform(*_HANDLE_PROTRUSION[handle])),
        "handle_width_frac": float(rng.uniform(0.3, 0.6)),
        "open_frac": float(rng.uniform(0.62, 0.83)),
    }


def _slots(p: dict) -> list[tuple[float, float]]:
    """The drawer openings' (bottom, top) heights, top to bottom, metres."""
    wall, rail = p["wall"], p["rail"]
    lo, hi = p["base_height"] + wall, p["height"] - wall
    weights = np.ones(N_DRAWERS) if p["layout"] == "equal" else np.array([1.0, 1.2, 1.45])
    heights = (hi - lo - (N_DRAWERS - 1) * rail) * weights / weights.sum()
    slots, top = [], hi
    for h in heights:
        slots.append((top - h, top))
        top -= h + rail
    return slots


def _body(p: dict, depth: float, slots: list[tuple[float, float]]) -> trimesh.Trimesh:
    """The cabinet; its open front on y = 0, the back at -depth."""
    w, h, wall, zb = p["width"], p["height"], p["wall"], p["base_height"]
    parts = [P.open_box((w, depth, h - zb), wall, "+y", (0.0, -depth / 2, (h + zb) / 2))]
    for (_, top), (bottom, _) in zip(slots[1:], slots[:-1], strict=True):
        parts.append(
            P.box_between((-w / 2 + wall, -depth + wall, top), (w / 2 - wall, 0.0, bottom))
        )
    if p["base_style"] == "plinth":
        parts.append(P.box_between((-w / 2 + 0.01, -depth + 0.01, 0.0), (w / 2 - 0.01, -0.03, zb)))
    elif p["base_style"] == "feet":
        for x in (-w / 2 + 0.035, w / 2 - 0.035):
            for y in (-depth + 0.035, -0.035):
                parts.append(P.cylinder(0.018, zb, center=(x, y, zb / 2), sections=12))
    return P.merge(parts)


def _handle(p: dict, panel_w: float, panel_h: float, y0: float) -> list[trimesh.Trimesh]:
    """The handle on a front panel whose front face is y = y0 and bottom z = 0."""
    style, hp = p["handle_style"], p["handle_protrusion"]
    zc = panel_h / 2
    if style == "edge":
        return [
            P.box_between((-panel_w * 0.3, y0, panel_h - 0.012), (panel_w * 0.3, y0 + hp, panel_h)),
            P.box_between(
                (-panel_w * 0.3, y0 + hp - 0.004, panel_h - 0.028),
                (panel_w * 0.3, y0 + hp, panel_h),
            ),
        ]
    if style == "bar":
        hw = min(0.3, panel_w * p["handle_width_frac"]) / 2
        r = 0.006
        parts = [P.bar((-hw, y0 + hp - r, zc), (hw, y0 + hp - r, zc), r, sections=12)]
        for x in (-hw + 0.012, hw - 0.012):
            parts.append(P.cylinder(0.005, hp - r, center=(x, y0 + (hp - r) / 2, zc), axis="y"))
        return parts
    xs = (0.0,) if style == "knob" else (-panel_w / 4, panel_w / 4)
    parts = []
    for x in xs:
        neck = 0.6 * hp
        parts.append(P.cylinder(0.006, neck, center=(x, y0 + neck / 2, zc), axis="y", sections=12))
        parts.append(
            P.cylinder(
                0.015, hp - neck, center=(x, y0 + (hp + neck) / 2, zc), axis="y", sections=16
            )
        )
    return parts


def _drawer(p: dict, slot: tuple[float, float], tray_depth: float) -> trimesh.Trimesh:
    """One drawer in its link frame: front panel's back face on y = 0, slot bottom on z = 0."""
    w, wall, gap, ft = p["width"], p["wall"], p["front_gap"], p["front_thickness"]
    slot_h = slot[1] - slot[0]
    if p["front_style"] == "inset":
        x_half, z0, z1 = w / 2 - wall - gap, gap, slot_h - gap
    else:
        x_half = w / 2 - gap
        z0 = -p["rail"] / 2 + gap
        z1 = slot_h + p["rail"] / 2 - gap
    panel = P.box_between((-x_half, 0.0, z0), (x_half, ft, z1))
    tray_w = w - 2 * wall - 2 * p["slide_gap"]
    tray_h = (slot_h - 0.006) * p["tray_height_frac"]
    tray = P.open_box(
        (tray_w, tray_depth, tray_h),
        p["drawer_wall"],
        "+z",
        (0.0, -tray_depth / 2 - 0.0005, 0.003 + tray_h / 2),
    )
    handle = _handle(p, 2 * x_half, z1 - z0, ft)
    handle = [P.translated(m, (0.0, 0.0, z0)) for m in handle]
    return P.merge([panel, tray, *handle])


def make(rng: np.random.Generator, instance_id: int) -> ObjectSpec:
    """One procedural chest of three drawers.

    Args:
        rng: the generator every shape parameter is drawn from.
        instance_id: the instance id recorded in the spec.

    Returns:
        Links ``body`` (root), ``drawer_0`` (top), ``drawer_1``, ``drawer_2`` (bottom); prismatic
        joints ``drawer_<i>_slide`` along +y with limits [0, open_frac * tray depth] metres.
    """
    p = _params(rng)
    ft, gap = p["front_thickness"], p["front_gap"]
    inset = p["front_style"] == "inset"
    body_depth = p["depth"] - p["handle_protrusion"] - (0.0 if inset else gap + ft)
    # The panel's back face: inside the opening (inset) or in front of the cabinet (overlay).
    y_panel = -ft if inset else gap
    tray_depth = body_depth - p["wall"] - 0.01 - (ft if inset else 0.0)
    p["body_depth"], p["tray_depth"] = body_depth, tray_depth
    slots = _slots(p)
    body = _body(p, body_depth, slots)
    drawers = [_drawer(p, slot, tray_depth) for slot in slots]
    origins = [np.array([0.0, y_panel, slot[0]]) for slot in slots]
    offset = P.floor_centre_offset(
        [body] + [P.translated(m, o) for m, o in zip(drawers, origins, strict=True)]
    )
    body = P.translated(body, offset)
    joints = tuple(
        JointSpec(
            name=f"drawer_{i}_slide",
            type="prismatic",
            parent="body",
            child=f"drawer_{i}",
            origin_xyz=tuple(float(v) for v in origins[i] + offset),
            axis=(0.0, 1.0, 0.0),
            lower=0.0,
            upper=p["open_frac"] * tray_depth,
        )
        for i in range(N_DRAWERS)
    )
    links = (LinkSpec("body", "body", (body,)),) + tuple(
        LinkSpec(f"drawer_{i}", f"drawer_{i}", (drawers[i],)) for i in range(N_DRAWERS)
    )
    return ObjectSpec("drawer", instance_id, links, joints, params=p)
