"""Small mesh builders for the procedural object families.

Every builder is a pure function that returns a new :class:`trimesh.Trimesh` with consistently
wound, outward-facing triangles. All lengths are metres. Flat shapes (plates, rims, prisms) are
drawn in the xy plane and extruded along +z; the category modules rotate and translate them into
place with :func:`transformed`, :func:`translated` and :func:`rotated`.

Outlines are ``(N, 2)`` float arrays of xy points in counter-clockwise order, without repeating
the first point at the end.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation
from trimesh.creation import extrude_triangulation

_AXES = {"x": 0, "y": 1, "z": 2}
_FACES = ("+x", "-x", "+y", "-y", "+z", "-z")
# The unit cube centred at the origin (8 vertices, 12 outward triangles), the template of boxes.
_UNIT_BOX = trimesh.creation.box()
_UNIT_BOX_VERTICES = np.array(_UNIT_BOX.vertices)  # (8, 3)
_UNIT_BOX_FACES = np.array(_UNIT_BOX.faces)  # (12, 3)


# --------------------------------------------------------------------------- placement helpers


def transformed(mesh: trimesh.Trimesh, matrix: np.ndarray) -> trimesh.Trimesh:
    """A copy of ``mesh`` moved by a rigid transform.

    Args:
        mesh: the mesh, metres.
        matrix: (4, 4) homogeneous rigid transform, translation in metres.

    Returns:
        The transformed copy; ``mesh`` itself is not changed.
    """
    matrix = np.asarray(matrix, dtype=float)
    vertices = np.asarray(mesh.vertices) @ matrix[:3, :3].T + matrix[:3, 3]
    return trimesh.Trimesh(vertices, np.array(mesh.faces), process=False)


def translated(mesh: trimesh.Trimesh, offset: Sequence[float]) -> trimesh.Trimesh:
    """A copy of ``mesh`` translated by ``offset`` ((3,) metres)."""
    matrix = np.eye(4)
    matrix[:3, 3] = offset
    return transformed(mesh, matrix)


def rotated(
    mesh: trimesh.Trimesh,
    angle: float,
    axis: Sequence[float],
    point: Sequence[float] = (0.0, 0.0, 0.0),
) -> trimesh.Trimesh:
    """A copy of ``mesh`` rotated by ``angle`` radians about an axis line.

    Args:
        mesh: the mesh, metres.
        angle: rotation angle, radians (right-handed about ``axis``).
        axis: (3,) direction of the rotation axis (need not be unit length).
        point: (3,) a point on the axis, metres.
    """
    axis = np.asarray(axis, dtype=float)
    rotation = Rotation.from_rotvec(angle * axis / np.linalg.norm(axis)).as_matrix()
    point = np.asarray(point, dtype=float)
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    matrix[:3, 3] = point - rotation @ point
    return transformed(mesh, matrix)


def mirrored_x(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """A copy of ``mesh`` mirrored in the plane x = 0, with its faces re-wound to stay outward."""
    return _mirrored(mesh, 0)


def mirrored_y(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """A copy of ``mesh`` mirrored in the plane y = 0, with its faces re-wound to stay outward."""
    return _mirrored(mesh, 1)


def _mirrored(mesh: trimesh.Trimesh, axis: int) -> trimesh.Trimesh:
    vertices = np.array(mesh.vertices, dtype=float)
    vertices[:, axis] *= -1.0
    faces = np.array(mesh.faces)[:, ::-1]
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)


def merge(meshes: Iterable[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Concatenate meshes into one (no boolean union; overlapping pieces stay overlapping)."""
    return trimesh.util.concatenate(list(meshes))


def bounds(meshes: Iterable[trimesh.Trimesh]) -> np.ndarray:
    """The axis-aligned bounding box of several meshes.

    Returns:
        (2, 3) array: the minimum and maximum corners, metres.
    """
    vertices = np.concatenate([np.asarray(m.vertices) for m in meshes])
    return np.stack([vertices.min(axis=0), vertices.max(axis=0)])


# --------------------------------------------------------------------------- outlines


