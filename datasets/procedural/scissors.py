"""Procedural scissors: two tapered blades with ring or loop handles, joined at a pivot screw.

One parametric family serves both object sets, each with its own :class:`ScissorsRanges`:

- PM-Videos (:data:`PM_RANGES`): scissors of 15.5-24.5 cm; each blade has a round or oval ring
  handle of one drawn size; pointed or blunt tips.
- ReArt-Videos (:data:`REART_RANGES`): small desk scissors of 10-18 cm with handles of unequal
  size: a small thumb ring and a larger finger ring (``sized``), a thumb ring and an elongated
  finger loop (``loop``), or two loops of different sizes (``double_loop``), the thumb ring on
  either blade; pointed or rounded tips. Metal handles lie in their blade's layer; moulded
  plastic handles (``plastic``) are thicker and fill the whole stack height, so the scissors rest
  on both handles (the handles only move apart as the scissors open).

Canonical frame (the root link ``blade_a``): the scissors lie flat on the table, blades in the xy
plane with the tips towards +x and the handles at -x, z up (the thickness direction); the closed
scissors rest on z = 0 and are centred in x and y. ``blade_a`` is the lower layer, ``blade_b``
the upper one (with the pivot screw head); each carries its cutting blade on one side of the
pivot and its handle on the other, and one is the other's mirror image in y (PM-Videos: blade a's
blade on +y; ReArt-Videos: on -y). The blade layers are stacked in z with a small gap, so the
blades never interpenetrate at any angle.

One revolute joint, ``pivot``, through the screw (about -z for PM-Videos, +z for ReArt-Videos):
q = 0 is closed (the blades overlapping) and positive values open the scissors, swinging blade
b's tip and handle away from blade a's, up to ``open_limit`` radians. The ``blade_b`` link's
frame sits on the pivot axis at the bottom of blade a.

Every random draw happens in the order each set has always drawn in, so an instance id keeps
its object; the two handle kinds (:class:`PairedRings`, :class:`ThumbAndFinger`) differ in what
they draw and in that order, so each orders the draws itself, around the blade's draws shared by
both.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Literal

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.procedural.assembly import MovingPart, assemble
from datasets.procedural.ranges import Range, uniform
from datasets.spec import ObjectSpec

Layer = tuple[float, float]
"""A ``(bottom, top)`` height interval, metres."""


@dataclass(frozen=True)
class Ring:
    """One blade's handle as built.

    Attributes:
        axes: outer semi-axes (along x, along y), metres.
        washer: built as a round washer (else as an elliptical band, even when circular).
        layer: the handle's (bottom, top) heights, metres.
    """

    axes: tuple[float, float]
    washer: bool
    layer: Layer


@dataclass(frozen=True)
class PairedRings:
    """A round or oval ring per blade, of one drawn size (PM-Videos; metres).

    Attributes:
        styles: the ring styles drawn from, per blade: ``"round"`` or ``"oval"``.
        ring_radius: range of the rings' outer radius (across the scissors), before scaling by
            the length (at most ``max_scale``).
        max_scale: see ``ring_radius``.
        ring_wall: range of the ring wall's width.
        oval_ratio: range of an oval ring's length over its width.
        boss_radius: range of the pivot boss's radius.
        screw_radius: range of the screw head's radius.
    """

    styles: tuple[str, ...]
    ring_radius: Range
    max_scale: float
    ring_wall: Range
    oval_ratio: Range
    boss_radius: Range
    screw_radius: Range

    def draw(self, rng: np.random.Generator, r: ScissorsRanges, length: float) -> dict:
        """Every parameter after the length, in its drawing order."""
        scale = length / r.reference_length
        tip = _tip_style(rng, r)
        return {
            "length": length,
            "blade_frac": uniform(rng, r.blade_frac),
            **_blade_params(rng, r, scale, tip),
            "boss_radius": uniform(rng, self.boss_radius),
            "screw_radius": uniform(rng, self.screw_radius),
            "shank_width": uniform(rng, r.shank_width),
            "ring_a": str(rng.choice(self.styles)),
            "ring_b": str(rng.choice(self.styles)),
            "ring_radius": float(rng.uniform(*self.ring_radius) * min(scale, self.max_scale)),
            "ring_wall": uniform(rng, self.ring_wall),
            "oval_ratio": uniform(rng, self.oval_ratio),
            **_tail_params(rng, r),
        }

    def rings(self, p: dict, layer_a: Layer, layer_b: Layer) -> tuple[Ring, Ring]:
        """Blade a's and blade b's rings, each in its blade's layer."""
        rad = p["ring_radius"]

        def ring(style: str, layer: Layer) -> Ring:
            axes = (rad * p["oval_ratio"], rad) if style == "oval" else (rad, rad)
            return Ring(axes, style == "round", layer)

        return ring(p["ring_a"], layer_a), ring(p["ring_b"], layer_b)


