"""Exact intersection volume of two oriented boxes, vectorised over many pairs.

Used by :func:`metrics.box_iou.obb_iou_batch`. A pair is given in box A's frame, where A is the
axis-aligned box ``[-a, a]`` and B has rotation ``R`` and centre ``t``.

Method (exact up to floating-point rounding). The intersection ``I = A ∩ B`` is a convex polytope
whose faces lie on the 12 face planes. Each face of A, a rectangle, is clipped by B's 6
half-spaces (Sutherland-Hodgman in the face's own 2D coordinates) and each face of B, in B's
frame, by A's 6; the clipped polygons are exactly the faces of ``I``. The divergence theorem then
gives the volume from the face areas alone::

    3 V = sum_f (n_f . (p_f - o)) area_f

with ``o`` the centre of A: a face of A on axis i contributes ``a_i area``, a face of B with
outward normal ``n`` on axis j contributes ``(b_j + n . t) area``.

Only the planes that cut a face's rectangle are applied to it (a plane that leaves the whole
rectangle inside cannot cut the clipped polygon either; one that leaves it all outside empties
the face), which on realistic tracking errors leaves about 1.8 clips per face instead of 6. The
polygons are stored vertex-major, ``(vertex, face)``, so that every operation runs along long
contiguous rows.

Degenerate contacts (an edge of one box lying in a face of the other) cost nothing but rounding:
Sutherland-Hodgman is continuous in its inputs, and a polygon whose inside run rounding has broken
goes through the general form of the step. Two configurations need care:

- a face of A coplanar with a plane of B (all four corners within ``COPLANAR_RTOL`` of the boxes'
  size, that is within rounding): with the same outward normal B's plane and face are dropped (A's
  face carries that part of the surface), with opposite normals the boxes only touch and the
  volume is 0;
- a face and a plane of the other box that are nearly, but not, parallel (the sine of their
  angle at most ``NEAR_PARALLEL_SIN``) and cross within the face: where the crossing line falls is
  ill-conditioned (rounding over the angle), and the two faces' shares of the surface are clipped
  independently, so the volume would be off by up to ``1e-16 / sin`` of itself. Those pairs are
  reported as not done, for the caller's half-space path. None of 100,000 realistic tracking
  errors (a few degrees) gets there.
"""

from __future__ import annotations

import numpy as np

COPLANAR_RTOL = 1e-12
"""Relative tolerance (of the larger box's largest half-extent) for coplanar faces."""

NEAR_PARALLEL_SIN = 1e-6
"""A face and a plane closer to parallel than this, and crossing within the face, are left to the
caller's slower path."""

_BUFFER = 16
"""Vertex slots per polygon. A convex clip adds at most one vertex (4 + 6 = 10); a general step
on a rounding-broken polygon may add more, and a polygon that outgrows the buffer is reported as
not done, for the caller's slower path."""

# Faces of a box, in the order +x, -x, +y, -y, +z, -z of its own axes.
_FACE_AXIS = np.repeat(np.arange(3), 2)
_FACE_SIGN = np.tile(np.array([1.0, -1.0]), 3)
_FACE_U = (_FACE_AXIS + 1) % 3
_FACE_V = (_FACE_AXIS + 2) % 3


def box_planes(rot: np.ndarray, centre: np.ndarray, half: np.ndarray):
    """The 6 face planes of posed boxes as outward half-spaces ``n . x <= c``.

    Args:
        rot: (N, 3, 3) box rotations (columns: the box axes) in the working frame.
        centre: (N, 3) box centres in the working frame.
        half: (N, 3) half side lengths.

    Returns:
        ``(normals (N, 6, 3), offsets (N, 6))``, faces in the order of ``_FACE_AXIS``.
    """
    normals = np.swapaxes(rot, -1, -2)[:, _FACE_AXIS, :] * _FACE_SIGN[None, :, None]
    offsets = half[:, _FACE_AXIS] + np.einsum("nfk,nk->nf", normals, centre)
    return normals, offsets


