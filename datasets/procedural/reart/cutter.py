"""Procedural box cutters (utility knives): a hollow handle and a blade sliding out of its front.

Canonical frame (the root link ``handle``): the cutter lies flat on the table; x along it, from the
rounded back end (-x) to the front (+x) where the blade comes out; y across it, the spine at +y
and the cutting-edge side (with the finger grip) at -y; z up (the handle's thickness); the
handle's bottom lies on z = 0 and the object is centred in x and y at its rest state. One
prismatic joint, ``blade_slide``, along +x: q = 0 is retracted (the blade's tip just inside the
handle's front), positive values push the blade out, up to ``open_limit`` metres (2-6 cm).

The handle is built as a shell around a blade channel in its mid-plane: two side rails that follow
the grip profile in plan (a rounded back, finger grooves or a waist on the edge side, a tapered
nose, thinner than the grip like a metal tip), a solid back end, and top and bottom plates, the
top one with a slot for the slider. The ``blade`` part is the blade (a thin parallelogram, with
the score lines of a snap-off blade on some instances), its carrier inside the channel, the stem
through the slot and the ridged slider button on top of the handle; all of it stays clear of the
handle (a few tenths of a millimetre) over the whole slide.

The blade link's frame sits at the handle's front face, on the channel's centre line in the
blade's mid-plane; in it the retracted blade lies at x < 0.
"""

from __future__ import annotations

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.procedural.assembly import MovingPart, assemble
from datasets.spec import ObjectSpec

_CLEAR = 0.0003  # blade and carrier to the channel walls, metres
_SLOT_CLEAR = 0.0005  # the stem to the slot's edges
_BUTTON_GAP = 0.0004  # the slider button above the handle's top face
_RAIL_MIN = 0.0015  # the thinnest side rail (at the nose)


def _params(rng: np.random.Generator) -> dict:
    length = float(rng.uniform(0.10, 0.18))
    width = float(rng.uniform(0.018, 0.028))
    thickness = float(rng.uniform(0.010, 0.020))
    blade_width = float(
        np.clip(rng.uniform(0.45, 0.62) * width, 0.007, width - 2 * 0.0035 - 2 * _CLEAR)
    )
    upper = float(rng.uniform(0.02, min(0.06, 0.4 * length)))
    recess = float(rng.uniform(0.001, 0.003))
    p = {
        "length": length,
        "width": width,
        "thickness": thickness,
        "blade_width": blade_width,
        "blade_thickness": float(rng.uniform(0.0004, 0.0007)),
        "blade_style": str(rng.choice(("snap", "plain"))),
        "blade_slant": float(rng.uniform(0.5, 0.75)),
        "segment_pitch": float(rng.uniform(0.005, 0.009)),
        "carrier_thickness": float(rng.uniform(0.002, 0.0034)),
        "carrier_length": float(rng.uniform(0.012, 0.02)),
        "channel_offset": float(rng.uniform(0.0, 0.3)),
        "back_wall": float(rng.uniform(0.006, 0.012)),
        "tip_recess": recess,
        "blade_length": float(max(rng.uniform(0.4, 0.55) * length, upper + recess + 0.018)),
        "grip_style": str(rng.choice(("grooves", "waist", "straight"))),
        "grooves": int(rng.integers(3, 5)),
        "grip_depth_frac": float(rng.uniform(0.35, 0.8)),
        "nose_length": float(rng.uniform(0.01, 0.02)),
        "nose_thickness_frac": float(rng.uniform(0.45, 0.7)),
        "back_round_frac": float(rng.uniform(0.3, 0.6)),
        "stem_width": float(rng.uniform(0.0015, 0.0028)),
        "stem_length": float(rng.uniform(0.004, 0.007)),
        "button_length": float(rng.uniform(0.012, 0.02)),
        "button_width_frac": float(rng.uniform(0.55, 0.8)),
        "button_thickness": float(rng.uniform(0.0025, 0.004)),
        "button_ridges": int(rng.integers(3, 6)),
        "open_limit": upper,
    }
    return p