@dataclass(frozen=True)
class LoopShape:
    """One handle style of :class:`ThumbAndFinger`.

    Attributes:
        finger_ratio: range of the finger handle's width (across the scissors) over the thumb
            ring's.
        thumb_elongation: range of the thumb handle's length over its width (``None``: a round
            thumb ring).
        finger_elongation: range of the finger handle's length over its width (``None``: round).
    """

    finger_ratio: Range
    thumb_elongation: Range | None
    finger_elongation: Range | None


@dataclass(frozen=True)
class ThumbAndFinger:
    """A thumb handle and a larger finger handle, on either blade (ReArt-Videos; metres).

    Attributes:
        styles: ``(style, shape)`` pairs, in the order a style is drawn from.
        materials: ``(material, ring wall range)`` pairs: ``"metal"`` handles lie in their
            blade's layer, ``"plastic"`` ones fill the whole stack height.
        thumb: range of the thumb ring's outer radius, before scaling by the square root of the
            length's scale (at most ``thumb_max_scale``).
        thumb_max_scale: see ``thumb``.
        boss_radius: range of the pivot boss's radius, before scaling by the square root of the
            length's scale.
        screw_per_boss: range of the screw head's radius over the boss's.
        shank_room: the least length of the shank between the boss and a handle.
        max_wall_frac: the ring wall's widest, as a fraction of the smallest handle semi-axis.
    """

    styles: tuple[tuple[str, LoopShape], ...]
    materials: tuple[tuple[str, Range], ...]
    thumb: Range
    thumb_max_scale: float
    boss_radius: Range
    screw_per_boss: Range
    shank_room: float
    max_wall_frac: float

    def _axes(
        self, rng: np.random.Generator, style: str, thumb: float
    ) -> tuple[tuple[float, float], tuple[float, float]]:
        """The thumb's and the finger handle's outer semi-axes (along x, along y), metres."""
        shape = dict(self.styles)[style]
        finger_y = thumb * uniform(rng, shape.finger_ratio)
        thumb_x, finger_x = thumb, finger_y
        if shape.thumb_elongation is not None:
            thumb_x = thumb * uniform(rng, shape.thumb_elongation)
        if shape.finger_elongation is not None:
            finger_x = finger_y * uniform(rng, shape.finger_elongation)
        return (thumb_x, thumb), (finger_x, finger_y)

    def draw(self, rng: np.random.Generator, r: ScissorsRanges, length: float) -> dict:
        """Every parameter after the length, in its drawing order."""
        scale = length / r.reference_length
        blade_frac = uniform(rng, r.blade_frac)
        style = str(rng.choice([name for name, _ in self.styles]))
        material = str(rng.choice([name for name, _ in self.materials]))
        tip = _tip_style(rng, r)
        thumb = float(rng.uniform(*self.thumb) * np.sqrt(min(scale, self.thumb_max_scale)))
        boss = float(rng.uniform(*self.boss_radius) * np.sqrt(scale))
        thumb_axes, finger_axes = self._axes(rng, style, thumb)
        # A handle must leave room for a shank between the pivot boss and itself.
        max_ax = 0.5 * (length * (1 - blade_frac) - boss - self.shank_room)
        thumb_axes = (min(thumb_axes[0], max_ax), thumb_axes[1])
        finger_axes = (min(finger_axes[0], max_ax), finger_axes[1])
        smallest = min(*thumb_axes, *finger_axes)
        return {
            "length": length,
            "blade_frac": blade_frac,
            **_blade_params(rng, r, scale, tip),
            "boss_radius": boss,
            "screw_radius": float(boss * rng.uniform(*self.screw_per_boss)),
            "shank_width": uniform(rng, r.shank_width),
            "handle_style": style,
            "handle_material": material,
            "thumb_on": str(rng.choice(("a", "b"))),
            "thumb_axes": [float(v) for v in thumb_axes],
            "finger_axes": [float(v) for v in finger_axes],
            "ring_wall": float(
                min(rng.uniform(*dict(self.materials)[material]), self.max_wall_frac * smallest)
            ),
            **_tail_params(rng, r),
        }

    def rings(self, p: dict, layer_a: Layer, layer_b: Layer) -> tuple[Ring, Ring]:
        """Blade a's and blade b's handles: in their layers (metal) or the whole stack."""
        thumb, finger = tuple(p["thumb_axes"]), tuple(p["finger_axes"])
        axes_a, axes_b = (thumb, finger) if p["thumb_on"] == "a" else (finger, thumb)
        if p["handle_material"] == "plastic":
            layer_a = layer_b = (0.0, layer_b[1])
        return Ring(axes_a, False, layer_a), Ring(axes_b, False, layer_b)


