"""metrics.box_iou: exact oriented-box IoU (reference and batched paths) and the legacy AABB IoU."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from metrics import _box_clip, aabb_iou_legacy, box_iou, obb_iou, obb_iou_batch
from tests.geometry import axis_angle as _axis_angle
from tests.geometry import pose as _pose

PROPERTY = settings(
    max_examples=120,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def _batch1(pa, ea, pb, eb) -> float:
    return float(
        obb_iou_batch(pa[None], np.asarray(ea, float)[None], pb[None], np.asarray(eb, float)[None])[
            0
        ]
    )


def _clip_iou(pa, ea, pb, eb) -> np.ndarray:
    """IoU through the vectorised clipping alone, whatever the fast paths would do; NaN where
    the clipping declines (nearly parallel faces, left to the half-space path)."""
    pa, pb = np.atleast_3d(pa).reshape(-1, 4, 4), np.atleast_3d(pb).reshape(-1, 4, 4)
    ea, eb = np.asarray(ea, float).reshape(-1, 3), np.asarray(eb, float).reshape(-1, 3)
    rot, t = box_iou._relative(pa, pb)
    vol, ok = _box_clip.intersection_volume(rot, t, ea / 2, eb / 2)
    va, vb = ea.prod(axis=1), eb.prod(axis=1)
    return np.where(ok, 100.0 * vol / (va + vb - vol), np.nan)


SIGNED_PERMUTATIONS = [
    np.diag(signs) @ np.eye(3)[list(perm)]
    for perm in itertools.permutations(range(3))
    for signs in itertools.product([1.0, -1.0], repeat=3)
]


# ---------------------------------------------------------------- analytic cases


def test_identical_boxes_are_100():
    pose = _pose(_axis_angle([1.0, 2.0, 0.5], 0.8), [0.1, -0.2, 1.3])
    ext = [0.3, 0.1, 0.45]
    assert obb_iou(pose, ext, pose, ext) == pytest.approx(100.0, abs=1e-9)
    assert _batch1(pose, ext, pose, ext) == 100.0
    assert _clip_iou(pose, ext, pose, ext)[0] == pytest.approx(100.0, abs=1e-9)


def test_disjoint_boxes_are_0():
    a = _pose(_axis_angle([0.0, 1.0, 1.0], 0.3), [0.0, 0.0, 1.0])
    b = _pose(_axis_angle([1.0, 0.0, 1.0], 1.1), [0.6, 0.0, 1.0])
    ext = [0.2, 0.2, 0.2]
    assert obb_iou(a, ext, b, ext) == 0.0
    assert _batch1(a, ext, b, ext) == 0.0
    assert _clip_iou(a, ext, b, ext)[0] == 0.0


def test_box_inside_another_is_the_volume_ratio():
    big = _pose(_axis_angle([0.3, -1.0, 0.2], 0.4), [0.2, 0.1, 1.0])
    small = big @ _pose(_axis_angle([1.0, 1.0, 1.0], 0.9), [0.05, -0.05, 0.02])
    e_big, e_small = [1.0, 0.8, 0.9], [0.2, 0.1, 0.3]
    expected = 100.0 * (0.2 * 0.1 * 0.3) / (1.0 * 0.8 * 0.9)
    assert obb_iou(big, e_big, small, e_small) == pytest.approx(expected, rel=1e-9)
    assert _batch1(big, e_big, small, e_small) == pytest.approx(expected, rel=1e-12)
    assert _batch1(small, e_small, big, e_big) == pytest.approx(expected, rel=1e-12)


def test_unit_cubes_offset_by_half_along_x_are_one_third():
    a, b = _pose(), _pose(t=[0.5, 0.0, 0.0])
    ones = [1.0, 1.0, 1.0]
    # Intersection 0.5, union 1.5.
    assert obb_iou(a, ones, b, ones) == pytest.approx(100.0 / 3.0, rel=1e-12)
    assert _batch1(a, ones, b, ones) == pytest.approx(100.0 / 3.0, rel=1e-14)
    assert _clip_iou(a, ones, b, ones)[0] == pytest.approx(100.0 / 3.0, rel=1e-12)


def test_cube_against_itself_rotated_45_degrees_about_z():
    """A square of side s and the same square turned by 45 degrees about its centre meet in a
    regular octagon whose inradius is s/2 (both squares' edges lie at distance s/2 from the
    centre, their normals 45 degrees apart): area 8 r^2 tan(22.5 deg) = 2 (sqrt2 - 1) s^2. The
    cubes' intersection is that octagon times s, so IoU = 2 (sqrt2 - 1) / (2 - 2 (sqrt2 - 1)) =
    (sqrt2 - 1) / (2 - sqrt2) = 1 / sqrt2: 70.71 %. (Their top and bottom faces are coplanar:
    the clipping path's coplanar case.)"""
    expected = 100.0 / np.sqrt(2.0)
    s = 0.37
    ext = [s, s, s]
    frame = _pose(_axis_angle([0.2, 0.9, -0.4], 1.2), [0.3, -0.1, 0.8])  # any common pose
    a = frame
    b = frame @ _pose(_axis_angle([0.0, 0.0, 1.0], np.pi / 4))
    assert obb_iou(a, ext, b, ext) == pytest.approx(expected, rel=1e-9)
    assert _batch1(a, ext, b, ext) == pytest.approx(expected, rel=1e-12)
    assert _clip_iou(a, ext, b, ext)[0] == pytest.approx(expected, rel=1e-12)


def test_monte_carlo_agreement_on_random_pairs():
    rng = np.random.default_rng(20260101)
    n_samples = 1_000_000
    poses_a, poses_b, ext_a, ext_b, mc = [], [], [], [], []
    for _ in range(20):
        a = _pose(_axis_angle(rng.normal(size=3), rng.uniform(0, np.pi)), rng.normal(size=3))
        delta = _pose(
            _axis_angle(rng.normal(size=3), np.radians(rng.uniform(0, 40))),
            rng.uniform(-0.05, 0.05, size=3),
        )
        b = a @ delta
        ea, eb = rng.uniform(0.05, 0.5, size=3), rng.uniform(0.05, 0.5, size=3)
        # Uniform samples in A (its frame, one row per axis), counted inside B.
        pts = (rng.random((3, n_samples)) - 0.5) * ea[:, None]
        local_b = delta[:3, :3].T @ (pts - delta[:3, 3, None])
        inside = np.abs(local_b) <= eb[:, None] / 2
        frac = np.count_nonzero(inside[0] & inside[1] & inside[2]) / n_samples
        inter = frac * ea.prod()
        mc.append(100.0 * inter / (ea.prod() + eb.prod() - inter))
        poses_a.append(a)
        poses_b.append(b)
        ext_a.append(ea)
        ext_b.append(eb)
    exact = obb_iou_batch(np.array(poses_a), np.array(ext_a), np.array(poses_b), np.array(ext_b))
    assert np.all(np.array(mc) > 1.0)  # the pairs do overlap
    np.testing.assert_allclose(exact, mc, atol=0.5)
    reference = [obb_iou(*args) for args in zip(poses_a, ext_a, poses_b, ext_b, strict=True)]
    np.testing.assert_allclose(exact, reference, atol=1e-9)


# ---------------------------------------------------------------- an exact rational oracle


def _exact_intersection_volume(rot: np.ndarray, t: np.ndarray, ea, eb) -> float:
    """Volume of ``[-ea/2, ea/2] ∩ (rot, t, eb)`` in exact rational arithmetic.

    The float inputs are taken exactly (``Fraction(float)``); B is the parallelepiped spanned by
    ``rot``'s columns, its face planes from its corners. Each face of either solid is clipped by
    the other's half-spaces, and the volume is ``sum_f p_f . S_f / 3`` with ``S_f`` the face's
    vector area. A face of B lying exactly in a face plane of A with the same orientation is
    skipped (that part of the surface is A's face). No rounding anywhere.
    """

    def dot(p, q):
        return p[0] * q[0] + p[1] * q[1] + p[2] * q[2]

    def cross(p, q):
        return [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]]

    def solid(rot, centre, ext):
        r = [[Fraction(float(rot[i][j])) for j in range(3)] for i in range(3)]
        c = [Fraction(float(v)) for v in centre]
        h = [Fraction(float(v)) / 2 for v in ext]
        faces, planes = [], []
        for ax in range(3):
            u, v = (ax + 1) % 3, (ax + 2) % 3
            for s in (1, -1):
                quad = []
                for su, sv in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
                    sign = [0, 0, 0]
                    sign[ax], sign[u], sign[v] = s, su, sv
                    quad.append(
                        [c[i] + sum(sign[j] * h[j] * r[i][j] for j in range(3)) for i in range(3)]
                    )
                e1 = [quad[1][i] - quad[0][i] for i in range(3)]
                e2 = [quad[2][i] - quad[1][i] for i in range(3)]
                n = cross(e1, e2)
                off = dot(n, quad[0])
                if dot(n, c) > off:  # orient outwards (and the polygon with it)
                    n, off, quad = [-x for x in n], -off, quad[::-1]
                faces.append(quad)
                planes.append((n, off))
        return faces, planes

    def clip(poly, n, off):
        out = []
        for i, p in enumerate(poly):
            q = poly[(i + 1) % len(poly)]
            dp, dq = dot(n, p) - off, dot(n, q) - off
            if dp <= 0:
                out.append(p)
            if (dp <= 0) != (dq <= 0):
                f = dp / (dp - dq)
                out.append([p[k] + f * (q[k] - p[k]) for k in range(3)])
        return out

    def same_plane(p, q):
        (n1, c1), (n2, c2) = p, q
        if any(x != 0 for x in cross(n1, n2)) or dot(n1, n2) <= 0:
            return False
        return c2 * dot(n1, n1) == c1 * dot(n2, n1)

    def term(poly):
        if len(poly) < 3:
            return Fraction(0)
        area = [Fraction(0)] * 3
        for i, p in enumerate(poly):
            area = [x + y for x, y in zip(area, cross(p, poly[(i + 1) % len(poly)]), strict=True)]
        return dot(poly[0], area) / 2

    faces_a, planes_a = solid(np.eye(3), np.zeros(3), ea)
    faces_b, planes_b = solid(rot, t, eb)
    total = Fraction(0)
    for faces, other, own, skip_coplanar in (
        (faces_a, planes_b, planes_a, False),
        (faces_b, planes_a, planes_b, True),
    ):
        for face, plane in zip(faces, own, strict=True):
            if skip_coplanar and any(same_plane(plane, pa) for pa in planes_a):
                continue
            poly = face
            for n, off in other:
                poly = clip(poly, n, off) if poly else poly
            total += term(poly)
    return float(total / 3)


