"""Procedural eyeglasses: a front frame (two lens rims, a bridge, end pieces) and two temples.

Canonical frame (the root link ``frame``): x along the frame, from the wearer's left temple at -x
to the right temple at +x (as seen by the wearer, who looks towards +y); y towards a viewer in
front of the glasses (the rims' front face looks to +y, the open temples reach back to -y); z up.
At the rest state the glasses stand upright on their lowest point (a rim or a temple tip) on
z = 0, centred in x and y.

Joints, both revolute with q = 0 the worn state (temples open, straight back along -y) and
positive values folding the temple inward behind the rims:

- ``left_hinge`` (child ``left_temple``): axis +z, at the inner back corner of the left end piece;
- ``right_hinge`` (child ``right_temple``): axis -z, the mirror image at the right end piece.

Both temples fold up to at most a right angle (the left one to within 0.012 rad of it), ending
just behind the hinge line. The right hinge sits a little further back than the left one (on a
small knuckle behind the right end piece), so that with both temples fully folded the right one
lies behind the left one, as real glasses fold, and a folded temple ends short of the other
temple's hinge. So folding the left temple first and then the right one is free of collisions;
folding both at once through intermediate angles makes them cross, where they do touch (real
temples would push each other there).

Each temple link's frame sits on its hinge axis, at the height of the temple's centre line; in
it the open temple spans y in [-length, 0].
"""

from __future__ import annotations

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.procedural.assembly import MovingPart, assemble
from datasets.spec import ObjectSpec

_SHAPES = ("round", "oval", "rectangular", "wayfarer")
_BRIDGES = ("straight", "arched", "double")

# (x, y, z) -> (x, -z, y): an outline drawn in xy and extruded along z becomes an outline in the
# xz plane extruded towards -y (a rim facing +y).
_XY_TO_XZ = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)
# (x, y, z) -> (z, x, y): an outline drawn in xy (as y, z) and extruded along z becomes a side
# profile in the yz plane extruded along x (a temple).
_XY_TO_YZ = np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)


def _right_setback(p: dict) -> float:
    """How much further back (-y) the right hinge is than the left one, metres.

    One temple thickness, a 0.6 mm clearance, and what the fully folded left temple's tip sinks
    back when its limit is short of a right angle.
    """
    sink = p["temple_length"] * (0.5 * np.pi - p["left_fold_limit"])
    return p["temple_thickness"] + 0.0006 + sink


def _params(rng: np.random.Generator) -> dict:
    shape = str(rng.choice(_SHAPES))
    frame_width = float(rng.uniform(0.130, 0.148))
    temple_thickness = float(rng.uniform(0.0015, 0.0025))
    # A folded temple must end short of the other temple's hinge (see the module docstring).
    max_temple = min(0.147, frame_width - 2 * temple_thickness - 0.002)
    bridge = float(rng.uniform(0.014, 0.022))
    end_width = float(rng.uniform(0.004, 0.008))
    lens_width = frame_width / 2 - bridge / 2 - end_width
    aspect = {
        "round": (0.88, 1.0),
        "oval": (0.62, 0.8),
        "rectangular": (0.5, 0.72),
        "wayfarer": (0.6, 0.78),
    }[shape]
    return {
        "lens_shape": shape,
        "frame_width": frame_width,
        "lens_width": lens_width,
        "lens_height": lens_width * float(rng.uniform(*aspect)),
        "corner_radius": float(rng.uniform(0.004, 0.010)),
        "wayfarer_taper": float(rng.uniform(0.08, 0.18)),
        "rim_wall": float(rng.uniform(0.0015, 0.0035)),
        "rim_depth": float(rng.uniform(0.0025, 0.004)),
        "bridge_width": bridge,
        "bridge_style": str(rng.choice(_BRIDGES)),
        "bridge_height_frac": float(rng.uniform(0.2, 0.55)),
        "bridge_arch": float(rng.uniform(0.003, 0.007)),
        "end_width": end_width,
        "end_back": float(rng.uniform(0.007, 0.012)),
        "end_height": float(rng.uniform(0.005, 0.009)),
        "end_height_frac": float(rng.uniform(0.25, 0.6)),
        "temple_length": float(rng.uniform(0.121, max_temple)),
        "temple_thickness": temple_thickness,
        "temple_height": float(rng.uniform(0.0035, 0.006)),
        "ear_bend_deg": float(rng.uniform(25.0, 45.0)),
        "ear_length": float(rng.uniform(0.025, 0.04)),
        "has_lenses": bool(rng.random() < 0.7),
        "has_nose_pads": bool(rng.random() < 0.5),
        "left_fold_limit": float(rng.uniform(0.5 * np.pi - 0.012, 0.5 * np.pi)),
        "right_fold_limit": float(rng.uniform(1.42, 0.5 * np.pi)),
    }