def face_halfplanes(half: np.ndarray, normals: np.ndarray, offsets: np.ndarray):
    """Each plane of the other box restricted to each face of an origin-centred box.

    Args:
        half: (N, 3) half extents of the box whose faces are clipped (in its own frame).
        normals: (N, 6, 3) the other box's plane normals in this box's frame.
        offsets: (N, 6) their offsets.

    Returns:
        ``(au, av, c, facing)``, each (N, 6 faces, 6 planes): the half-plane
        ``au u + av v <= c`` in the face's coordinates ``u = x[_FACE_U[f]]``,
        ``v = x[_FACE_V[f]]``, and ``facing = n_f . n_g``.
    """
    by_axis = np.swapaxes(normals, 1, 2)  # (N, 3, 6 planes); indexing it gives C order
    au = by_axis[:, _FACE_U, :]
    av = by_axis[:, _FACE_V, :]
    facing = by_axis[:, _FACE_AXIS, :] * _FACE_SIGN[None, :, None]
    # On face f the coordinate along its axis is s_f h_i, so there n_w x_w = h_i facing.
    c = offsets[:, None, :] - half[:, _FACE_AXIS][:, :, None] * facing
    return au, av, c, facing


def _interpolate(x, y, d, i, j, cols):
    """Where the edges ``i -> j`` of polygons ``cols`` cross the clip line (vertex-major)."""
    d0, d1 = d[i, cols], d[j, cols]
    # On a crossing edge one of d0, d1 is <= 0 and the other > 0, so never 0 / 0; columns
    # without a crossing are computed too (vectorised) and discarded by the caller.
    x0, y0 = x[i, cols], y[i, cols]
    with np.errstate(all="ignore"):
        frac = d0 / (d0 - d1)
        return x0 + frac * (x[j, cols] - x0), y0 + frac * (y[j, cols] - y0)


def sutherland_hodgman(x, y, d, inside, count):
    """The general Sutherland-Hodgman step, for any closed polygon.

    A convex polygon has one contiguous run of inside vertices, and :func:`_clip` keeps that run
    in place. Rounding can break the run only when vertices lie within rounding of the clip line;
    those polygons go through this general form, whose output has the right signed area for any
    closed polygon.

    Args:
        x, y: (W, M) vertices, vertex-major; d: (W, M) signed distances to the clip line;
            inside: (W, M) bool, valid vertices with ``d <= 0``; count: (M,) valid vertices.

    Returns:
        ``(x, y, count)`` of the clipped polygons, ``(W', M)`` with ``W' = max(W, max(count))``.
    """
    w, m = x.shape
    slots = np.arange(w)[:, None]
    nxt = np.where(slots + 1 < count, slots + 1, 0)
    inside_next = np.take_along_axis(inside, nxt, axis=0)
    cross = (inside != inside_next) & (slots < count)
    emit = inside.astype(np.intp) + cross
    new_count = emit.sum(axis=0)
    pos = np.cumsum(emit, axis=0) - emit
    width = max(w, int(new_count.max()) if m else 0)
    ox, oy = np.zeros((width, m)), np.zeros((width, m))
    v, r = np.nonzero(inside)
    ox[pos[v, r], r], oy[pos[v, r], r] = x[v, r], y[v, r]
    v, r = np.nonzero(cross)
    px, py = _interpolate(x, y, d, v, nxt[v, r], r)
    slot = pos[v, r] + inside[v, r]
    ox[slot, r], oy[slot, r] = px, py
    return ox, oy, new_count


