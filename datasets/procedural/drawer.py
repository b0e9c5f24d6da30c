"""Procedural drawer furniture: a hollow carcass open at the front and sliding drawers.

One parametric family serves both object sets, each with its own :class:`DrawerRanges`:

- PM-Videos (:data:`PM_RANGES`): chests of three drawers, 0.42-0.78 m wide and 0.52-0.98 m high,
  sized by their total height; a plinth, feet or a flat base; bar, knob, knob-pair or edge pulls.
- ReArt-Videos (:data:`REART_RANGES`): desktop drawer units (organisers, 15-30 cm wide) with one to
  three small drawers, sized by the drawers' slot height; a flat base or small feet, and on some
  units an open pen tray on top (a rim, sometimes with a divider); knob, bar or lip-tab pulls.

Canonical frame (the root link ``body``): x across the front, y towards the user (the drawer
fronts at +y), z up; the carcass stands on z = 0 (its bottom, plinth or feet) and the closed
object is centred in x and y. One prismatic joint per drawer along +y, ``drawer_0_slide`` .. for
the drawers from top to bottom: q = 0 is closed and positive values pull the drawer out, up to a
fraction (``open_frac``, 0.62-0.83) of its tray's depth, in metres.

The body is the carcass with shelves between the drawer openings. Each drawer is an open-top tray
(bottom, sides, back, front wall) behind a front panel (inset in its opening or overlaying the
carcass edges), with a pull. Its link frame sits at the bottom centre of the front panel's back
face; in it the tray reaches back to -y and the pull sticks out to +y.

Every random draw happens in the order each set has always drawn in, so an instance id keeps
its object; the two sizings (:class:`ChestSizing`, :class:`UnitSizing`) differ in what they draw
and in that order, so each draws the carcass's parameters itself, and the drawers' and pulls'
parameters are drawn after them by one function.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import trimesh

from datasets.procedural import primitives as P
from datasets.procedural.assembly import MovingPart, assemble
from datasets.procedural.ranges import Range, uniform
from datasets.spec import ObjectSpec

_FRONT_STYLES = ("inset", "overlay")
_LAYOUTS = ("equal", "graduated")
_LIPS = ("edge", "tab")  # the two names of the lip pull (PM-Videos, ReArt-Videos)


@dataclass(frozen=True)
class Handles:
    """The pulls of one object set, and their sizes (metres unless said otherwise).

    Attributes:
        styles: ``(style, protrusion range)`` pairs, in the order a style is drawn from:
            ``"bar"`` (a round bar on two posts), ``"knob"``, ``"knob_pair"`` (two knobs a
            quarter of the panel's width from its centre), ``"edge"`` or ``"tab"`` (a lip along
            the panel's top edge: a plate with a downturned front).
        width_frac: range of the bar's (and a tab's) length, as a fraction of the panel width.
        bar_radius: the bar's radius, at most ``bar_radius_per_height`` times the panel height
            (``math.inf``: no such cap).
        bar_radius_per_height: see ``bar_radius``.
        bar_max_length: the longest bar (``math.inf``: no cap).
        bar_sections: facets around the bar.
        post_radius_frac: the posts' radius as a fraction of the bar's; the posts stand two bar
            radii in from the bar's ends.
        post_sections: facets around a post.
        knob_radius: the knob's radius: a number (fixed), or a range (drawn per instance and
            recorded as ``knob_radius``); at most ``knob_radius_per_height`` times the panel
            height. The neck is 0.4 knob radii thick.
        knob_radius_per_height: see ``knob_radius``.
        knob_neck_frac: the neck's length as a fraction of the protrusion.
        knob_embed: how far the neck reaches into the panel.
        lip_width_frac: the lip's length as a fraction of the panel width (``None``: the drawn
            ``handle_width_frac``).
        lip_thickness: the lip plate's thickness (z).
        lip_front: the downturned front's thickness (y).
        lip_drop: how far the front reaches down from the panel's top.
        lip_embed: how far the lip plate reaches into the panel.
    """

    styles: tuple[tuple[str, Range], ...]
    width_frac: Range
    bar_radius: float
    bar_radius_per_height: float
    bar_max_length: float
    bar_sections: int
    post_radius_frac: float
    post_sections: int
    knob_radius: float | Range
    knob_radius_per_height: float
    knob_neck_frac: float
    knob_embed: float
    lip_width_frac: float | None
    lip_thickness: float
    lip_front: float
    lip_drop: float
    lip_embed: float

    @property
    def names(self) -> tuple[str, ...]:
        """The style names, in drawing order."""
        return tuple(name for name, _ in self.styles)

    def protrusion(self, style: str) -> Range:
        """How far a ``style`` pull sticks out of the panel: the range it is drawn from."""
        return dict(self.styles)[style]


@dataclass(frozen=True)
class Feet:
    """Round feet under the carcass's four corners (metres).

    Attributes:
        radius: the feet's radius (``None``: the drawn ``foot_radius``).
        setback: the feet centres' distance in from the carcass's sides, back and front plane,
            less ``margin`` (``None``: one foot radius).
        margin: added to ``setback``.
    """

    radius: float | None
    setback: float | None
    margin: float


@dataclass(frozen=True)
class ChestSizing:
    """A chest of a fixed number of drawers, sized by its total height (PM-Videos; metres).

    Attributes:
        n_drawers: the number of drawers.
        height: range of the total height.
        depth: range of the depth, pulls included.
        rail: range of the rails between the drawer openings.
        graduated: the openings' relative heights, top to bottom, in the ``graduated`` layout.
    """

    n_drawers: int
    height: Range
    depth: Range
    rail: Range
    graduated: tuple[float, ...]

    def draw(self, rng: np.random.Generator, r: DrawerRanges) -> tuple[dict, str]:
        """The carcass parameters and the pull style, in their drawing order."""
        handle = str(rng.choice(r.handles.names))
        base = str(rng.choice(r.base_styles))
        head = {
            "width": uniform(rng, r.width),
            "height": uniform(rng, self.height),
            "depth": uniform(rng, self.depth),
            "wall": uniform(rng, r.wall),
            "rail": uniform(rng, self.rail),
            "base_style": base,
            "base_height": 0.0 if base == "flat" else uniform(rng, r.base_height),
            "front_style": str(rng.choice(_FRONT_STYLES)),
            "layout": str(rng.choice(_LAYOUTS)),
        }
        return head, handle

    def slot_heights(self, p: dict) -> tuple[np.ndarray, float]:
        """The openings' heights (n,), top to bottom, and the top opening's top, metres."""
        wall, rail = p["wall"], p["rail"]
        lo, hi = p["base_height"] + wall, p["height"] - wall
        n = self.n_drawers
        weights = np.ones(n) if p["layout"] == "equal" else np.array(self.graduated)
        return (hi - lo - (n - 1) * rail) * weights / weights.sum(), hi

    def body_height(self, p: dict, slots: list[tuple[float, float]]) -> float:
        """The carcass's height, metres: the drawn one."""
        return p["height"]


