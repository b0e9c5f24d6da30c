"""Procedural desktop drawer units (organisers, 15-30 cm wide) with one to three small drawers.

Canonical frame (the root link ``body``): x across the front, y towards the user (the drawer
fronts at +y), z up; the unit stands on z = 0 (its bottom or its feet) and the closed object is
centred in x and y. The number of drawers (1 to 3) is drawn per instance; one prismatic joint
per drawer along +y, ``drawer_0_slide`` .. for the drawers from top to bottom: q = 0 is closed
and positive values pull the drawer out, up to a fraction (``open_frac``, 0.6-0.85) of its tray's
depth, in metres.

The body is a hollow carcass open at the front, with shelves between the drawer openings, and
on some units feet and an open pen tray on top (a rim, sometimes with a divider). Each drawer is
an open-top tray behind a front panel (inset in its opening or overlaying the carcass edges)
with a knob, a bar pull or a lip tab. Its link frame sits at the bottom centre of the front
panel's back face; in it the tray reaches back to -y and the handle sticks out to +y.
"""

from __future__ import annotations

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.spec import JointSpec, LinkSpec, ObjectSpec

_HANDLES = ("knob", "bar", "tab")
_HANDLE_PROTRUSION = {"knob": (0.008, 0.014), "bar": (0.007, 0.012), "tab": (0.005, 0.01)}


def _params(rng: np.random.Generator) -> dict:
    width = float(rng.uniform(0.15, 0.30))
    wall = float(rng.uniform(0.003, 0.006))
    handle = str(rng.choice(_HANDLES))
    base = str(rng.choice(("flat", "feet")))
    top = str(rng.choice(("flat", "tray")))
    return {
        "width": width,
        "depth": float(np.clip(width * rng.uniform(0.6, 1.1), 0.12, 0.26)),
        "n_drawers": int(rng.integers(1, 4)),
        "slot_height": float(rng.uniform(0.03, 0.07)),
        "layout": str(rng.choice(("equal", "graduated"))),
        "wall": wall,
        "rail": float(rng.uniform(0.6, 1.6) * wall),
        "base_style": base,
        "base_height": float(rng.uniform(0.003, 0.008)) if base == "feet" else 0.0,
        "foot_radius": float(rng.uniform(0.004, 0.008)),
        "top_style": top,
        "tray_rim_height": float(rng.uniform(0.012, 0.03)) if top == "tray" else 0.0,
        "tray_divider": bool(top == "tray" and rng.random() < 0.5),
        "front_style": str(rng.choice(("inset", "overlay"))),
        "front_thickness": float(rng.uniform(0.003, 0.007)),
        "front_gap": float(rng.uniform(0.0006, 0.0015)),
        "drawer_wall": float(rng.uniform(0.0015, 0.003)),
        "slide_gap": float(rng.uniform(0.0008, 0.002)),
        "tray_height_frac": float(rng.uniform(0.7, 0.9)),
        "handle_style": handle,
        "handle_protrusion": float(rng.uniform(*_HANDLE_PROTRUSION[handle])),
        "handle_width_frac": float(rng.uniform(0.25, 0.5)),
        "knob_radius": float(rng.uniform(0.005, 0.009)),
        "open_frac": float(rng.uniform(0.62, 0.83)),
    }


def _slots(p: dict) -> list[tuple[float, float]]:
    """The drawer openings' (bottom, top) heights, top to bottom, metres."""
    n, wall, rail = p["n_drawers"], p["wall"], p["rail"]
    weights = np.ones(n) if p["layout"] == "equal" else 1.25 ** np.arange(n)
    heights = p["slot_height"] * n * weights / weights.sum()
    top = p["base_height"] + wall + heights.sum() + (n - 1) * rail
    slots = []
    for h in heights:
        slots.append((top - h, top))
        top -= h + rail
    return slots


