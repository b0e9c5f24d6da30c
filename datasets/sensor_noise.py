"""A consumer depth camera's artefacts applied to an exact rendered depth image.

ReArt-Videos is semi-synthetic: its depth must look like a structured-light or active-stereo
camera's (the paper's ReArt data come from real sensors), not like a ray caster's. The model
takes the renderer's exact z-depth and returns what such a sensor would report; every random
draw comes from the caller's ``numpy.random.Generator``, so a frame is a pure function of
(depth, intrinsics, rng state, configuration). Labels are not touched here: the caller keeps the
exact part id of every pixel, and a pixel that lost its depth simply has depth 0.

Effects, in the order they are applied (each has an ``*_enabled`` flag):

1. Geometry of the exact image: camera-frame points by back-projection, tangents by one-sided
   finite differences (the side with the smaller depth change that does not cross a
   discontinuity), the surface normal as their cross product and its angle to the viewing ray.
2. ``grazing``: pixels seen at an incidence angle above ``grazing_dropout_deg`` return nothing.
3. ``thin``: pixels of structures at most ``thin_dropout_px`` wide that stand in front of their
   surroundings (or of empty space, including holes the grazing dropout just made) return
   nothing, each independently with probability ``thin_dropout_prob``.
4. ``lateral``: pixels near a depth edge (a jump larger than ``discontinuity_m``, or the border
   of a region with no return, including the holes just made; "near" is within twice the
   largest lateral sigma) take the depth of the pixel displaced by a rounded Gaussian offset
   (per axis), so silhouettes and hole borders jitter; a displaced pixel carries its incidence
   angle along.
5. ``flying``: pixels next to a jump larger than ``discontinuity_m`` (between two returns) take,
   with probability ``flying_pixel_prob``, a depth drawn uniformly between the near and the far
   side of the jump.
6. ``axial``: Gaussian noise along the ray with standard deviation :func:`axial_sigma_m`
   (independent per pixel; the normal variates come from a 2^16-entry quantile table).
7. ``random_dropout``: any return is lost with probability ``random_dropout_prob``.
8. ``quantisation``: depth is rounded to a multiple of ``quantisation_m``.
9. ``range``: depths outside [``min_depth_m``, ``max_depth_m``] read as no return.

Surfaces so steep that neighbouring pixels differ by more than ``discontinuity_m`` still get a
normal when their depth changes monotonically across the pixel (so they are dropped as grazing,
not mistaken for edges); a ridge one or two pixels wide gets none and is treated as facing the
camera (its fate is decided by the thin-structure dropout).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.special import ndtri

from datasets.render.base import BACKGROUND
from geometry.camera import Intrinsics

EFFECTS = (
    "grazing",
    "thin",
    "lateral",
    "flying",
    "axial",
    "random_dropout",
    "quantisation",
    "range",
)
"""The effects, in the order they are applied; ``<name>_enabled`` switches each."""

MAX_INCIDENCE_DEG = 85.0
"""Incidence angles are clipped to this before entering the angle terms of Nguyen et al., which
diverge at 90 degrees (at 85 degrees and 1 m the axial angle term is already 2.9 cm)."""

_FAR = np.float32(1.0e4)  # metres; stands for "no return" where a filter needs a far depth
# the normals and the axial noise are computed in blocks of rows this big: a 480 x 640 image in
# two (smaller, cache-sized blocks were slower: each costs some 80 numpy calls)
_BLOCK_PIXELS = 160 * 1024

# Standard normal quantiles at the centres of 2^16 equal-probability bins: a 16-bit uniform
# integer indexes one, which draws a normal variate (|x| <= 4.32, standard deviation 0.99999)
# four times faster than Generator.standard_normal; used for the per-pixel axial noise.
_NORMAL_TABLE = ndtri((np.arange(1 << 16) + 0.5) / (1 << 16)).astype(np.float32)
_NORMAL_TABLE.flags.writeable = False


@dataclass(frozen=True)
class SensorNoiseConfig:
    """What the simulated depth camera does; see the module docstring for the order of effects.

    The noise magnitudes are those of the Kinect v1 (PrimeSense structured light) as measured by
    Nguyen, Izadi and Lovell, "Modeling Kinect Sensor Noise for Improved 3D Reconstruction and
    Tracking", 3DIMPVT 2012 (below: *Nguyen 2012*); Khoshelham and Elberink, "Accuracy and
    Resolution of Kinect Depth Data for Indoor Mapping Applications", Sensors 12(2), 2012
    (below: *Khoshelham 2012*) find the same quadratic growth of the random error with distance
    (a few millimetres near the sensor, about 4 cm at 5 m, which the default parabola gives:
    0.0012 + 0.0019 * 4.6^2 = 4.1 cm). Where no publication gives a number (dropout and flying
    pixel rates, the edge threshold), the default is a stated design choice.

    Attributes:
        grazing_enabled, thin_enabled, lateral_enabled, flying_enabled, axial_enabled,
            random_dropout_enabled, quantisation_enabled, range_enabled: switch each effect
            (all on by default); :meth:`only` makes a configuration with just some of them.
        axial_a_m: metres; constant term of the axial (along-ray) standard deviation
            sigma_z = a + b (z - z0)^2. Default 0.0012, Nguyen 2012 (fit over about 0.5-3 m at
            incidence angles up to 60 degrees).
        axial_b_per_m: 1/metres; quadratic coefficient b of sigma_z. Default 0.0019,
            Nguyen 2012; quadratic growth with distance also in Khoshelham 2012.
        axial_z0_m: metres; depth z0 of the parabola's minimum. Default 0.4, Nguyen 2012.
        axial_angle_deg_limit: degrees; above this incidence angle theta the axial standard
            deviation grows by ``axial_angle_coeff_m / sqrt(z) * theta^2 / (pi/2 - theta)^2``
            (theta in radians, z in metres). Default 60, Nguyen 2012 (their axial noise is flat
            in angle up to about 60 degrees and grows hyperbolically towards 90). 0 applies the
            term at every angle.
        axial_angle_coeff_m: metres^1.5; coefficient of that angle term. Default 0.0001,
            Nguyen 2012.
        lateral_sigma_px: pixels; standard deviation of the lateral (in-image) displacement of
            an edge pixel's depth, per image axis. Default 0.8, Nguyen 2012 (about constant in
            pixels over depth, so it grows linearly in metres).
        lateral_angle_coeff_px: pixels; the lateral standard deviation grows by this times
            theta / (pi/2 - theta). Default 0.035, Nguyen 2012.
        discontinuity_m: metres; a depth difference between neighbouring pixels larger than
            this is an edge (for the lateral jitter, the flying pixels and the thin-structure
            test). Default 0.02: a design choice, about three times the per-pixel depth step of
            a surface at 75 degrees incidence at 1 m (6.7 mm with fx = 554) and well below the
            gap between an object and its support.
        flying_pixel_prob: probability that a pixel next to such an edge (between two returns)
            takes a depth between the near and the far side. Default 0.3: a design choice; mixed
            depths at discontinuities ("flying pixels") are documented for active-stereo and
            time-of-flight cameras (e.g. Intel RealSense D400 series documentation on edge
            artefacts), but no rate per pixel is published.
        grazing_dropout_deg: degrees; pixels whose surface normal makes a larger angle with the
            viewing ray return nothing. Default 75: a design choice; structured-light and stereo
            cameras lose depth at grazing incidence (the projected pattern is stretched beyond
            matching), Nguyen 2012's axial noise rises steeply past 60-70 degrees, and at 75 the
            configured sigma_z has doubled at 1 m.
        thin_dropout_px: pixels; structures at most this wide (in front of their surroundings)
            are thin. Default 2: a design choice; the depth of such sensors is computed by
            matching windows several pixels wide, so structures one or two pixels wide are
            often lost.
        thin_dropout_prob: probability that a pixel of a thin structure loses its depth
            (independently per pixel). Default 0.5: a design choice.
        random_dropout_prob: probability that any return is lost (isolated holes from failed
            pattern matches). Default 0.002: a design choice.
        quantisation_m: metres; depth is rounded to a multiple of this. Default 0.001: the depth
            unit of the Kinect v1 through OpenNI and the default depth unit of the RealSense
            D400 series (16-bit depth in millimetres). The Kinect's coarser disparity
            quantisation (step growing with z^2, Khoshelham 2012) is not modelled.
        min_depth_m: metres; nearer depths read as no return. Default 0.11: the minimum depth of
            the RealSense D435 quoted by Intel support (0.16 m for the D415; the datasheet's
            Min-Z depends on the resolution). The Kinect v1's 0.5 m (Khoshelham 2012) would cut
            off the small objects of these videos, which are filmed from 0.2-0.5 m.
        max_depth_m: metres; farther depths read as no return. Default 5.0: the upper end of the
            Kinect v1 operating range, 0.5-5 m (Khoshelham 2012).
    """

    grazing_enabled: bool = True
    thin_enabled: bool = True
    lateral_enabled: bool = True
    flying_enabled: bool = True
    axial_enabled: bool = True
    random_dropout_enabled: bool = True
    quantisation_enabled: bool = True
    range_enabled: bool = True
    axial_a_m: float = 0.0012
    axial_b_per_m: float = 0.0019
    axial_z0_m: float = 0.4
    axial_angle_deg_limit: float = 60.0
    axial_angle_coeff_m: float = 0.0001
    lateral_sigma_px: float = 0.8
    lateral_angle_coeff_px: float = 0.035
    discontinuity_m: float = 0.02
    flying_pixel_prob: float = 0.3
    grazing_dropout_deg: float = 75.0
    thin_dropout_px: int = 2
    thin_dropout_prob: float = 0.5
    random_dropout_prob: float = 0.002
    quantisation_m: float = 0.001
    min_depth_m: float = 0.11
    max_depth_m: float = 5.0

    def __post_init__(self) -> None:
        for name in ("flying_pixel_prob", "thin_dropout_prob", "random_dropout_prob"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be a probability, got {getattr(self, name)}")
        for name in (
            "axial_a_m",
            "axial_b_per_m",
            "axial_angle_coeff_m",
            "lateral_sigma_px",
            "lateral_angle_coeff_px",
            "min_depth_m",
        ):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in ("discontinuity_m", "quantisation_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("axial_angle_deg_limit", "grazing_dropout_deg"):
            if not 0.0 <= getattr(self, name) <= 90.0:
                raise ValueError(f"{name} must be in [0, 90] degrees, got {getattr(self, name)}")
        if isinstance(self.thin_dropout_px, bool) or int(self.thin_dropout_px) != (
            self.thin_dropout_px
        ):
            raise ValueError(f"thin_dropout_px must be an integer, got {self.thin_dropout_px}")
        if self.thin_dropout_px < 1:
            raise ValueError(f"thin_dropout_px must be >= 1, got {self.thin_dropout_px}")
        if not self.max_depth_m > self.min_depth_m:
            raise ValueError("max_depth_m must be larger than min_depth_m")

    def only(self, *effects: str) -> SensorNoiseConfig:
        """A copy with just ``effects`` (names from :data:`EFFECTS`) switched on."""
        unknown = set(effects) - set(EFFECTS)
        if unknown:
            raise ValueError(f"unknown sensor effects: {', '.join(sorted(unknown))}")
        return replace(self, **{f"{e}_enabled": e in effects for e in EFFECTS})

    @property
    def enabled_effects(self) -> tuple[str, ...]:
        """The switched-on effects, in the order they are applied."""
        return tuple(e for e in EFFECTS if getattr(self, f"{e}_enabled"))


def axial_sigma_m(z, cfg: SensorNoiseConfig, incidence_deg=0.0):
    """The configured axial (along-ray) standard deviation, metres.

    sigma_z = a + b (z - z0)^2, plus ``axial_angle_coeff_m / sqrt(z) * theta^2 / (pi/2 -
    theta)^2`` where the incidence angle theta exceeds ``axial_angle_deg_limit`` (theta clipped
    to :data:`MAX_INCIDENCE_DEG`); Nguyen 2012's model.

    Args:
        z: metres, scalar or array (positive).
        cfg: the configuration.
        incidence_deg: degrees, angle between surface normal and viewing ray; scalar or an
            array broadcastable with ``z``.

    Returns:
        float for scalar inputs, else an array of ``z``'s float dtype (float64 for integers).
    """
    z_arr = np.asarray(z)
    dtype = z_arr.dtype if np.issubdtype(z_arr.dtype, np.floating) else np.float64
    z_arr = z_arr.astype(dtype, copy=False)
    sigma = cfg.axial_a_m + cfg.axial_b_per_m * (z_arr - cfg.axial_z0_m) ** 2
    theta = np.deg2rad(np.minimum(np.asarray(incidence_deg, dtype=dtype), MAX_INCIDENCE_DEG))
    steep = theta > np.deg2rad(cfg.axial_angle_deg_limit)
    if np.any(steep):
        with np.errstate(divide="ignore", invalid="ignore"):
            term = cfg.axial_angle_coeff_m / np.sqrt(z_arr) * (theta / (np.pi / 2 - theta)) ** 2
        sigma = sigma + np.where(steep, term, 0.0).astype(dtype)
    sigma = np.asarray(sigma, dtype=dtype)
    return float(sigma) if sigma.ndim == 0 else sigma


def _select_mask(cond: np.ndarray) -> np.ndarray:
    """A bool array as an int32 bit mask for :func:`_select`: all ones where True, else 0."""
    return np.negative(cond.view(np.int8)).astype(np.int32)  # -1 is all ones


def _select(mask: np.ndarray, a, b, out: np.ndarray | None = None) -> np.ndarray:
    """``np.where(cond, a, b)`` for float32 ``a`` and ``b`` (arrays or scalars), bit for bit,
    with ``mask = _select_mask(cond)``; ``out`` may be ``a``, not ``b``.

    np.where branches per element, which costs about 5 ns a pixel where the condition is
    irregular (which of two neighbouring differences is smaller is close to random on a smooth
    surface) and still 1 ns where it is not; taking the bits through a mask of all ones or all
    zeros per element, ``b ^ ((a ^ b) & mask)``, does not branch (3 passes of 0.1 ns a pixel).
    """
    ai = np.asarray(a, dtype=np.float32).view(np.int32)
    bi = np.asarray(b, dtype=np.float32).view(np.int32)
    res = np.bitwise_xor(ai, bi, out=None if out is None else out.view(np.int32))
    res &= mask
    res ^= bi
    return res.view(np.float32)


def _gradient(
    z: np.ndarray, valid: np.ndarray, axis: int, jump: float
) -> tuple[np.ndarray, np.ndarray]:
    """Relative one-sided depth difference along an image axis, and where it is defined.

    Of the two one-sided differences of a pixel (from the previous and to the next pixel) the
    one with the smaller depth change between two returns is taken. It is defined where that
    change is at most ``jump``, or where depth changes monotonically across the pixel (both
    neighbours return) or, where one neighbour is missing, across the other neighbour: a steep
    surface, not a ridge or an edge.

    Works on the flattened image (contiguous, so fast): along axis 1 a neighbour is 1 away,
    along axis 0 it is W away; differences that wrap from one row's end to the next row's
    start are marked invalid.

    Returns:
        (H, W) float32 ``dz / z_other``, the chosen difference (in the direction of increasing
        row or column) over the depth of the other pixel of the difference (garbage where
        undefined), and the (H, W) bool mask where it is defined.
    """
    h, w = z.shape
    n = z.size
    s = w if axis == 0 else 1
    zf, vf = z.reshape(-1), valid.reshape(-1)
    # dz[i] (i in [0, n + 3s)) is the difference into pixel i - s from pixel i - 2s; 0 where
    # either end is missing or has no return (cost inf there)
    dz = np.empty(n + 3 * s, dtype=np.float32)
    cost = np.empty(n + 3 * s, dtype=np.float32)
    end = max(n + s, 2 * s)  # [2s, end) are the differences inside the image, the rest pads
    dz[: 2 * s] = dz[end:] = 0
    cost[: 2 * s] = cost[end:] = np.inf
    if n > s:
        inner = slice(2 * s, n + s)
        np.subtract(zf[s:], zf[:-s], out=dz[inner])
        broken = ~(vf[s:] & vf[:-s])
        if s == 1:
            broken[w - 1 :: w] = True  # into the first pixel of a row from the previous row
        dz[inner][broken] = 0
        np.abs(dz[inner], out=cost[inner])
        cost[inner][broken] = np.inf
    c_prev, c_next = cost[s : n + s], cost[2 * s : n + 2 * s]
    use_next = _select_mask(c_next < c_prev)
    with np.errstate(divide="ignore", invalid="ignore"):
        # both relative differences (beyond the border the other depth is 0), then the chosen
        prev = np.empty(n, dtype=np.float32)
        np.divide(dz[s : 2 * s], np.float32(0), out=prev[:s])
        np.divide(dz[2 * s : n + s], zf[: n - s], out=prev[s:])
        nxt = np.empty(n, dtype=np.float32)
        np.divide(dz[2 * s : n + s], zf[s:], out=nxt[: n - s])
        np.divide(dz[n + s : n + 2 * s], np.float32(0), out=nxt[n - s :])
        grad = _select(use_next, nxt, prev, out=nxt)
    small = cost <= jump
    rise, fall = dz > 0, dz < 0  # a missing difference is neither
    flat = ~(rise | fall)
    # mono[i]: differences i and i + 1 (i in [0, n + 2s)) have the same sign, not 0
    mono = rise[:-s] & rise[s:]
    mono |= fall[:-s] & fall[s:]

    def at(arr: np.ndarray, i: int) -> np.ndarray:
        """Per pixel k, difference i: 0 into k - s, 1 into k (prev), 2 out of k (next), 3 the
        one after."""
        return arr[i * s : n + i * s]

    defined = at(small, 1) | at(small, 2)
    defined |= at(mono, 1)  # monotone across the pixel
    defined |= at(mono, 2) & at(flat, 1)  # or past a missing side
    defined |= at(mono, 0) & at(flat, 2)
    defined &= vf
    return grad.reshape(h, w), defined.reshape(h, w)


def incidence_cos(
    depth: np.ndarray, valid: np.ndarray, intr: Intrinsics, discontinuity_m: float
) -> np.ndarray:
    """Cosine of the angle between the surface normal and the viewing ray, per pixel.

    The normal is the cross product of the finite-difference tangents of the back-projected
    surface, ``P(u') - P(u)`` and ``P(v') - P(v)`` with the neighbours u', v' chosen one-sided
    (see :func:`_gradient`). With ``P = z r``, ``r = ((u + 0.5 - cx) / fx, (v + 0.5 - cy) / fy,
    1) = (a, b, 1)``, the tangent along u is ``dz r + z' r_u`` (``z'`` the neighbour's depth,
    ``r_u = (1 / fx, 0, 0)``), and the cross product reduces to a normal proportional to
    ``(-gu, -gv, 1 + a gu + b gv)`` with ``gu = fx dz_u / z'_u``, ``gv = fy dz_v / z'_v``; its
    dot product with ``r`` is 1, so ``cos = 1 / (|n| |r|)``. This is exact for a plane.

    Args:
        depth: (H, W) float32 metres, z-depth.
        valid: (H, W) bool, where ``depth`` is a return.
        intr: the camera.
        discontinuity_m: metres; differences larger than this are edges, not tangents (see the
            module docstring for steep surfaces).

    Returns:
        (H, W) float32 in [0, 1]; 1 where the normal is undefined (no return, an isolated pixel,
        a ridge one pixel wide), i.e. such pixels count as facing the camera.
    """
    z = np.where(valid, depth, np.float32(0)).astype(np.float32, copy=False)
    return _incidence_cos(z, valid, intr, discontinuity_m)


def _incidence_cos(
    z: np.ndarray, valid: np.ndarray, intr: Intrinsics, discontinuity_m: float
) -> np.ndarray:
    """:func:`incidence_cos` of a float32 ``z`` that is already 0 where ``valid`` is False."""
    h, w = z.shape
    a, b, inv_r = _rays(intr, h, w)
    cos = np.empty((h, w), dtype=np.float32)
    first, end = _row_span(valid)
    cos[:first] = cos[end:] = 1  # rows without a return have no normal
    rows = max(8, _BLOCK_PIXELS // max(w, 1))
    for r0 in range(first, end, rows):  # blocks of rows, with the 2 rows either side they look at
        r1 = min(r0 + rows, end)
        a0, a1 = max(r0 - 2, 0), min(r1 + 2, h)
        block = _incidence_cos_block(
            z[a0:a1], valid[a0:a1], a, b[a0:a1], inv_r[a0:a1], intr, discontinuity_m
        )
        cos[r0:r1] = block[r0 - a0 : r1 - a0]
    return cos


def _incidence_cos_block(
    z: np.ndarray,
    valid: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    inv_r: np.ndarray,
    intr: Intrinsics,
    jump: float,
) -> np.ndarray:
    """:func:`incidence_cos` of a block of whole rows (its first and last rows as borders)."""
    gu, ok_u = _gradient(z, valid, 1, jump)
    gv, ok_v = _gradient(z, valid, 0, jump)
    gu *= np.float32(intr.fx)
    gv *= np.float32(intr.fy)
    with np.errstate(invalid="ignore", over="ignore"):
        nz = a * gu
        nz += b * gv
        nz += 1
        gu *= gu
        gv *= gv
        nz *= nz
        nz += gu
        nz += gv  # |n|^2
        cos = np.sqrt(nz, out=nz)
        np.divide(inv_r, cos, out=cos)
    cos[~(ok_u & ok_v)] = 1  # an undefined normal faces the camera
    return np.minimum(cos, np.float32(1), out=cos)


def _row_span(valid: np.ndarray) -> tuple[int, int]:
    """The first row with a return and the one after the last ((0, 0) without any)."""
    rows = np.flatnonzero(valid.any(axis=1))
    return (int(rows[0]), int(rows[-1]) + 1) if rows.size else (0, 0)


@functools.lru_cache(maxsize=8)
def _rays(intr: Intrinsics, h: int, w: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(1, W) x/z and (H, 1) y/z of the pixel rays, and (H, W) 1 / |(x/z, y/z, 1)|; float32,
    read-only (cached per camera)."""
    a = ((np.arange(w) + 0.5 - intr.cx) / intr.fx)[None, :]
    b = ((np.arange(h) + 0.5 - intr.cy) / intr.fy)[:, None]
    out = tuple(x.astype(np.float32) for x in (a, b, 1 / np.sqrt(1 + a * a + b * b)))
    for x in out:
        x.flags.writeable = False
    return out