@dataclass(frozen=True)
class UnitSizing:
    """A unit of a drawn number of drawers, sized by their slot height (ReArt-Videos; metres).

    Attributes:
        n_drawers: the fewest and most drawers.
        slot_height: range of the mean opening height.
        depth_per_width: range of the depth (pulls included) as a fraction of the width.
        depth_limits: the range the depth is then clipped to.
        rail_per_wall: range of the rails between the openings, in wall thicknesses.
        graduation: each opening's height over the one above it in the ``graduated`` layout.
        top_styles: the tops drawn from: ``"flat"`` or ``"tray"`` (an open pen tray).
        tray_rim_height: range of the pen tray's rim height.
        divider_chance: the probability that a pen tray has a divider.
        foot_radius: range of the feet's radius (drawn whatever the base).
    """

    n_drawers: tuple[int, int]
    slot_height: Range
    depth_per_width: Range
    depth_limits: Range
    rail_per_wall: Range
    graduation: float
    top_styles: tuple[str, ...]
    tray_rim_height: Range
    divider_chance: float
    foot_radius: Range

    def draw(self, rng: np.random.Generator, r: DrawerRanges) -> tuple[dict, str]:
        """The carcass parameters and the pull style, in their drawing order."""
        width = uniform(rng, r.width)
        wall = uniform(rng, r.wall)
        handle = str(rng.choice(r.handles.names))
        base = str(rng.choice(r.base_styles))
        top = str(rng.choice(self.top_styles))
        tray = top == "tray"
        head = {
            "width": width,
            "depth": float(np.clip(width * rng.uniform(*self.depth_per_width), *self.depth_limits)),
            "n_drawers": int(rng.integers(self.n_drawers[0], self.n_drawers[1] + 1)),
            "slot_height": uniform(rng, self.slot_height),
            "layout": str(rng.choice(_LAYOUTS)),
            "wall": wall,
            "rail": float(rng.uniform(*self.rail_per_wall) * wall),
            "base_style": base,
            "base_height": 0.0 if base == "flat" else uniform(rng, r.base_height),
            "foot_radius": uniform(rng, self.foot_radius),
            "top_style": top,
            "tray_rim_height": uniform(rng, self.tray_rim_height) if tray else 0.0,
            "tray_divider": bool(tray and rng.random() < self.divider_chance),
            "front_style": str(rng.choice(_FRONT_STYLES)),
        }
        return head, handle

    def slot_heights(self, p: dict) -> tuple[np.ndarray, float]:
        """The openings' heights (n,), top to bottom, and the top opening's top, metres."""
        n, wall, rail = p["n_drawers"], p["wall"], p["rail"]
        weights = np.ones(n) if p["layout"] == "equal" else self.graduation ** np.arange(n)
        heights = p["slot_height"] * n * weights / weights.sum()
        return heights, p["base_height"] + wall + heights.sum() + (n - 1) * rail

    def body_height(self, p: dict, slots: list[tuple[float, float]]) -> float:
        """The carcass's height, metres: the openings' stack and the top wall."""
        return slots[0][1] + p["wall"]