def _clip(x, y, count, au, av, c, width: int) -> int:
    """Clip polygons by one half-plane each, in place.

    Args:
        x, y: (W_buffer, M) vertex buffers, vertex-major; polygon m holds ``count[m]`` vertices
            in order, and only the first ``width`` rows are in use.
        count: (M,) int, updated in place (0: empty; -1: outgrew the buffer).
        au, av, c: (M,) the half-planes ``au u + av v <= c`` to keep.
        width: rows in use on entry.

    Returns:
        Rows in use on exit.
    """
    m = count.shape[0]
    xs, ys = x[:width], y[:width]
    d = xs * au + ys * av - c
    slots = np.arange(width)[:, None]
    inside = (d <= 0.0) & (slots < count)
    n_in = inside.sum(axis=0)
    cut = (n_in > 0) & (n_in < count)
    count[(n_in == 0) & (count > 0)] = 0  # emptied; an overflowed polygon keeps its -1
    if not cut.any():
        return width
    safe = np.maximum(count, 1)
    nxt = np.where(slots + 1 < count, slots + 1, 0)
    exits = inside & ~np.take_along_axis(inside, nxt, axis=0)
    n_exit = exits.sum(axis=0)
    simple = cut & (n_exit == 1)
    # One contiguous inside run k..e (cyclic): it moves to the front, then the exit point (on
    # edge e -> e+1) and the entry point (on edge k-1 -> k).
    e = (exits * slots).sum(axis=0)
    e = np.where(simple, e, 0)
    k = (e - n_in + 1) % safe
    cols = np.arange(m)
    ex, ey = _interpolate(xs, ys, d, e, (e + 1) % safe, cols)
    kx, ky = _interpolate(xs, ys, d, (k - 1) % safe, k, cols)
    out = np.arange(width + 1)[:, None]
    src = (k + out) % safe
    gx = xs[src, cols]
    gy = ys[src, cols]
    keep = out < n_in
    at_exit = out == n_in
    new_x = np.where(keep, gx, np.where(at_exit, ex, kx))
    new_y = np.where(keep, gy, np.where(at_exit, ey, ky))
    rows = min(width + 1, x.shape[0])
    x[:rows] = np.where(simple, new_x[:rows], x[:rows])
    y[:rows] = np.where(simple, new_y[:rows], y[:rows])
    new_count = n_in + 2
    count[simple] = np.where(new_count <= rows, new_count, -1)[simple]
    width = rows
    general = np.flatnonzero(cut & ~simple)
    if general.size:
        gx, gy, gcount = sutherland_hodgman(
            xs[:, general], ys[:, general], d[:, general], inside[:, general], count[general]
        )
        rows = min(gx.shape[0], x.shape[0])
        x[:rows, general], y[:rows, general] = gx[:rows], gy[:rows]
        count[general] = np.where(gcount <= x.shape[0], gcount, -1)
        width = max(width, rows)
    return width