def test_exact_rational_oracle_on_hard_configurations():
    """Nearly parallel faces (the clipping path's ill-conditioned case, sent to the half-space
    path), coplanar and touching faces, tiny rotations and general pairs, against exact
    rational arithmetic."""
    rng = np.random.default_rng(11)
    cases = []
    for angle in [0.0, 1e-13, 1e-10, 1e-8, 1e-6, 1e-4, 0.05, 1.0]:
        for kind in ("generic axis", "near coordinate axis", "shifted"):
            ea = rng.uniform(0.05, 0.5, 3)
            eb = ea.copy() if kind != "shifted" else ea * rng.uniform(0.9, 1.1, 3)
            axis = rng.normal(size=3)
            if kind == "near coordinate axis":
                axis = np.eye(3)[rng.integers(3)] + 1e-7 * rng.normal(size=3)
            offset = rng.normal(size=3) * (1e-7 if kind != "shifted" else 0.02)
            cases.append((_axis_angle(axis, angle), offset, ea, eb))
    # Coplanar tops with a turn about z, and the same boxes stacked (touching).
    ea, eb = np.array([0.3, 0.2, 0.1]), np.array([0.25, 0.3, 0.1])
    cases.append((_axis_angle([0.0, 0.0, 1.0], 0.3), np.array([0.01, 0.0, 0.0]), ea, eb))
    cases.append((_axis_angle([0.0, 0.0, 1.0], 0.3), np.array([0.01, 0.0, 0.1]), ea, eb))
    frame = _pose(_axis_angle([0.3, 0.1, 0.9], 0.7), [0.1, 0.2, 0.9])
    declined = 0
    for rot, offset, ea, eb in cases:
        exact_vol = _exact_intersection_volume(rot, offset, ea, eb)
        va, vb = ea.prod(), eb.prod()
        exact = 100.0 * exact_vol / (va + vb - exact_vol)
        a, b = frame, frame @ _pose(rot, offset)
        assert _batch1(_pose(), ea, _pose(rot, offset), eb) == pytest.approx(exact, abs=1e-8)
        assert obb_iou(_pose(), ea, _pose(rot, offset), eb) == pytest.approx(exact, abs=1e-8)
        clipped = _clip_iou(_pose(), ea, _pose(rot, offset), eb)[0]
        declined += int(np.isnan(clipped))
        assert np.isnan(clipped) or clipped == pytest.approx(exact, abs=1e-8)
        # Under a common pose, rounding of the composition adds its own ~1e-16 to the input.
        assert _batch1(a, ea, b, eb) == pytest.approx(exact, abs=1e-6)
    assert declined >= 2  # the half-space fallback was exercised