@dataclass(frozen=True)
class DrawerRanges:
    """What one object set's drawer furniture is drawn from (metres unless said otherwise).

    Attributes:
        sizing: how the carcass and its openings are sized (and the draws that come with it).
        width: range of the carcass width.
        wall: range of the carcass wall thickness.
        base_styles: the bases drawn from: ``"flat"``, ``"feet"``, ``"plinth"``.
        base_height: range of the plinth's or the feet's height.
        feet: the feet's size and place.
        front_thickness: range of the front panels' thickness.
        front_gap: range of the gap around a front panel.
        drawer_wall: range of the trays' wall thickness.
        slide_gap: range of the gap between a tray's side and the carcass.
        tray_height_frac: range of a tray's height as a fraction of its opening's.
        open_frac: range of the travel as a fraction of the tray's depth.
        handles: the pulls.
        tray_lift: how far a tray's bottom stands above its opening's bottom (and its top below
            the opening's top, before ``tray_height_frac``).
        back_clearance: the gap behind a closed tray.
    """

    sizing: ChestSizing | UnitSizing
    width: Range
    wall: Range
    base_styles: tuple[str, ...]
    base_height: Range
    feet: Feet
    front_thickness: Range
    front_gap: Range
    drawer_wall: Range
    slide_gap: Range
    tray_height_frac: Range
    open_frac: Range
    handles: Handles
    tray_lift: float
    back_clearance: float


PM_RANGES = DrawerRanges(
    sizing=ChestSizing(
        n_drawers=3,
        height=(0.52, 0.98),
        depth=(0.42, 0.58),
        rail=(0.012, 0.02),
        graduated=(1.0, 1.2, 1.45),
    ),
    width=(0.42, 0.78),
    wall=(0.015, 0.025),
    base_styles=("plinth", "feet", "flat"),
    base_height=(0.03, 0.08),
    feet=Feet(radius=0.018, setback=0.035, margin=0.0),
    front_thickness=(0.016, 0.022),
    front_gap=(0.002, 0.004),
    drawer_wall=(0.008, 0.014),
    slide_gap=(0.006, 0.012),
    tray_height_frac=(0.6, 0.85),
    open_frac=(0.62, 0.83),
    handles=Handles(
        styles=(
            ("bar", (0.025, 0.04)),
            ("knob", (0.022, 0.035)),
            ("knob_pair", (0.022, 0.035)),
            ("edge", (0.012, 0.02)),
        ),
        width_frac=(0.3, 0.6),
        bar_radius=0.006,
        bar_radius_per_height=math.inf,
        bar_max_length=0.3,
        bar_sections=12,
        post_radius_frac=5 / 6,  # 5 mm posts under the 6 mm bar
        post_sections=16,
        knob_radius=0.015,
        knob_radius_per_height=math.inf,
        knob_neck_frac=0.6,
        knob_embed=0.0,
        lip_width_frac=0.6,
        lip_thickness=0.012,
        lip_front=0.004,
        lip_drop=0.028,
        lip_embed=0.0,
    ),
    tray_lift=0.003,
    back_clearance=0.01,
)
"""PM-Videos: chests of three drawers."""