def rounded_rect_outline(
    width: float, depth: float, radius: float, corner_segments: int = 4
) -> np.ndarray:
    """Outline of a rectangle with rounded corners, centred at the origin.

    Args:
        width: extent along x, metres.
        depth: extent along y, metres.
        radius: corner radius, metres; clipped to [0.1 mm, just under half the smaller side]
            so that the point count never changes.
        corner_segments: straight segments per rounded corner.

    Returns:
        (4 * (corner_segments + 1), 2) counter-clockwise points, metres (the same count for any
        size, so two outlines with the same ``corner_segments`` correspond point by point).
    """
    radius = float(np.clip(radius, 1e-4, 0.499 * min(width, depth)))
    hx, hy = width / 2 - radius, depth / 2 - radius
    centres = ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))
    points = []
    for k, (cx, cy) in enumerate(centres):
        angles = np.linspace(0.0, np.pi / 2, corner_segments + 1) + k * np.pi / 2
        points.append(np.c_[cx + radius * np.cos(angles), cy + radius * np.sin(angles)])
    return np.concatenate(points)


def ellipse_outline(a: float, b: float, segments: int = 24) -> np.ndarray:
    """Outline of an ellipse centred at the origin.

    Args:
        a: semi-axis along x, metres.
        b: semi-axis along y, metres.
        segments: number of points.

    Returns:
        (segments, 2) counter-clockwise points, metres.
    """
    angles = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    return np.c_[a * np.cos(angles), b * np.sin(angles)]