def _polygon_area(x: np.ndarray, y: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Signed (counter-clockwise positive) shoelace area of each column's ``count`` vertices."""
    slots = np.arange(x.shape[0])[:, None]
    nxt = np.where(slots + 1 < count, slots + 1, 0)
    xn = np.take_along_axis(x, nxt, axis=0)
    yn = np.take_along_axis(y, nxt, axis=0)
    return 0.5 * np.where(slots < count, x * yn - xn * y, 0.0).sum(axis=0)


def clipped_face_areas(hu, hv, au, av, c):
    """Area of rectangles ``[-hu, hu] x [-hv, hv]`` inside the intersection of 6 half-planes.

    Args:
        hu, hv: (M,) half side lengths of the rectangles.
        au, av, c: (M, 6) the half-planes ``au u + av v <= c`` (``c = inf``: ignored).

    Returns:
        ``(areas (M,), ok (M,) bool)``; ``ok`` is False where a polygon outgrew the buffer.
    """
    m = hu.shape[0]
    # Classify every plane against the whole rectangle: its largest and smallest a . p are
    # +-reach, so the rectangle is all inside when reach <= c and all outside when -reach > c.
    reach = np.abs(au) * hu[:, None] + np.abs(av) * hv[:, None]
    empty = (-reach > c).any(axis=1)
    cuts = (reach > c) & ~empty[:, None]
    n_cuts = cuts.sum(axis=1)
    areas = np.where(empty, 0.0, 4.0 * hu * hv)
    ok = np.ones(m, dtype=bool)
    # Faces that need clipping, most cuts first (a counting sort), so that the faces still being
    # clipped at step g are a prefix; within a face, its cutting planes first.
    faces = np.concatenate([np.flatnonzero(n_cuts == k) for k in range(6, 0, -1)])
    if faces.size == 0:
        return areas, ok
    cuts_f = cuts[faces]
    rank = np.where(
        cuts_f,
        np.cumsum(cuts_f, axis=1) - 1,
        n_cuts[faces][:, None] + np.cumsum(~cuts_f, axis=1) - 1,
    )
    column = np.arange(faces.size)[:, None]
    au_s, av_s, c_s = np.empty((3, 6, faces.size))
    au_s[rank, column], av_s[rank, column], c_s[rank, column] = au[faces], av[faces], c[faces]
    steps = n_cuts[faces]
    x = np.zeros((_BUFFER, faces.size))
    y = np.zeros((_BUFFER, faces.size))
    # Counter-clockwise rectangles in (u, v): (+,+), (-,+), (-,-), (+,-).
    x[:4] = hu[faces] * np.array([1.0, -1.0, -1.0, 1.0])[:, None]
    y[:4] = hv[faces] * np.array([1.0, 1.0, -1.0, -1.0])[:, None]
    count = np.full(faces.size, 4, dtype=np.intp)
    width = 4
    for g in range(6):
        p = int(np.count_nonzero(steps > g))
        if p == 0:
            break
        width = _clip(x[:, :p], y[:, :p], count[:p], au_s[g, :p], av_s[g, :p], c_s[g, :p], width)
    ok[faces] = count >= 0
    areas[faces] = _polygon_area(x[:width], y[:width], np.maximum(count, 0))
    return areas, ok


def intersection_volume(rot: np.ndarray, t: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Exact volume of ``A ∩ B`` for N pairs, in A's frame.

    Args:
        rot: (N, 3, 3) float64, B's rotation in A's frame (``R_A^T R_B``).
        t: (N, 3) float64, B's centre in A's frame (``R_A^T (t_B - t_A)``), metres.
        a: (N, 3) float64, A's half side lengths, metres.
        b: (N, 3) float64, B's half side lengths, metres.

    Returns:
        ``(volume (N,) float64 m^3, ok (N,) bool)``. Where ``ok`` is False (a face and a plane
        nearly parallel, see the module docstring, or a polygon that outgrew its buffer) the
        volume must be computed another way.
    """
    n = rot.shape[0]
    rot_t = np.swapaxes(rot, -1, -2)
    # B's planes in A's frame; A's planes in B's frame (where A's centre is -R^T t).
    nb, cb = box_planes(rot, t, b)
    na, ca = box_planes(rot_t, -np.einsum("nij,nj->ni", rot_t, t), a)
    au_a, av_a, c_a, facing = face_halfplanes(a, nb, cb)
    au_b, av_b, c_b, _ = face_halfplanes(b, na, ca)
    # Coplanar: a face of A whose four corners lie within tol of a plane of B.
    tol = COPLANAR_RTOL * np.maximum(a.max(axis=1), b.max(axis=1))
    reach_a = np.abs(au_a) * a[:, _FACE_U, None] + np.abs(av_a) * a[:, _FACE_V, None]
    flat = np.abs(c_a) + reach_a <= tol[:, None, None]
    touching = (flat & (facing < 0)).any(axis=(1, 2))
    drop_b = (flat & (facing > 0)).any(axis=1)  # (N, 6) planes (and faces) of B
    # Nearly parallel face-plane pairs that cross within a face (of A, or of B: indexed [g, f]).
    reach_b = np.abs(au_b) * b[:, _FACE_U, None] + np.abs(av_b) * b[:, _FACE_V, None]
    crosses_a = (reach_a > c_a) & (-reach_a <= c_a)
    crosses_b = np.swapaxes((reach_b > c_b) & (-reach_b <= c_b), 1, 2)
    near_parallel = np.hypot(au_a, av_a) <= NEAR_PARALLEL_SIN  # sin of the angle of n_f, n_g
    ill = (near_parallel & ~flat & (crosses_a | crosses_b)).any(axis=(1, 2)) & ~touching
    c_a = np.where(drop_b[:, None, :], np.inf, c_a)
    hu = np.concatenate([a[:, _FACE_U], b[:, _FACE_U]], axis=1).reshape(-1)
    hv = np.concatenate([a[:, _FACE_V], b[:, _FACE_V]], axis=1).reshape(-1)

    def faces_first(p, q):
        return np.concatenate([p, q], axis=1).reshape(n * 12, 6)

    areas, ok = clipped_face_areas(
        hu, hv, faces_first(au_a, au_b), faces_first(av_a, av_b), faces_first(c_a, c_b)
    )
    areas = areas.reshape(n, 12)
    area_a, area_b = areas[:, :6], np.where(drop_b, 0.0, areas[:, 6:])
    # 3V = sum_A a_i area + sum_B (b_j + n_g . t) area, with n_g . t = s (R^T t)_j.
    tau = np.einsum("nij,ni->nj", rot, t)
    lever_b = b[:, _FACE_AXIS] + _FACE_SIGN[None, :] * tau[:, _FACE_AXIS]
    vol = ((a[:, _FACE_AXIS] * area_a).sum(axis=1) + (lever_b * area_b).sum(axis=1)) / 3.0
    vol = np.where(touching, 0.0, vol)
    vol = np.clip(vol, 0.0, 8.0 * np.minimum(a.prod(axis=1), b.prod(axis=1)))
    return vol, ok.reshape(n, 12).all(axis=1) & ~ill