REART_RANGES = DrawerRanges(
    sizing=UnitSizing(
        n_drawers=(1, 3),
        slot_height=(0.03, 0.07),
        depth_per_width=(0.6, 1.1),
        depth_limits=(0.12, 0.26),
        rail_per_wall=(0.6, 1.6),
        graduation=1.25,
        top_styles=("flat", "tray"),
        tray_rim_height=(0.012, 0.03),
        divider_chance=0.5,
        foot_radius=(0.004, 0.008),
    ),
    width=(0.15, 0.30),
    wall=(0.003, 0.006),
    base_styles=("flat", "feet"),
    base_height=(0.003, 0.008),
    feet=Feet(radius=None, setback=None, margin=0.004),
    front_thickness=(0.003, 0.007),
    front_gap=(0.0006, 0.0015),
    drawer_wall=(0.0015, 0.003),
    slide_gap=(0.0008, 0.002),
    tray_height_frac=(0.7, 0.9),
    open_frac=(0.62, 0.83),
    handles=Handles(
        styles=(("knob", (0.008, 0.014)), ("bar", (0.007, 0.012)), ("tab", (0.005, 0.01))),
        width_frac=(0.25, 0.5),
        bar_radius=0.0022,
        bar_radius_per_height=0.12,
        bar_max_length=math.inf,
        bar_sections=10,
        post_radius_frac=0.7,
        post_sections=8,
        knob_radius=(0.005, 0.009),
        knob_radius_per_height=0.35,
        knob_neck_frac=0.5,
        knob_embed=0.0005,
        lip_width_frac=None,
        lip_thickness=0.0015,
        lip_front=0.0015,
        lip_drop=3 * 0.0015,
        lip_embed=0.0005,
    ),
    tray_lift=0.0008,
    back_clearance=0.003,
)
"""ReArt-Videos: desktop drawer units with one to three drawers."""


# --------------------------------------------------------------------------- parameters


def _front_params(rng: np.random.Generator, r: DrawerRanges, handle: str) -> dict:
    """The drawers' and the pull's parameters, drawn after the carcass's."""
    h = r.handles
    p = {
        "front_thickness": uniform(rng, r.front_thickness),
        "front_gap": uniform(rng, r.front_gap),
        "drawer_wall": uniform(rng, r.drawer_wall),
        "slide_gap": uniform(rng, r.slide_gap),
        "tray_height_frac": uniform(rng, r.tray_height_frac),
        "handle_style": handle,
        "handle_protrusion": uniform(rng, h.protrusion(handle)),
        "handle_width_frac": uniform(rng, h.width_frac),
    }
    if isinstance(h.knob_radius, tuple):
        p["knob_radius"] = uniform(rng, h.knob_radius)
    p["open_frac"] = uniform(rng, r.open_frac)
    return p


def _params(rng: np.random.Generator, r: DrawerRanges) -> dict:
    """Every drawn parameter of one instance (JSON-plain), metres unless named otherwise."""
    head, handle = r.sizing.draw(rng, r)
    return {**head, **_front_params(rng, r, handle)}


# --------------------------------------------------------------------------- geometry


def _slots(p: dict, r: DrawerRanges) -> list[tuple[float, float]]:
    """The drawer openings' (bottom, top) heights, top to bottom, metres."""
    heights, top = r.sizing.slot_heights(p)
    slots = []
    for h in heights:
        slots.append((top - h, top))
        top -= h + p["rail"]
    return slots