def _body(p: dict, depth: float, slots: list[tuple[float, float]]) -> trimesh.Trimesh:
    """The carcass; its open front on y = 0, the back at -depth."""
    w, wall, zb = p["width"], p["wall"], p["base_height"]
    h = slots[0][1] + wall
    parts = [P.open_box((w, depth, h - zb), wall, "+y", (0.0, -depth / 2, (h + zb) / 2))]
    for (_, top), (bottom, _) in zip(slots[1:], slots[:-1], strict=True):
        parts.append(
            P.box_between((-w / 2 + wall, -depth + wall, top), (w / 2 - wall, 0.0, bottom))
        )
    if p["base_style"] == "feet":
        fr = p["foot_radius"]
        for x in (-w / 2 + fr + 0.004, w / 2 - fr - 0.004):
            for y in (-depth + fr + 0.004, -fr - 0.004):
                parts.append(P.cylinder(fr, zb, center=(x, y, zb / 2), sections=12))
    if p["top_style"] == "tray":
        z1 = h + p["tray_rim_height"]
        parts.append(P.box_between((-w / 2, -wall, h), (w / 2, 0.0, z1)))
        parts.append(P.box_between((-w / 2, -depth, h), (w / 2, -depth + wall, z1)))
        for x0 in (-w / 2, w / 2 - wall):
            parts.append(P.box_between((x0, -depth + wall, h), (x0 + wall, -wall, z1)))
        if p["tray_divider"]:
            x0 = -w / 2 + 0.35 * w
            z_div = h + 0.7 * p["tray_rim_height"]
            parts.append(P.box_between((x0, -depth + wall, h), (x0 + wall, -wall, z_div)))
    return P.merge(parts)


def _handle(p: dict, panel_w: float, panel_h: float, y0: float) -> list[trimesh.Trimesh]:
    """The handle on a front panel whose front face is y = y0 and bottom z = 0."""
    style, hp = p["handle_style"], p["handle_protrusion"]
    zc = panel_h / 2
    if style == "tab":
        tw, tt = p["handle_width_frac"] * panel_w, 0.0015
        return [
            P.box_between((-tw / 2, y0 - 0.0005, panel_h - tt), (tw / 2, y0 + hp, panel_h)),
            P.box_between((-tw / 2, y0 + hp - tt, panel_h - 3 * tt), (tw / 2, y0 + hp, panel_h)),
        ]
    if style == "bar":
        hw = p["handle_width_frac"] * panel_w / 2
        r = min(0.0022, 0.12 * panel_h)
        parts = [P.bar((-hw, y0 + hp - r, zc), (hw, y0 + hp - r, zc), r, sections=10)]
        for x in (-hw + 2 * r, hw - 2 * r):
            parts.append(
                P.cylinder(0.7 * r, hp - r, center=(x, y0 + (hp - r) / 2, zc), axis="y", sections=8)
            )
        return parts
    kr = min(p["knob_radius"], 0.35 * panel_h)
    neck = 0.5 * hp
    return [
        P.cylinder(
            0.4 * kr,
            neck + 0.0005,
            center=(0.0, y0 + neck / 2 - 0.00025, zc),
            axis="y",
            sections=12,
        ),
        P.cylinder(kr, hp - neck, center=(0.0, y0 + (hp + neck) / 2, zc), axis="y", sections=16),
    ]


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
    tray_h = (slot_h - 0.0016) * p["tray_height_frac"]
    tray = P.open_box(
        (tray_w, tray_depth, tray_h),
        p["drawer_wall"],
        "+z",
        (0.0, -tray_depth / 2 - 0.0005, 0.0008 + tray_h / 2),
    )
    handle = _handle(p, 2 * x_half, z1 - z0, ft)
    handle = [P.translated(m, (0.0, 0.0, z0)) for m in handle]
    return P.merge([panel, tray, *handle])


def make(rng: np.random.Generator, instance_id: int) -> ObjectSpec:
    """One procedural desktop drawer unit.

    Args:
        rng: the generator every shape parameter is drawn from.
        instance_id: the instance id recorded in the spec.

    Returns:
        Links ``body`` (root) and ``drawer_0`` (top) .. ``drawer_<n-1>`` (bottom), n in 1..3;
        prismatic joints ``drawer_<i>_slide`` along +y with limits [0, open_frac * tray depth]
        metres.
    """
    p = _params(rng)
    n = p["n_drawers"]
    ft, gap = p["front_thickness"], p["front_gap"]
    inset = p["front_style"] == "inset"
    body_depth = p["depth"] - p["handle_protrusion"] - (0.0 if inset else gap + ft)
    y_panel = -ft if inset else gap  # the panel's back face
    tray_depth = body_depth - p["wall"] - 0.003 - (ft if inset else 0.0)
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
        for i in range(n)
    )
    links = (LinkSpec("body", "body", (body,)),) + tuple(
        LinkSpec(f"drawer_{i}", f"drawer_{i}", (drawers[i],)) for i in range(n)
    )
    return ObjectSpec("drawer", instance_id, links, joints, params=p)