def _lens_outlines(p: dict) -> tuple[np.ndarray, np.ndarray]:
    """Outer and inner rim outlines ((N, 2) as x, z), centred on the lens centre."""
    a, b, wall = p["lens_width"] / 2, p["lens_height"] / 2, p["rim_wall"]
    shape = p["lens_shape"]
    if shape in ("round", "oval"):
        return P.ellipse_outline(a, b, 32), P.ellipse_outline(a - wall, b - wall, 32)
    r = min(p["corner_radius"], 0.9 * b)
    outer = P.rounded_rect_outline(2 * a, 2 * b, r)
    inner = P.rounded_rect_outline(2 * (a - wall), 2 * (b - wall), max(r - wall, 0.001))
    if shape == "wayfarer":
        # Wider at the top than at the bottom.
        k = p["wayfarer_taper"]
        outer = outer * np.c_[1 + k * outer[:, 1] / b, np.ones(len(outer))]
        inner = inner * np.c_[1 + k * inner[:, 1] / b, np.ones(len(inner))]
    return outer, inner


def _half_width_at(outline: np.ndarray, z: float) -> float:
    """Half the width of a closed x-symmetric outline ((N, 2) as x, z) at height ``z``."""
    xs = []
    for (x0, z0), (x1, z1) in zip(outline, np.roll(outline, -1, axis=0), strict=True):
        if (z0 - z) * (z1 - z) <= 0 and z0 != z1:
            xs.append(x0 + (z - z0) / (z1 - z0) * (x1 - x0))
    return float(max(np.abs(xs)))


def _rim_mesh(outline_outer, outline_inner, cx: float, y0: float, y1: float) -> trimesh.Trimesh:
    """A rim in the xz plane, centred at x = cx, z = 0, spanning y in [y0, y1]."""
    mesh = P.transformed(P.ring(outline_outer, outline_inner, -y1, -y0), _XY_TO_XZ)
    return P.translated(mesh, (cx, 0.0, 0.0))