def _feet(p: dict, feet: Feet, depth: float) -> list[trimesh.Trimesh]:
    """Four round feet under a carcass whose front is on y = 0, from z = 0 to the base height."""
    w, zb = p["width"], p["base_height"]
    fr = p["foot_radius"] if feet.radius is None else feet.radius
    s = fr if feet.setback is None else feet.setback
    m = feet.margin
    return [
        P.cylinder(fr, zb, center=(x, y, zb / 2), sections=12)
        for x in (-w / 2 + s + m, w / 2 - s - m)
        for y in (-depth + s + m, -s - m)
    ]


def _pen_tray(p: dict, depth: float, h: float) -> list[trimesh.Trimesh]:
    """An open tray on a carcass top at z = h: a rim of wall thickness, maybe a divider."""
    w, wall = p["width"], p["wall"]
    z1 = h + p["tray_rim_height"]
    parts = [
        P.box_between((-w / 2, -wall, h), (w / 2, 0.0, z1)),
        P.box_between((-w / 2, -depth, h), (w / 2, -depth + wall, z1)),
    ]
    for x0 in (-w / 2, w / 2 - wall):
        parts.append(P.box_between((x0, -depth + wall, h), (x0 + wall, -wall, z1)))
    if p["tray_divider"]:
        x0 = -w / 2 + 0.35 * w
        z_div = h + 0.7 * p["tray_rim_height"]
        parts.append(P.box_between((x0, -depth + wall, h), (x0 + wall, -wall, z_div)))
    return parts


def _body(
    p: dict, r: DrawerRanges, depth: float, slots: list[tuple[float, float]]
) -> trimesh.Trimesh:
    """The carcass; its open front on y = 0, the back at -depth, metres."""
    w, wall, zb = p["width"], p["wall"], p["base_height"]
    h = r.sizing.body_height(p, slots)
    parts = [P.open_box((w, depth, h - zb), wall, "+y", (0.0, -depth / 2, (h + zb) / 2))]
    for (_, top), (bottom, _) in zip(slots[1:], slots[:-1], strict=True):
        parts.append(
            P.box_between((-w / 2 + wall, -depth + wall, top), (w / 2 - wall, 0.0, bottom))
        )
    if p["base_style"] == "plinth":
        parts.append(P.box_between((-w / 2 + 0.01, -depth + 0.01, 0.0), (w / 2 - 0.01, -0.03, zb)))
    elif p["base_style"] == "feet":
        parts += _feet(p, r.feet, depth)
    if p.get("top_style") == "tray":
        parts += _pen_tray(p, depth, h)
    return P.merge(parts)


def _bar(p: dict, h: Handles, panel_w: float, panel_h: float, y0: float) -> list[trimesh.Trimesh]:
    """A round bar on two posts, centred on a panel whose front face is y = y0, bottom z = 0."""
    hp, zc = p["handle_protrusion"], panel_h / 2
    hw = min(h.bar_max_length, p["handle_width_frac"] * panel_w) / 2
    r = min(h.bar_radius, h.bar_radius_per_height * panel_h)
    parts = [P.bar((-hw, y0 + hp - r, zc), (hw, y0 + hp - r, zc), r, sections=h.bar_sections)]
    for x in (-hw + 2 * r, hw - 2 * r):
        centre = (x, y0 + (hp - r) / 2, zc)
        post = P.cylinder(
            h.post_radius_frac * r, hp - r, center=centre, axis="y", sections=h.post_sections
        )
        parts.append(post)
    return parts


def _knobs(p: dict, h: Handles, panel_w: float, panel_h: float, y0: float) -> list[trimesh.Trimesh]:
    """One knob at the panel's centre (or a pair), on a panel whose front face is y = y0."""
    hp, zc = p["handle_protrusion"], panel_h / 2
    kr = min(p.get("knob_radius", h.knob_radius), h.knob_radius_per_height * panel_h)
    neck, embed = h.knob_neck_frac * hp, h.knob_embed
    xs = (0.0,) if p["handle_style"] == "knob" else (-panel_w / 4, panel_w / 4)
    parts = []
    for x in xs:
        neck_centre = (x, y0 + neck / 2 - embed / 2, zc)
        parts.append(P.cylinder(0.4 * kr, neck + embed, center=neck_centre, axis="y", sections=12))
        head_centre = (x, y0 + (hp + neck) / 2, zc)
        parts.append(P.cylinder(kr, hp - neck, center=head_centre, axis="y", sections=16))
    return parts