@dataclass(frozen=True)
class ScissorsRanges:
    """What one object set's scissors are drawn from (metres unless said otherwise).

    Attributes:
        length: range of the overall length.
        reference_length: the length at which the scaled ranges hold as written.
        blade_frac: range of the blade's share of the length (in front of the pivot).
        blade_width: range of the blade's width at the pivot, before scaling by the length.
        tip_chance: the probability of the first of ``tip_styles``.
        tip_styles: the two tip styles: ``"pointed"``, ``"blunt"`` (pointed and wide) or
            ``"rounded"``.
        tip_width: ``(tip style, range of the blade's width at the tip)`` pairs.
        taper_power: range of the exponent of the blade's taper.
        edge_offset: range of how far the cutting edge lies off the pivot's centre line.
        thickness: range of each blade layer's thickness.
        layer_gap: the gap between the two layers.
        shank_width: range of the shank's width (between the pivot and a handle).
        ring_spacing: range of the gap between the two closed handles.
        open_limit: range of the upper limit, radians.
        handles: the handles (and the draws that come with them).
        mirrored: which blade, ``"a"`` or ``"b"``, is built as the mirror image in y; the pivot
            turns about +z when it is a, -z when it is b, so positive angles open the scissors.
    """

    length: Range
    reference_length: float
    blade_frac: Range
    blade_width: Range
    tip_chance: float
    tip_styles: tuple[str, str]
    tip_width: tuple[tuple[str, Range], ...]
    taper_power: Range
    edge_offset: Range
    thickness: Range
    layer_gap: float
    shank_width: Range
    ring_spacing: Range
    open_limit: Range
    handles: PairedRings | ThumbAndFinger
    mirrored: Literal["a", "b"]


PM_RANGES = ScissorsRanges(
    length=(0.155, 0.245),
    reference_length=0.2,
    blade_frac=(0.45, 0.58),
    blade_width=(0.010, 0.016),
    tip_chance=0.6,
    tip_styles=("pointed", "blunt"),
    tip_width=(("pointed", (0.0006, 0.0015)), ("blunt", (0.003, 0.005))),
    taper_power=(1.2, 2.2),
    edge_offset=(0.0005, 0.0015),
    thickness=(0.0015, 0.003),
    layer_gap=0.0003,
    shank_width=(0.005, 0.009),
    ring_spacing=(0.001, 0.006),
    open_limit=(0.75, 1.05),
    handles=PairedRings(
        styles=("round", "oval"),
        ring_radius=(0.012, 0.018),
        max_scale=1.1,
        ring_wall=(0.003, 0.0055),
        oval_ratio=(1.2, 1.6),
        boss_radius=(0.006, 0.009),
        screw_radius=(0.003, 0.0045),
    ),
    mirrored="b",
)
"""PM-Videos: scissors with a ring handle per blade."""

REART_RANGES = ScissorsRanges(
    length=(0.10, 0.18),
    reference_length=0.14,
    blade_frac=(0.42, 0.55),
    blade_width=(0.007, 0.011),
    tip_chance=0.4,
    tip_styles=("rounded", "pointed"),
    tip_width=(("rounded", (0.0025, 0.004)), ("pointed", (0.0005, 0.0012))),
    taper_power=(1.2, 2.2),
    edge_offset=(0.0004, 0.0012),
    thickness=(0.0012, 0.0022),
    layer_gap=0.0003,
    shank_width=(0.004, 0.0065),
    ring_spacing=(0.001, 0.004),
    open_limit=(0.7, 1.05),
    handles=ThumbAndFinger(
        styles=(
            ("sized", LoopShape((1.2, 1.5), None, None)),
            ("loop", LoopShape((0.9, 1.15), None, (1.7, 2.4))),
            ("double_loop", LoopShape((1.0, 1.25), (1.25, 1.5), (1.6, 2.3))),
        ),
        materials=(("metal", (0.0022, 0.0032)), ("plastic", (0.0035, 0.005))),
        thumb=(0.0095, 0.0125),
        thumb_max_scale=1.15,
        boss_radius=(0.004, 0.0065),
        screw_per_boss=(0.45, 0.65),
        shank_room=0.008,
        max_wall_frac=0.4,
    ),
    mirrored="a",
)
"""ReArt-Videos: small desk scissors with a thumb and a finger handle."""


# --------------------------------------------------------------------------- parameters


def _tip_style(rng: np.random.Generator, r: ScissorsRanges) -> str:
    """One tip style: the first of ``r.tip_styles`` with probability ``r.tip_chance``."""
    first, second = r.tip_styles
    return first if rng.random() < r.tip_chance else second