def _ccw(outline: np.ndarray) -> np.ndarray:
    outline = np.asarray(outline, dtype=float)
    x, y = outline[:, 0], outline[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return outline if area > 0 else outline[::-1]


# --------------------------------------------------------------------------- solids


def box(extents: Sequence[float], center: Sequence[float] = (0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    """An axis-aligned box.

    Args:
        extents: (3,) side lengths along x, y, z, metres (all > 0).
        center: (3,) the box centre, metres.

    Returns:
        12 triangles.
    """
    half = np.asarray(extents, dtype=float) / 2
    center = np.asarray(center, dtype=float)
    return boxes_between((center - half)[None], (center + half)[None])


def box_between(lo: Sequence[float], hi: Sequence[float]) -> trimesh.Trimesh:
    """An axis-aligned box given by its two corners ((3,) metres each, ``lo < hi``)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return box(hi - lo, (lo + hi) / 2)


def boxes_between(lo: np.ndarray, hi: np.ndarray) -> trimesh.Trimesh:
    """Many axis-aligned boxes in one mesh (faster than merging :func:`box_between` results).

    Args:
        lo: (N, 3) minimum corners, metres.
        hi: (N, 3) maximum corners, metres (``lo < hi`` everywhere).

    Returns:
        ``12 N`` triangles.
    """
    lo, hi = np.atleast_2d(lo).astype(float), np.atleast_2d(hi).astype(float)
    centres, extents = (lo + hi) / 2, hi - lo
    vertices = centres[:, None, :] + _UNIT_BOX_VERTICES[None] * extents[:, None, :]
    faces = _UNIT_BOX_FACES[None] + 8 * np.arange(len(lo))[:, None, None]
    return trimesh.Trimesh(vertices.reshape(-1, 3), faces.reshape(-1, 3), process=False)


def cylinder(
    radius: float,
    height: float,
    center: Sequence[float] = (0.0, 0.0, 0.0),
    axis: str = "z",
    sections: int = 16,
) -> trimesh.Trimesh:
    """A closed cylinder along a coordinate axis.

    Args:
        radius: metres.
        height: length along ``axis``, metres.
        center: (3,) centre of the cylinder, metres.
        axis: ``"x"``, ``"y"`` or ``"z"``.
        sections: facets around the axis.

    Returns:
        ``4 * sections`` triangles.
    """
    mesh = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
    return _placed_along(mesh, axis, center)


def bar(
    start: Sequence[float], end: Sequence[float], radius: float, sections: int = 8
) -> trimesh.Trimesh:
    """A round bar (closed cylinder) from ``start`` to ``end`` ((3,) metres each).

    Args:
        start: (3,) one end-cap centre, metres.
        end: (3,) the other end-cap centre, metres.
        radius: metres.
        sections: facets around the bar.
    """
    segment = np.array([start, end], dtype=float)
    return trimesh.creation.cylinder(radius=radius, segment=segment, sections=sections)


def flat_bar(
    start: Sequence[float], end: Sequence[float], width: float, z0: float, z1: float
) -> trimesh.Trimesh:
    """A straight bar of rectangular section lying in the xy plane.

    Args:
        start: (2,) xy of one end, metres.
        end: (2,) xy of the other end, metres.
        width: width across the bar in the xy plane, metres.
        z0: bottom height, metres.
        z1: top height, metres (> ``z0``).

    Returns:
        12 triangles.
    """
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    direction = (end - start) / np.linalg.norm(end - start)
    normal = np.array([-direction[1], direction[0]]) * width / 2
    outline = np.array([start - normal, end - normal, end + normal, start + normal])
    return prism(outline, z0, z1)


def prism(outline: np.ndarray, z0: float, z1: float) -> trimesh.Trimesh:
    """A convex polygon extruded along z.

    Args:
        outline: (N, 2) xy points of a convex polygon (either orientation), metres.
        z0: bottom height, metres.
        z1: top height, metres (> ``z0``).

    Returns:
        ``4 N`` triangles.
    """
    outline = _ccw(outline)
    n = len(outline)
    # Fan from the centroid (not from a corner), so rounded corners give no sliver triangles.
    vertices = np.concatenate([outline, outline.mean(axis=0, keepdims=True)])
    faces = np.array([[n, k, (k + 1) % n] for k in range(n)])
    mesh = extrude_triangulation(vertices, faces, height=z1 - z0)
    return translated(mesh, (0.0, 0.0, z0))


def ring(outer: np.ndarray, inner: np.ndarray, z0: float, z1: float) -> trimesh.Trimesh:
    """The band between two closed outlines, extruded along z (a rim, a frame, a finger ring).

    Args:
        outer: (N, 2) outer outline, counter-clockwise, metres.
        inner: (N, 2) inner outline, counter-clockwise, point ``i`` corresponding to
            ``outer[i]`` and lying strictly inside ``outer``, metres.
        z0: bottom height, metres.
        z1: top height, metres (> ``z0``).

    Returns:
        ``8 N`` triangles.
    """
    outer, inner = np.asarray(outer, dtype=float), np.asarray(inner, dtype=float)
    n = len(outer)
    if inner.shape != outer.shape:
        raise ValueError("ring: outer and inner outlines need the same number of points")
    faces = []
    for k in range(n):
        a, b = k, (k + 1) % n
        faces += [[a, b, n + b], [a, n + b, n + a]]
    mesh = extrude_triangulation(np.concatenate([outer, inner]), np.array(faces), height=z1 - z0)
    return translated(mesh, (0.0, 0.0, z0))


def annulus(
    r_in: float,
    r_out: float,
    height: float,
    center: Sequence[float] = (0.0, 0.0, 0.0),
    axis: str = "z",
    sections: int = 24,
) -> trimesh.Trimesh:
    """A flat round ring (washer), extruded along a coordinate axis.

    Args:
        r_in: inner radius, metres.
        r_out: outer radius, metres (> ``r_in``).
        height: thickness along ``axis``, metres.
        center: (3,) ring centre, metres.
        axis: ``"x"``, ``"y"`` or ``"z"``.
        sections: facets around the ring.

    Returns:
        ``8 * sections`` triangles.
    """
    mesh = trimesh.creation.annulus(r_min=r_in, r_max=r_out, height=height, sections=sections)
    return _placed_along(mesh, axis, center)


def rounded_plate(
    width: float,
    depth: float,
    thickness: float,
    radius: float,
    center: Sequence[float] = (0.0, 0.0, 0.0),
    corner_segments: int = 4,
) -> trimesh.Trimesh:
    """A flat plate with rounded corners in the xy plane.

    Args:
        width: extent along x, metres.
        depth: extent along y, metres.
        thickness: extent along z, metres.
        radius: corner radius, metres.
        center: (3,) centre of the plate, metres.
        corner_segments: straight segments per rounded corner.
    """
    outline = rounded_rect_outline(width, depth, radius, corner_segments)
    mesh = prism(outline, -thickness / 2, thickness / 2)
    return translated(mesh, center)


def rounded_rim(
    width: float,
    depth: float,
    radius: float,
    wall: float,
    thickness: float,
    center: Sequence[float] = (0.0, 0.0, 0.0),
    corner_segments: int = 4,
) -> trimesh.Trimesh:
    """A rounded-rectangle frame of constant wall width in the xy plane (a bezel, a lens rim).

    Args:
        width: outer extent along x, metres.
        depth: outer extent along y, metres.
        radius: outer corner radius, metres.
        wall: width of the frame, metres (< half the smaller side).
        thickness: extent along z, metres.
        center: (3,) centre of the frame, metres.
        corner_segments: straight segments per rounded corner.
    """
    outer = rounded_rect_outline(width, depth, radius, corner_segments)
    inner_radius = max(radius - wall, 0.25 * radius)
    inner = rounded_rect_outline(width - 2 * wall, depth - 2 * wall, inner_radius, corner_segments)
    mesh = ring(outer, inner, -thickness / 2, thickness / 2)
    return translated(mesh, center)


def open_box(
    extents: Sequence[float],
    wall: float,
    open_face: str = "+z",
    center: Sequence[float] = (0.0, 0.0, 0.0),
) -> trimesh.Trimesh:
    """A hollow box with one face left open (a tray, a cabinet carcass, a tub).

    The five walls are slabs of thickness ``wall`` inside the outer box; the open face has no
    slab, so the inside is visible from that side.

    Args:
        extents: (3,) outer side lengths along x, y, z, metres.
        wall: wall thickness, metres (< half of every side).
        open_face: which face is open: ``"+x"``, ``"-x"``, ``"+y"``, ``"-y"``, ``"+z"`` or ``"-z"``.
        center: (3,) centre of the outer box, metres.

    Returns:
        60 triangles.
    """
    if open_face not in _FACES:
        raise ValueError(f"open_face must be one of {_FACES}, got {open_face!r}")
    extents = np.asarray(extents, dtype=float)
    center = np.asarray(center, dtype=float)
    open_axis = _AXES[open_face[1]]
    open_sign = 1.0 if open_face[0] == "+" else -1.0
    lo, hi = center - extents / 2, center + extents / 2
    slabs = []
    # The closed end, opposite the open face: full extent across.
    end_lo, end_hi = lo.copy(), hi.copy()
    if open_sign > 0:
        end_hi[open_axis] = lo[open_axis] + wall
    else:
        end_lo[open_axis] = hi[open_axis] - wall
    slabs.append(box_between(end_lo, end_hi))
    # Four side walls, the rest of the length along the open axis; the walls normal to the first
    # other axis span that axis' full width, those normal to the second fit between them.
    along_lo, along_hi = lo[open_axis], hi[open_axis]
    if open_sign > 0:
        along_lo += wall
    else:
        along_hi -= wall
    first, second = (a for a in range(3) if a != open_axis)
    for axis, inset in ((first, False), (second, True)):
        other = second if axis == first else first
        for side in (0, 1):
            w_lo, w_hi = lo.copy(), hi.copy()
            w_lo[open_axis], w_hi[open_axis] = along_lo, along_hi
            if side == 0:
                w_hi[axis] = lo[axis] + wall
            else:
                w_lo[axis] = hi[axis] - wall
            if inset:
                w_lo[other], w_hi[other] = lo[other] + wall, hi[other] - wall
            slabs.append(box_between(w_lo, w_hi))
    return merge(slabs)


def _placed_along(mesh: trimesh.Trimesh, axis: str, center: Sequence[float]) -> trimesh.Trimesh:
    """Turn a mesh built along z so that it runs along ``axis``, then move it to ``center``."""
    if axis not in _AXES:
        raise ValueError(f"axis must be 'x', 'y' or 'z', got {axis!r}")
    matrix = np.eye(4)
    if axis == "x":
        matrix[:3, :3] = Rotation.from_rotvec([0.0, np.pi / 2, 0.0]).as_matrix()
    elif axis == "y":
        matrix[:3, :3] = Rotation.from_rotvec([-np.pi / 2, 0.0, 0.0]).as_matrix()
    matrix[:3, 3] = center
    return transformed(mesh, matrix)


def floor_centre_offset(meshes: Iterable[trimesh.Trimesh]) -> np.ndarray:
    """The translation that centres meshes in x and y and stands them on the plane z = 0.

    Args:
        meshes: the meshes of a whole object at its rest state, in one frame, metres.

    Returns:
        (3,) offset, metres: add it to every vertex (and to every joint origin expressed in that
        frame) to centre the bounding box in x and y and bring the lowest vertex to z = 0.
    """
    lo, hi = bounds(meshes)
    return np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])