def _lip(p: dict, h: Handles, panel_w: float, panel_h: float, y0: float) -> list[trimesh.Trimesh]:
    """A lip along the top edge of a panel whose front face is y = y0 and top z = panel_h."""
    hp = p["handle_protrusion"]
    frac = p["handle_width_frac"] if h.lip_width_frac is None else h.lip_width_frac
    half = frac * panel_w / 2
    plate_lo = (-half, y0 - h.lip_embed, panel_h - h.lip_thickness)
    front_lo = (-half, y0 + hp - h.lip_front, panel_h - h.lip_drop)
    return [
        P.box_between(plate_lo, (half, y0 + hp, panel_h)),
        P.box_between(front_lo, (half, y0 + hp, panel_h)),
    ]


def _handle(
    p: dict, h: Handles, panel_w: float, panel_h: float, y0: float
) -> list[trimesh.Trimesh]:
    """The pull on a front panel whose front face is y = y0 and bottom z = 0 (metres)."""
    style = p["handle_style"]
    if style in _LIPS:
        return _lip(p, h, panel_w, panel_h, y0)
    if style == "bar":
        return _bar(p, h, panel_w, panel_h, y0)
    return _knobs(p, h, panel_w, panel_h, y0)


def _drawer(
    p: dict, r: DrawerRanges, slot: tuple[float, float], tray_depth: float
) -> trimesh.Trimesh:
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
    lift = r.tray_lift
    tray_h = (slot_h - 2 * lift) * p["tray_height_frac"]
    tray = P.open_box(
        (tray_w, tray_depth, tray_h),
        p["drawer_wall"],
        "+z",
        (0.0, -tray_depth / 2 - 0.0005, lift + tray_h / 2),
    )
    handle = _handle(p, r.handles, 2 * x_half, z1 - z0, ft)
    handle = [P.translated(m, (0.0, 0.0, z0)) for m in handle]
    return P.merge([panel, tray, *handle])


def make(rng: np.random.Generator, instance_id: int, ranges: DrawerRanges) -> ObjectSpec:
    """One procedural piece of drawer furniture.

    Args:
        rng, instance_id: as for every family (:data:`~datasets.procedural.registry.Maker`).
        ranges: the object set's ranges (:data:`PM_RANGES` or :data:`REART_RANGES`).

    Returns:
        Links ``body`` (root) and ``drawer_0`` (top) .. ``drawer_<n-1>`` (bottom); prismatic
        joints ``drawer_<i>_slide`` along +y with limits [0, open_frac * tray depth] metres.
    """
    p = _params(rng, ranges)
    ft, gap = p["front_thickness"], p["front_gap"]
    inset = p["front_style"] == "inset"
    body_depth = p["depth"] - p["handle_protrusion"] - (0.0 if inset else gap + ft)
    # The panel's back face: inside the opening (inset) or in front of the carcass (overlay).
    y_panel = -ft if inset else gap
    tray_depth = body_depth - p["wall"] - ranges.back_clearance - (ft if inset else 0.0)
    p["body_depth"], p["tray_depth"] = body_depth, tray_depth
    slots = _slots(p, ranges)
    body = _body(p, ranges, body_depth, slots)
    travel = p["open_frac"] * tray_depth
    parts = [
        MovingPart(
            f"drawer_{i}",
            _drawer(p, ranges, slot, tray_depth),
            f"drawer_{i}_slide",
            "prismatic",
            (0.0, 1.0, 0.0),
            travel,
            np.array([0.0, y_panel, slot[0]]),
        )
        for i, slot in enumerate(slots)
    ]
    return assemble("drawer", instance_id, "body", body, parts, p)


make_pm = functools.partial(make, ranges=PM_RANGES)
"""``make(rng, instance_id)`` of PM-Videos' chests of three drawers."""
make_reart = functools.partial(make, ranges=REART_RANGES)
"""``make(rng, instance_id)`` of ReArt-Videos' desktop drawer units."""