def _blade_params(rng: np.random.Generator, r: ScissorsRanges, scale: float, tip: str) -> dict:
    """The blades' shape and thickness, metres."""
    return {
        "blade_width": float(rng.uniform(*r.blade_width) * scale),
        "tip_style": tip,
        "tip_width": uniform(rng, dict(r.tip_width)[tip]),
        "taper_power": uniform(rng, r.taper_power),
        "edge_offset": uniform(rng, r.edge_offset),
        "thickness_a": uniform(rng, r.thickness),
        "thickness_b": uniform(rng, r.thickness),
        "layer_gap": r.layer_gap,
    }


def _tail_params(rng: np.random.Generator, r: ScissorsRanges) -> dict:
    """The last draws: the handles' spacing (metres) and the opening limit (radians)."""
    return {"ring_spacing": uniform(rng, r.ring_spacing), "open_limit": uniform(rng, r.open_limit)}


def _params(rng: np.random.Generator, r: ScissorsRanges) -> dict:
    """Every drawn parameter of one instance (JSON-plain), metres unless named otherwise."""
    return r.handles.draw(rng, r, uniform(rng, r.length))


# --------------------------------------------------------------------------- geometry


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


def _handle(p: dict, ring: Ring, centre: np.ndarray) -> trimesh.Trimesh:
    """A handle ring around ``centre`` ((2,) xy, metres), in its layer."""
    (ax, ay), (z0, z1), wall = ring.axes, ring.layer, p["ring_wall"]
    if ring.washer:
        return P.annulus(ax - wall, ax, z1 - z0, center=(*centre, (z0 + z1) / 2), sections=32)
    outer = P.ellipse_outline(ax, ay, 32)
    inner = P.ellipse_outline(ax - wall, ay - wall, 32)
    return P.translated(P.ring(outer, inner, z0, z1), (*centre, 0.0))


def _half(p: dict, ring: Ring, z0: float, z1: float) -> trimesh.Trimesh:
    """A blade (on +y) with its handle (on -y): the blade layer between heights z0 and z1."""
    ax, ay = ring.axes
    lb = p["length"] * p["blade_frac"]
    centre = np.array([-(p["length"] - lb - ax), -(ay + p["ring_spacing"] / 2)])
    wall = p["ring_wall"]
    handle = _handle(p, ring, centre)
    # Shank from the pivot to the ring, stopping inside the ring's wall.
    direction = centre / np.linalg.norm(centre)
    a_in, b_in = ax - wall, ay - wall
    phi = np.arctan2(-direction[1], -direction[0])
    r_in = a_in * b_in / np.hypot(b_in * np.cos(phi), a_in * np.sin(phi))
    end = centre - direction * (r_in + 0.5 * wall)
    shank = P.flat_bar((0.0, 0.0), end, p["shank_width"], z0, z1)
    blade = P.prism(_blade_outline(p), z0, z1)
    boss = P.cylinder(p["boss_radius"], z1 - z0, center=(0.0, 0.0, (z0 + z1) / 2), sections=20)
    return P.merge([blade, boss, shank, handle])


def make(rng: np.random.Generator, instance_id: int, ranges: ScissorsRanges) -> ObjectSpec:
    """One procedural pair of scissors.

    Args:
        rng, instance_id: as for every family (:data:`~datasets.procedural.registry.Maker`).
        ranges: the object set's ranges (:data:`PM_RANGES` or :data:`REART_RANGES`).

    Returns:
        Links ``blade_a`` (root) and ``blade_b``; one revolute joint ``pivot`` with limits
        [0, open_limit] radians.
    """
    p = _params(rng, ranges)
    ta, tb, gap = p["thickness_a"], p["thickness_b"], p["layer_gap"]
    top = ta + gap + tb
    layer_a, layer_b = (0.0, ta), (ta + gap, top)
    ring_a, ring_b = ranges.handles.rings(p, layer_a, layer_b)
    blade_a, blade_b = _half(p, ring_a, *layer_a), _half(p, ring_b, *layer_b)
    if ranges.mirrored == "a":
        blade_a, axis = P.mirrored_y(blade_a), (0.0, 0.0, 1.0)
    else:
        blade_b, axis = P.mirrored_y(blade_b), (0.0, 0.0, -1.0)
    screw = P.cylinder(p["screw_radius"], 0.001, center=(0.0, 0.0, top + 0.0005), sections=16)
    blade_b = P.merge([blade_b, screw])
    part = MovingPart("blade_b", blade_b, "pivot", "revolute", axis, p["open_limit"])
    return assemble("scissors", instance_id, "blade_a", blade_a, [part], p)


make_pm = functools.partial(make, ranges=PM_RANGES)
"""``make(rng, instance_id)`` of PM-Videos' scissors."""
make_reart = functools.partial(make, ranges=REART_RANGES)
"""``make(rng, instance_id)`` of ReArt-Videos' small desk scissors."""