def _layout(p: dict) -> dict:
    """Derived positions in the build frame (x from 0 at the back to length, y centred, z up)."""
    hw, bw = p["width"] / 2, p["blade_width"]
    channel_w = bw + 2 * _CLEAR
    spare = hw - channel_w / 2 - 0.0035  # what the edge rail has beyond the minimum
    y_c = -p["channel_offset"] * spare  # the channel sits a little towards the edge side
    ch_h = p["carrier_thickness"] + 2 * _CLEAR
    x_tip = p["length"] - p["tip_recess"]
    x_back = x_tip - p["blade_length"]
    # The carrier holds the blade's back end (4 mm of it), in front of the solid back end.
    car_x1 = x_back + 0.004
    car_x0 = car_x1 - p["carrier_length"]
    length = p["length"]
    button_reach = (car_x0 + car_x1) / 2 + p["open_limit"] + p["button_length"] / 2
    if car_x0 < p["back_wall"] + 0.001:
        raise ValueError("cutter: the blade does not fit the handle")  # excluded by _params
    return {
        "y_c": y_c,
        "y_ch0": y_c - channel_w / 2,
        "y_ch1": y_c + channel_w / 2,
        "z_c": p["thickness"] / 2,
        "ch_h": ch_h,
        "car_x0": car_x0,
        "car_x1": car_x1,
        "x_tip": x_tip,
        "x_back": x_back,
        "x_stem": (car_x0 + car_x1) / 2,
        # The thinner (metal) nose, ahead of where the slider button can reach.
        "x_step": length - min(p["nose_length"], length - button_reach - 0.002),
        "nose_thickness": max(ch_h + 0.003, p["nose_thickness_frac"] * p["thickness"]),
    }