# ---------------------------------------------------------------- each path of the batch


def test_fast_paths_do_not_clip(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the clipping path was used")

    monkeypatch.setattr(box_iou._box_clip, "intersection_volume", refuse)
    rng = np.random.default_rng(7)
    rot = _axis_angle(rng.normal(size=3), 1.0)
    poses_a, poses_b, ext_a, ext_b = [], [], [], []
    for perm in SIGNED_PERMUTATIONS:  # aligned: the intersection is a box
        a = _pose(rot, rng.normal(size=3) * 0.1)
        poses_a.append(a)
        poses_b.append(a @ _pose(perm, rng.uniform(-0.1, 0.1, size=3)))
        ext_a.append(rng.uniform(0.05, 0.5, size=3))
        ext_b.append(rng.uniform(0.05, 0.5, size=3))
    a = _pose(rot, [0.0, 0.0, 1.0])
    poses_a += [a, a]  # identical; disjoint
    poses_b += [a.copy(), a @ _pose(_axis_angle([1.0, 1.0, 0.0], 0.5), [3.0, 0.0, 0.0])]
    ext_a += [[0.1, 0.2, 0.3]] * 2
    ext_b += [[0.1, 0.2, 0.3]] * 2
    args = (np.array(poses_a), np.array(ext_a), np.array(poses_b), np.array(ext_b))
    fast = obb_iou_batch(*args)
    reference = [obb_iou(*row) for row in zip(*args, strict=True)]
    np.testing.assert_allclose(fast, reference, atol=1e-9)
    assert fast[-2] == 100.0 and fast[-1] == 0.0


def test_fallback_to_halfspaces_when_clipping_declines(monkeypatch):
    rng = np.random.default_rng(8)
    n = 6
    a = np.tile(np.eye(4), (n, 1, 1))
    b = np.tile(np.eye(4), (n, 1, 1))
    for i in range(n):
        a[i, :3, :3] = _axis_angle(rng.normal(size=3), 1.0)
        b[i] = a[i] @ _pose(_axis_angle(rng.normal(size=3), 0.2), rng.uniform(-0.03, 0.03, 3))
    ea, eb = rng.uniform(0.1, 0.3, (n, 3)), rng.uniform(0.1, 0.3, (n, 3))
    normal = obb_iou_batch(a, ea, b, eb)
    real = box_iou._box_clip.intersection_volume

    def decline(*args):
        vol, ok = real(*args)
        return vol * np.nan, np.zeros_like(ok)

    monkeypatch.setattr(box_iou._box_clip, "intersection_volume", decline)
    np.testing.assert_allclose(obb_iou_batch(a, ea, b, eb), normal, atol=1e-9)


def test_general_sutherland_hodgman_step_survives_a_broken_inside_run():
    """Vertices within rounding of the clip line, alternately on either side: the convex fast
    step does not apply, and the general step must still give the right area."""
    eps = np.finfo(float).eps
    top = [1.0 + 2 * eps, 1.0 - eps, 1.0 + 2 * eps, 1.0 - eps, 1.0 + 2 * eps]
    xs = [1.0, 0.5, 0.0, -0.5, -1.0, -1.0, 1.0]
    ys = [*top, -1.0, -1.0]
    buf = 16
    x = np.zeros((buf, 1))
    y = np.zeros((buf, 1))
    x[: len(xs), 0], y[: len(ys), 0] = xs, ys
    count = np.array([len(xs)])
    # Keep y <= 1.
    width = _box_clip._clip(x, y, count, np.zeros(1), np.ones(1), np.ones(1), len(xs))
    area = _box_clip._polygon_area(x[:width], y[:width], count)
    assert area[0] == pytest.approx(4.0, abs=1e-12)
    # The same polygon clipped away from the noisy edge goes through the convex step.
    x2 = np.zeros((buf, 1))
    y2 = np.zeros((buf, 1))
    x2[: len(xs), 0], y2[: len(ys), 0] = xs, ys
    count2 = np.array([len(xs)])
    width2 = _box_clip._clip(x2, y2, count2, np.ones(1), np.zeros(1), np.zeros(1), len(xs))
    area2 = _box_clip._polygon_area(x2[:width2], y2[:width2], count2)
    assert area2[0] == pytest.approx(2.0, abs=1e-12)


def test_overflowing_polygons_are_flagged_not_dropped():
    """A polygon that outgrows its buffer (possible only through rounding) is marked -1, stays
    marked through later clips, and makes its pair fall back."""
    buf = 6
    # A non-convex zigzag of 6 vertices alternately either side of y = 0: the general step
    # emits 3 inside vertices and 6 crossings, more than the buffer holds.
    xs = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    ys = [-1.0, 1.0, -1.0, 1.0, -1.0, 1.0]
    x, y = np.zeros((buf, 1)), np.zeros((buf, 1))
    x[:, 0], y[:, 0] = xs, ys
    count = np.array([buf])
    _box_clip._clip(x, y, count, np.zeros(1), np.ones(1), np.zeros(1), buf)
    assert count[0] == -1
    _box_clip._clip(x, y, count, np.ones(1), np.zeros(1), np.full(1, 2.5), buf)
    assert count[0] == -1


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError):
        obb_iou(np.eye(4), [0.1, 0.0, 0.1], np.eye(4), [0.1, 0.1, 0.1])
    with pytest.raises(ValueError):
        obb_iou_batch(np.eye(4), [0.1, 0.1, 0.1], np.eye(4), [0.1, 0.1, 0.1])
    with pytest.raises(ValueError):
        obb_iou_batch(np.eye(4)[None], [[0.1, 0.1, 0.1]], np.eye(4)[None], [[0.1, np.nan, 0.1]])
    with pytest.raises(ValueError):
        obb_iou(np.tile(np.eye(4), (2, 1, 1)), [0.1] * 3, np.tile(np.eye(4), (2, 1, 1)), [0.1] * 3)