def _window_extreme(a: np.ndarray, before: int, after: int, fn) -> np.ndarray:
    """``fn`` (np.minimum, np.maximum, np.logical_or) over offsets [-before, after] along both
    image axes of an (H, W) array; a new array.

    Pixels near the border take the extreme of the neighbours they have (scipy.ndimage's
    ``mode="nearest"`` gives the same for a minimum or a maximum). Shifts run on the flattened
    image (on 2-D views they are several times slower); along rows the few columns where a shift
    wraps into the next row are redone.
    """
    h, w = a.shape
    # along axis 0: whole rows, contiguous in the flattened image
    src = _shift_extreme(a, w, min(before, h - 1), min(after, h - 1), fn)
    # along axis 1
    out = _shift_extreme(src, 1, min(before, w - 1), min(after, w - 1), fn)
    for j in sorted({*range(min(before, w)), *range(max(w - after, 0), w)}):  # wrapped columns
        col = out[:, j]
        np.copyto(col, src[:, max(j - before, 0)])
        for k in range(max(j - before, 0) + 1, min(j + after, w - 1) + 1):
            fn(col, src[:, k], out=col)  # column by column: fn.reduce over a few is slower
    return out


def _shift_extreme(a: np.ndarray, step: int, before: int, after: int, fn) -> np.ndarray:
    """``fn`` over the elements ``d * step`` away in the flattened ``a``, d in [-before, after]
    (those that exist); a new array, which the first shift writes (no copy of ``a`` first)."""
    af = a.reshape(-1)
    out = np.empty_like(a)
    of = out.reshape(-1)
    acc = af  # the extreme over the offsets so far: ``a`` itself before the first shift
    for d in (*range(step, step * after + 1, step), *range(-step, -step * before - 1, -step)):
        dst, src = (slice(None, -d), slice(d, None)) if d > 0 else (slice(-d, None), slice(None, d))
        fn(acc[dst], af[src], out=of[dst])
        if acc is af:  # the elements without a neighbour d away keep their own value
            rest = slice(-d, None) if d > 0 else slice(None, -d)
            of[rest] = af[rest]
            acc = of
    if acc is af:
        np.copyto(out, a)
    return out