def _frame(p: dict) -> tuple[trimesh.Trimesh, float, float]:
    """The front frame; rims' front face on y = 0, lens centres on z = 0.

    Returns:
        The mesh, the x of the left hinge axis (negative) and the y of the hinge line.
    """
    outer, inner = _lens_outlines(p)
    a, b = p["lens_width"] / 2, p["lens_height"] / 2
    depth, wall = p["rim_depth"], p["rim_wall"]
    cx = p["bridge_width"] / 2 + a
    parts = []
    for side in (-1.0, 1.0):
        parts.append(_rim_mesh(outer, inner, side * cx, -depth, 0.0))
        if p["has_lenses"]:
            lens = P.transformed(P.prism(inner, depth / 2 - 0.0005, depth / 2 + 0.0005), _XY_TO_XZ)
            parts.append(P.translated(lens, (side * cx, 0.0, 0.0)))
    # Bridge between the inner sides of the rims.
    zb = b * p["bridge_height_frac"]
    x_in = cx - _half_width_at(outer, zb) + wall / 2
    bar_h = max(0.0022, wall)
    if p["bridge_style"] in ("straight", "double"):
        parts.append(P.box_between((-x_in, -depth, zb - bar_h / 2), (x_in, 0.0, zb + bar_h / 2)))
    if p["bridge_style"] == "arched":
        xs = np.linspace(-x_in, x_in, 6)
        zs = zb + p["bridge_arch"] * (1 - (xs / x_in) ** 2)
        for k in range(len(xs) - 1):
            parts.append(
                P.bar((xs[k], -depth / 2, zs[k]), (xs[k + 1], -depth / 2, zs[k + 1]), bar_h / 2)
            )
    if p["bridge_style"] == "double":
        zt = b - wall / 2
        x_top = cx - _half_width_at(outer, zt - wall / 2) + wall
        parts.append(P.box_between((-x_top, -depth, zt - bar_h / 2), (x_top, 0.0, zt + bar_h / 2)))
    if p["has_nose_pads"]:
        for side in (-1.0, 1.0):
            z_pad = -0.3 * b
            x = side * (cx - _half_width_at(outer, z_pad) + wall / 2 + 0.001)
            pad_back = min(0.006, depth + p["end_back"] - 0.003)
            size = (0.002, pad_back - depth, 0.008)
            parts.append(P.box(size, (x, -(depth + pad_back) / 2, z_pad)))
    # End pieces: from the rim's outer side back to the hinge line.
    ze = b * p["end_height_frac"]
    x_rim = cx + _half_width_at(outer, ze) - wall
    x_out = p["frame_width"] / 2
    y_hinge = -depth - p["end_back"]
    h = p["end_height"]
    for side in (-1.0, 1.0):
        lo = (min(side * x_rim, side * x_out), y_hinge + 0.0003, ze - h / 2)
        hi = (max(side * x_rim, side * x_out), -0.0004, ze + h / 2)
        parts.append(P.box_between(lo, hi))
    # The right hinge sits one temple thickness further back, on a knuckle behind the end
    # piece, so that the folded right temple lies behind the folded left one.
    t = p["temple_thickness"]
    k_lo = (x_out - t, y_hinge - _right_setback(p) + 0.0003, ze - p["temple_height"] / 2)
    parts.append(P.box_between(k_lo, (x_out, y_hinge + 0.001, ze + p["temple_height"] / 2)))
    return P.merge(parts), -x_out + t, y_hinge


def _temple(p: dict) -> trimesh.Trimesh:
    """The left temple in its link frame: x in [-thickness, 0], reaching back to -y."""
    t, h = p["temple_thickness"], p["temple_height"]
    bend = np.radians(p["ear_bend_deg"])
    ear, h_end, h_tip = p["ear_length"], 0.75 * h, 0.5 * h
    direction = np.array([-np.cos(bend), -np.sin(bend)])
    normal = np.array([-direction[1], direction[0]])
    # Main bar length so that the temple's y extent is temple_length.
    main = p["temple_length"] - ear * np.cos(bend) - h_tip / 2 * np.sin(bend)
    profile_main = np.array([[0.0, -h / 2], [0.0, h / 2], [-main, h_end / 2], [-main, -h_end / 2]])
    start = np.array([-main + 0.6 * h_end, 0.0])
    end = start + (ear + 0.6 * h_end) * direction
    profile_ear = np.array(
        [
            start + normal * h_end / 2,
            start - normal * h_end / 2,
            end - normal * h_tip / 2,
            end + normal * h_tip / 2,
        ]
    )
    pieces = [
        P.transformed(P.prism(prof, -t, 0.0), _XY_TO_YZ) for prof in (profile_main, profile_ear)
    ]
    return P.merge(pieces)


def make(rng: np.random.Generator, instance_id: int) -> ObjectSpec:
    """One procedural pair of eyeglasses, a :data:`~datasets.procedural.registry.Maker`.

    Returns:
        Links ``frame`` (root), ``left_temple``, ``right_temple``; revolute joints
        ``left_hinge`` and ``right_hinge``, limits [0, fold limit] radians.
    """
    p = _params(rng)
    frame, hinge_x, hinge_y = _frame(p)
    ze = p["lens_height"] / 2 * p["end_height_frac"]
    left = _temple(p)
    right = P.mirrored_x(left)
    left_origin = np.array([hinge_x, hinge_y, ze])
    right_origin = np.array([-hinge_x, hinge_y - _right_setback(p), ze])
    sides = (
        ("left", left, (0.0, 0.0, 1.0), left_origin),
        ("right", right, (0.0, 0.0, -1.0), right_origin),
    )
    parts = [
        MovingPart(
            f"{side}_temple", temple, f"{side}_hinge", "revolute", axis, p[f"{side}_fold_limit"], at
        )
        for side, temple, axis, at in sides
    ]
    return assemble("eyeglasses", instance_id, "frame", frame, parts, p)