def test_empty_batch():
    out = obb_iou_batch(
        np.zeros((0, 4, 4)), np.zeros((0, 3)), np.zeros((0, 4, 4)), np.zeros((0, 3))
    )
    assert out.shape == (0,)


# ---------------------------------------------------------------- legacy variant


def test_legacy_aabb_iou_equals_obb_for_axis_aligned_boxes():
    a, b = _pose(t=[0.0, 0.0, 1.0]), _pose(t=[0.05, 0.02, 1.0])
    ea, eb = [0.2, 0.3, 0.1], [0.25, 0.2, 0.1]
    assert aabb_iou_legacy(a, ea, b, eb) == pytest.approx(obb_iou(a, ea, b, eb), rel=1e-12)


def test_legacy_aabb_iou_overstates_rotated_boxes():
    # A unit cube's 45-degree turn about z has a sqrt2 x sqrt2 x 1 bounding box holding the
    # other cube: legacy IoU 1/2, exact IoU 1/sqrt2.
    a, b = _pose(), _pose(_axis_angle([0.0, 0.0, 1.0], np.pi / 4))
    ones = [1.0, 1.0, 1.0]
    assert aabb_iou_legacy(a, ones, b, ones) == pytest.approx(50.0, rel=1e-12)
    poses = np.stack([a, b, a])
    out = aabb_iou_legacy(poses, np.ones((3, 3)), b, ones)  # broadcast against one box
    np.testing.assert_allclose(out, [50.0, 100.0, 50.0], rtol=1e-12)