def _far_where_missing(z: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """A copy of ``z`` with ``_FAR`` where there is no return (no return counts as far away).

    The same as ``np.where(valid, z, _FAR)``, which branches per pixel and costs twice as much.
    """
    z_far = z.copy()
    np.copyto(z_far, _FAR, where=~valid)
    return z_far


def _neighbour_range(z: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smallest and largest return in each pixel's 3x3 neighbourhood (itself included), for a
    ``z`` that is 0 where there is no return.

    ``_FAR`` and 0 where the neighbourhood has no return.
    """
    lo = _window_extreme(_far_where_missing(z, valid), 1, 1, np.minimum)
    hi = _window_extreme(z, 1, 1, np.maximum)  # 0 (no return) is below every return
    return lo, hi


def _edge_band(z: np.ndarray, valid: np.ndarray, jump: float, radius: int) -> np.ndarray:
    """Pixels within ``radius`` pixels (chessboard) of a pixel next to an edge.

    A pixel is next to an edge when a 3x3 neighbour differs from it by more than ``jump``, or
    when it returns and a neighbour does not, or the other way round.
    """
    z_far = _far_where_missing(z, valid)
    lo = _window_extreme(z_far, 1, 1, np.minimum)
    hi = _window_extreme(z_far, 1, 1, np.maximum)
    # np.where(valid, <a jump to a neighbour>, <a neighbour returns>), without its branches
    edge = (hi - z > jump) | (z - lo > jump)
    edge &= valid
    edge |= (lo < _FAR) & ~valid
    if radius > 0:
        edge = _window_extreme(edge, radius, radius, np.logical_or)
    return edge


def _bernoulli_subset(rng: np.random.Generator, n: int, p: float) -> np.ndarray:
    """Indices in [0, n), each present independently with probability ``p`` (sorted)."""
    if n == 0 or p <= 0:
        return np.empty(0, dtype=np.int64)
    if p >= 1:
        return np.arange(n)
    k = int(rng.binomial(n, p))
    return np.sort(rng.choice(n, size=k, replace=False))


def _theta(cos: np.ndarray) -> np.ndarray:
    """Incidence angle in radians from its cosine, clipped to :data:`MAX_INCIDENCE_DEG`."""
    return np.minimum(np.arccos(np.clip(cos, 0, 1)), np.float32(np.deg2rad(MAX_INCIDENCE_DEG)))


def apply_sensor_noise(
    depth: np.ndarray,
    part_id: np.ndarray,
    intrinsics: Intrinsics,
    rng: np.random.Generator,
    cfg: SensorNoiseConfig,
) -> np.ndarray:
    """What the configured depth camera reports for an exact depth image.

    Args:
        depth: (H, W) float metres, exact z-depth; 0 (or a non-finite value) = no return.
        part_id: (H, W) int labels of the render; only the background label (-1) is used, as
            "no return". The labels are not changed: the caller keeps the exact part id of each
            pixel, and a pixel that lost its depth has depth 0.
        intrinsics: the camera that rendered ``depth``.
        rng: the source of every random draw.
        cfg: the effects and their magnitudes.

    Returns:
        (H, W) float32 metres, 0 where there is no return. ``depth`` is not modified.
    """
    depth = np.asarray(depth)
    if depth.ndim != 2 or np.shape(part_id) != depth.shape:
        raise ValueError(
            f"depth and part_id must be (H, W) of the same shape, got {depth.shape}"
            f" and {np.shape(part_id)}"
        )
    h, w = depth.shape
    z = np.array(depth, dtype=np.float32, order="C")  # a C-ordered copy: flat views below
    valid = np.isfinite(z) & (z > 0)
    valid &= np.asarray(part_id) != BACKGROUND
    z[~valid] = 0
    z_flat, valid_flat = z.reshape(-1), valid.reshape(-1)  # views
    jump = cfg.discontinuity_m
    needs_angle = (
        cfg.grazing_enabled
        or (cfg.lateral_enabled and cfg.lateral_angle_coeff_px > 0)
        or (cfg.axial_enabled and cfg.axial_angle_coeff_m > 0 and cfg.axial_angle_deg_limit < 90)
    )
    cos = _incidence_cos(z, valid, intrinsics, jump) if needs_angle else None
    cos_flat = None if cos is None else cos.reshape(-1)

    # 2-3. dropouts from the exact geometry
    if cfg.grazing_enabled:
        valid &= cos >= np.float32(math.cos(math.radians(cfg.grazing_dropout_deg)))
    if cfg.thin_enabled and cfg.thin_dropout_prob > 0:
        # a closing (max then min) with a square one pixel wider than a thin structure fills
        # whatever is narrower and nearer than its surroundings
        size = cfg.thin_dropout_px + 1
        before, after = size // 2, size - 1 - size // 2
        z_far = _far_where_missing(z, valid)
        closed = _window_extreme(
            _window_extreme(z_far, before, after, np.maximum), after, before, np.minimum
        )
        thin = np.flatnonzero(valid & (closed - z > jump))
        valid_flat[thin[_bernoulli_subset(rng, thin.size, cfg.thin_dropout_prob)]] = False
    z[~valid] = 0

    # 4. lateral jitter of edges
    if cfg.lateral_enabled and cfg.lateral_sigma_px > 0:
        # offsets up to twice the largest sigma are covered by the band
        steepest = math.radians(
            min(cfg.grazing_dropout_deg if cfg.grazing_enabled else 90.0, MAX_INCIDENCE_DEG)
        )
        reach = cfg.lateral_sigma_px + cfg.lateral_angle_coeff_px * steepest / (
            math.pi / 2 - steepest
        )
        radius = max(0, math.ceil(2 * reach) - 1)
        band = np.flatnonzero(_edge_band(z, valid, jump, radius))
        if band.size:
            sigma = np.full(band.size, cfg.lateral_sigma_px, dtype=np.float32)
            if cos_flat is not None and cfg.lateral_angle_coeff_px > 0:
                theta = _theta(cos_flat[band])
                sigma += np.float32(cfg.lateral_angle_coeff_px) * theta / (np.pi / 2 - theta)
            offsets = np.rint(rng.standard_normal((2, band.size), dtype=np.float32) * sigma)
            offsets = offsets.astype(np.int64)
            rows = np.clip(band // w + offsets[0], 0, h - 1)
            cols = np.clip(band % w + offsets[1], 0, w - 1)
            src = rows * w + cols
            z_flat[band] = z_flat[src]
            valid_flat[band] = valid_flat[src]
            if cos_flat is not None:
                cos_flat[band] = cos_flat[src]

    # 5. flying pixels at discontinuities
    if cfg.flying_enabled and cfg.flying_pixel_prob > 0:
        lo, hi = _neighbour_range(z, valid)
        behind, in_front = hi - z, z - lo  # the largest gap to a farther and a nearer return
        cand = np.flatnonzero(valid & ((behind > jump) | (in_front > jump)))
        fly = cand[_bernoulli_subset(rng, cand.size, cfg.flying_pixel_prob)]
        if fly.size:
            zf = z_flat[fly]
            on_near_side = behind.reshape(-1)[fly] >= in_front.reshape(-1)[fly]
            front = np.where(on_near_side, zf, lo.reshape(-1)[fly])
            back = np.where(on_near_side, hi.reshape(-1)[fly], zf)
            t = rng.random(fly.size, dtype=np.float32)
            z_flat[fly] = front + t * (back - front)

    # 6. axial noise (drawn for every pixel; those without a return are zeroed at the end)
    if cfg.axial_enabled:
        codes = rng.integers(0, 1 << 16, size=z.shape, dtype=np.uint16)
        angle_term = (
            cos is not None and cfg.axial_angle_coeff_m > 0 and cfg.axial_angle_deg_limit < 90
        )
        limit = np.float32(math.cos(math.radians(cfg.axial_angle_deg_limit)))
        rows = max(1, _BLOCK_PIXELS // max(w, 1))
        first, end = _row_span(valid)  # other rows have no return: their noise would be zeroed
        for r0 in range(first, end, rows):  # in blocks of rows
            r1 = min(r0 + rows, end)
            zb = z[r0:r1]
            sigma = zb - np.float32(cfg.axial_z0_m)
            sigma *= sigma
            sigma *= np.float32(cfg.axial_b_per_m)
            sigma += np.float32(cfg.axial_a_m)
            if angle_term:
                steep = cos[r0:r1] < limit
                steep &= valid[r0:r1]
                if steep.any():
                    theta = _theta(cos[r0:r1][steep])
                    sigma[steep] += (
                        np.float32(cfg.axial_angle_coeff_m)
                        / np.sqrt(zb[steep])
                        * (theta / (np.float32(np.pi / 2) - theta)) ** 2
                    )
            sigma *= _NORMAL_TABLE.take(codes[r0:r1])
            zb += sigma

    # 7. random dropout: every pixel is lost with the probability (it matters where one returns)
    if cfg.random_dropout_enabled and cfg.random_dropout_prob > 0:
        valid_flat[_bernoulli_subset(rng, valid.size, cfg.random_dropout_prob)] = False

    # 8. quantisation
    if cfg.quantisation_enabled:
        q = np.float32(cfg.quantisation_m)
        z = np.rint(z / q) * q

    # 9. range
    valid &= z > 0
    if cfg.range_enabled:
        valid &= (z >= np.float32(cfg.min_depth_m)) & (z <= np.float32(cfg.max_depth_m))
    z[~valid] = 0
    return z