def _profile(p: dict, lay: dict, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The handle's plan outline: spine side y_top(x) and edge side y_bot(x), metres."""
    length, hw = p["length"], p["width"] / 2
    top = np.full_like(xs, hw)
    bot = np.full_like(xs, -hw)
    # Grip on the edge side.
    edge_rail = lay["y_ch0"] + hw
    depth = p["grip_depth_frac"] * (edge_rail - 0.002)
    if p["grip_style"] == "grooves":
        x0, x1 = 0.3 * length, length - p["nose_length"] - 0.05 * length
        u = np.clip((xs - x0) / (x1 - x0), 0.0, 1.0)
        bot += depth * np.sin(np.pi * p["grooves"] * u) ** 2
    elif p["grip_style"] == "waist":
        x0, x1 = 0.15 * length, length - p["nose_length"]
        u = np.clip((xs - x0) / (x1 - x0), 0.0, 1.0)
        bot += depth * np.sin(np.pi * u) ** 1.5
        top -= 0.4 * depth * np.sin(np.pi * u) ** 1.5
    # A rounded back end (only over the solid back wall, where there is no channel).
    rb = p["back_wall"]
    u = np.clip((rb - xs) / rb, 0.0, 1.0)
    shrink = p["back_round_frac"] * hw * (1 - np.sqrt(1 - u**2))
    top = np.maximum(top - shrink, lay["y_ch1"] + 0.0005)
    bot = np.minimum(bot + shrink, lay["y_ch0"] - 0.0005)
    # The nose tapers towards the channel.
    x_nose = length - p["nose_length"]
    t = np.clip((xs - x_nose) / p["nose_length"], 0.0, 1.0) ** 1.5
    top = top + t * (lay["y_ch1"] + _RAIL_MIN - top)
    bot = bot + t * (lay["y_ch0"] - _RAIL_MIN - bot)
    return top, bot


def _slot(p: dict, lay: dict) -> tuple[float, float, float, float]:
    """The top plate's slot for the slider stem: (x0, x1, y0, y1), metres."""
    sl, sw = p["stem_length"], p["stem_width"]
    x0 = lay["x_stem"] - sl / 2 - _SLOT_CLEAR
    x1 = lay["x_stem"] + sl / 2 + p["open_limit"] + _SLOT_CLEAR
    return x0, x1, lay["y_c"] - sw / 2 - _SLOT_CLEAR, lay["y_c"] + sw / 2 + _SLOT_CLEAR


def _handle(p: dict, lay: dict) -> trimesh.Trimesh:
    length, h, bwall = p["length"], p["thickness"], p["back_wall"]
    y0, y1, z_c, ch_h = lay["y_ch0"], lay["y_ch1"], lay["z_c"], lay["ch_h"]
    sx0, sx1, sy0, sy1 = _slot(p, lay)
    xs = np.unique(
        np.concatenate(
            [np.linspace(0.0, length, 26), [bwall, length - p["nose_length"], lay["x_step"]]]
        )
    )
    xs = xs[np.r_[True, np.diff(xs) > 0.0005]]
    xs[-1] = length
    top, bot = _profile(p, lay, xs)
    x_step, hn = lay["x_step"], lay["nose_thickness"]
    parts = []
    for k in range(len(xs) - 1):
        xa, xb = xs[k], xs[k + 1]
        z0, z1 = (0.0, h) if xa < x_step - 1e-9 else (z_c - hn / 2, z_c + hn / 2)
        spine = np.array([[xa, y1], [xb, y1], [xb, top[k + 1]], [xa, top[k]]])
        edge = np.array([[xa, bot[k]], [xb, bot[k + 1]], [xb, y0], [xa, y0]])
        parts += [P.prism(spine, z0, z1), P.prism(edge, z0, z1)]
    z_lo, z_hi = z_c - ch_h / 2, z_c + ch_h / 2
    parts.append(P.box_between((0.0, y0, 0.0), (bwall, y1, h)))  # the solid back end
    parts.append(P.box_between((bwall, y0, 0.0), (x_step, y1, z_lo)))  # bottom plate
    parts.append(P.box_between((x_step, y0, z_c - hn / 2), (length, y1, z_lo)))
    parts.append(P.box_between((bwall, y0, z_hi), (sx0, y1, h)))  # top plate, around the slot
    parts.append(P.box_between((sx1, y0, z_hi), (x_step, y1, h)))
    parts.append(P.box_between((x_step, y0, z_hi), (length, y1, z_c + hn / 2)))
    parts.append(P.box_between((sx0, y0, z_hi), (sx1, sy0, h)))
    parts.append(P.box_between((sx0, sy1, z_hi), (sx1, y1, h)))
    return P.merge(parts)


def _blade(p: dict, lay: dict) -> trimesh.Trimesh:
    """The blade part in the build frame: blade, carrier, stem and slider button."""
    h, bt = p["thickness"], p["blade_thickness"]
    y0, y1 = lay["y_ch0"] + _CLEAR, lay["y_ch1"] - _CLEAR
    z_c, ch_h = lay["z_c"], lay["ch_h"]
    x_tip, x_back = lay["x_tip"], lay["x_back"]
    slant = p["blade_slant"] * p["blade_width"]
    outline = np.array([[x_back, y0], [x_tip, y0], [x_tip - slant, y1], [x_back, y1]])
    parts = []
    if p["blade_style"] == "snap":
        # A thinner core, and full-thickness segments between score lines (grooves 0.25 mm wide).
        parts.append(P.prism(outline, z_c - 0.3 * bt, z_c + 0.3 * bt))
        pitch, gap = p["segment_pitch"], 0.00025
        k = 0
        while True:
            front = x_tip - k * pitch - (gap / 2 if k else 0.0)
            back = x_tip - (k + 1) * pitch + gap / 2
            if back - slant < lay["car_x1"] + 0.002:
                break
            seg = np.array([[back, y0], [front, y0], [front - slant, y1], [back - slant, y1]])
            parts.append(P.prism(seg, z_c - bt / 2, z_c + bt / 2))
            k += 1
        rear = np.array([[x_back, y0], [front, y0], [front - slant, y1], [x_back, y1]])
        parts.append(P.prism(rear, z_c - bt / 2, z_c + bt / 2))
    else:
        parts.append(P.prism(outline, z_c - bt / 2, z_c + bt / 2))
    car_z1 = z_c + ch_h / 2 - _CLEAR
    parts.append(
        P.box_between((lay["car_x0"], y0, z_c - ch_h / 2 + _CLEAR), (lay["car_x1"], y1, car_z1))
    )
    xs, yc = lay["x_stem"], lay["y_c"]
    sl, sw = p["stem_length"], p["stem_width"]
    z_btn = h + _BUTTON_GAP
    parts.append(
        P.box_between(
            (xs - sl / 2, yc - sw / 2, car_z1 - 0.0003), (xs + sl / 2, yc + sw / 2, z_btn + 0.0003)
        )
    )
    bl, bth = p["button_length"], p["button_thickness"]
    bwid = p["button_width_frac"] * p["width"]
    parts.append(
        P.rounded_plate(bl, bwid, bth, 0.3 * min(bl, bwid), center=(xs, yc, z_btn + bth / 2))
    )
    n = p["button_ridges"]
    for x in xs + (np.arange(n) - (n - 1) / 2) * (0.7 * bl / max(n - 1, 1)):
        parts.append(
            P.box_between(
                (x - 0.0004, yc - 0.35 * bwid, z_btn + bth),
                (x + 0.0004, yc + 0.35 * bwid, z_btn + bth + 0.0006),
            )
        )
    return P.merge(parts)


def make(rng: np.random.Generator, instance_id: int) -> ObjectSpec:
    """One procedural box cutter, a :data:`~datasets.procedural.registry.Maker`.

    Returns:
        Links ``handle`` (root) and ``blade``; one prismatic joint ``blade_slide`` along +x with
        limits [0, open_limit] metres.
    """
    p = _params(rng)
    lay = _layout(p)
    p["nose_step_length"] = float(p["length"] - lay["x_step"])
    handle = _handle(p, lay)
    origin = np.array([p["length"], lay["y_c"], lay["z_c"]])
    blade = P.translated(_blade(p, lay), -origin)
    blade_part = MovingPart(
        "blade", blade, "blade_slide", "prismatic", (1.0, 0.0, 0.0), p["open_limit"], origin
    )
    return assemble("cutter", instance_id, "handle", handle, [blade_part], p)