# ---------------------------------------------------------------- properties


unit = st.floats(-1.0, 1.0, allow_nan=False)
length = st.floats(0.05, 0.5, allow_nan=False)


@st.composite
def rotations(draw) -> np.ndarray:
    q = np.array(draw(st.tuples(unit, unit, unit, unit)))
    assume(np.linalg.norm(q) > 0.1)
    x, y, z, w = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@st.composite
def box_pairs(draw):
    """Pairs of posed boxes that exercise every path: general, small errors, a shared axis
    (coplanar faces), signed permutations (aligned), identical, touching."""
    kind = draw(st.sampled_from(["general", "small", "shared_axis", "aligned", "identical"]))
    rot_a = draw(rotations())
    t_a = np.array(draw(st.tuples(unit, unit, unit)))
    ea = np.array(draw(st.tuples(length, length, length)))
    eb = np.array(draw(st.tuples(length, length, length)))
    # B's centre within about a box size of A's, so that most pairs overlap.
    offset = np.array(draw(st.tuples(unit, unit, unit))) * (ea + eb) / 2
    if kind == "general":
        rel = draw(rotations())
    elif kind == "small":
        axis = np.array(draw(st.tuples(unit, unit, unit)))
        assume(np.linalg.norm(axis) > 0.1)
        rel = _axis_angle(axis, np.radians(draw(st.floats(0.0, 10.0))))
        offset *= 0.2
    elif kind == "shared_axis":
        i = draw(st.integers(0, 2))
        rel = _axis_angle(np.eye(3)[i], draw(st.floats(-np.pi, np.pi)))
        if draw(st.booleans()):  # the same extent and height: coplanar faces
            eb[i] = ea[i]
            offset[i] = 0.0
        elif draw(st.booleans()):  # stacked: touching faces
            offset[i] = (ea[i] + eb[i]) / 2
    elif kind == "aligned":
        rel = SIGNED_PERMUTATIONS[draw(st.integers(0, len(SIGNED_PERMUTATIONS) - 1))]
        if draw(st.booleans()):
            offset[draw(st.integers(0, 2))] = 0.0
    else:
        rel, eb, offset = np.eye(3), ea.copy(), np.zeros(3)
    a = _pose(rot_a, t_a)
    b = a @ _pose(rel, offset)
    return a, ea, b, eb


@PROPERTY
@given(box_pairs())
def test_property_symmetric_and_bounded(pair):
    a, ea, b, eb = pair
    ab, ba = _batch1(a, ea, b, eb), _batch1(b, eb, a, ea)
    assert 0.0 <= ab <= 100.0
    assert ab == pytest.approx(ba, abs=1e-9)
    ref_ab, ref_ba = obb_iou(a, ea, b, eb), obb_iou(b, eb, a, ea)
    assert 0.0 <= ref_ab <= 100.0
    assert ref_ab == pytest.approx(ref_ba, abs=1e-9)


@PROPERTY
@given(box_pairs(), rotations(), st.tuples(unit, unit, unit))
def test_property_invariant_under_a_common_rigid_motion(pair, rot, t):
    a, ea, b, eb = pair
    motion = _pose(rot, np.array(t) * 2.0)
    before = _batch1(a, ea, b, eb)
    after = _batch1(motion @ a, ea, motion @ b, eb)
    assert after == pytest.approx(before, abs=1e-9)


@PROPERTY
@given(rotations(), st.tuples(unit, unit, unit), st.tuples(length, length, length))
def test_property_identical_boxes_are_100(rot, t, ext):
    pose = _pose(rot, t)
    assert _batch1(pose, ext, pose, ext) == 100.0
    assert obb_iou(pose, ext, pose, ext) == pytest.approx(100.0, abs=1e-9)
    assert _clip_iou(pose, ext, pose, ext)[0] == pytest.approx(100.0, abs=1e-9)


@PROPERTY
@given(box_pairs())
def test_property_batched_paths_equal_the_halfspace_path(pair):
    a, ea, b, eb = pair
    reference = obb_iou(a, ea, b, eb)
    assert _batch1(a, ea, b, eb) == pytest.approx(reference, abs=1e-9)
    # The clipping path on its own, also where a fast path would have answered (unless it
    # declines a nearly parallel pair, which the batch sends to the half-space path).
    clipped = _clip_iou(a, ea, b, eb)[0]
    assert np.isnan(clipped) or clipped == pytest.approx(reference, abs=1e-9)
