"""Tests of the procedural ReArt-Videos object families (datasets.procedural.reart).

The checks every family of both object sets must pass are in ``tests/test_procedural.py``; here
are the ReArt-Videos sizes, limits and motion (parts never interpenetrate over their travel).
"""

from __future__ import annotations

import itertools

import numpy as np
import open3d as o3d
import pytest
import trimesh

from datasets.procedural import make_object as make_pm_object
from datasets.procedural.reart import CATEGORIES, make_object
from datasets.spec import ObjectSpec
from tests.test_procedural import extents, link_poses, posed_vertices, whole
from tests.test_procedural import objects as _objects


def objects(category: str) -> tuple[ObjectSpec, ...]:
    """Every benchmark instance of a ReArt-Videos category (cached)."""
    return _objects("reart", category)


@pytest.mark.parametrize("category", ["scissors", "drawer"])
def test_differs_from_the_pm_family_of_the_same_name(category):
    for i in (0, 1):
        ours, pm = make_object(category, i), make_pm_object(category, i)
        assert ours.category == pm.category == category
        assert ours.params != pm.params


# --------------------------------------------------------------------------- motion


def _inside_any(pieces: list, points: np.ndarray) -> np.ndarray:
    """Which points lie inside any of the closed pieces (open3d ray-parity occupancy)."""
    inside = np.zeros(len(points), dtype=bool)
    query = o3d.core.Tensor(points.astype(np.float32))
    for piece in pieces:
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(
            o3d.core.Tensor(np.asarray(piece.vertices, np.float32)),
            o3d.core.Tensor(np.asarray(piece.faces, np.uint32)),
        )
        inside |= scene.compute_occupancy(query, nsamples=3).numpy() > 0
    return inside


def _states(spec: ObjectSpec) -> list[np.ndarray]:
    """The rest state, each joint at half and full travel alone, and all joints at full."""
    n = len(spec.joints)
    states = [np.zeros(n)]
    for k, joint in enumerate(spec.joints):
        for frac in (0.5, 1.0):
            q = np.zeros(n)
            q[k] = frac * joint.upper
            states.append(q)
    states.append(np.array([j.upper for j in spec.joints]))
    return states


@pytest.mark.parametrize("category", list(CATEGORIES))
def test_parts_do_not_interpenetrate_over_the_limits(category):
    """Surface points of every part stay outside every other part over the joints' travel."""
    for spec in objects(category)[:3]:
        pieces, points = {}, {}
        for link in spec.links:
            mesh = trimesh.util.concatenate(list(link.meshes))
            pieces[link.name] = mesh.split(only_watertight=False)
            surface = trimesh.sample.sample_surface(mesh, 3000, seed=0)[0]
            points[link.name] = np.concatenate([surface, mesh.vertices])
        for qpos in _states(spec):
            pose = link_poses(spec, qpos)
            for a, b in itertools.permutations(pieces, 2):
                b_in_a = np.linalg.inv(pose[a]) @ pose[b]
                p = points[b] @ b_in_a[:3, :3].T + b_in_a[:3, 3]
                assert not _inside_any(pieces[a], p).any(), (spec.instance_id, a, b, qpos)


# --------------------------------------------------------------------------- per category sizes


def test_box_sizes_and_limits():
    for spec in objects("box"):
        p = spec.params
        assert 0.06 <= p["width"] <= 0.20 and 0.06 <= p["depth"] <= 0.20
        v = posed_vertices(spec)
        size = extents(whole(spec))
        assert 0.06 <= size[0] <= 0.21 and 0.06 <= size[1] <= 0.215
        assert 0.03 <= size[2] <= 0.12
        assert size[2] == pytest.approx(p["height"])
        (joint,) = spec.joints
        assert joint.axis == (1.0, 0.0, 0.0)
        assert 1.6 <= joint.upper <= 2.2
        # The hinge on the back (-y) top edge of the walls; the lid in front of it.
        assert joint.origin_xyz[2] == pytest.approx(
            p["foot_height"] + p["wall_height"] + p["lid_gap"] / 2
        )
        assert joint.origin_xyz[1] < v["base"][:, 1].min() + 0.0075
        assert v["lid"][:, 1].mean() > joint.origin_xyz[1] + 0.02
        # Opening lifts the lid.
        opened = posed_vertices(spec, [joint.upper])["lid"]
        assert opened[:, 2].mean() > v["lid"][:, 2].mean() + 0.02


def test_stapler_sizes_and_limits():
    for spec in objects("stapler"):
        p = spec.params
        v = posed_vertices(spec)
        size = extents(v["base"])
        assert 0.12 <= size[1] <= 0.20
        assert 0.025 <= size[0] <= 0.05
        assert extents(v["arm"])[1] < size[1]
        (joint,) = spec.joints
        assert joint.axis == (1.0, 0.0, 0.0)
        assert 0.5 <= joint.upper <= 1.2
        # The hinge at the back, the arm reaching forward over the anvil, a paper's gap above.
        assert joint.origin_xyz[1] < -0.3 * size[1]
        arm_centre = (v["arm"][:, 1].min() + v["arm"][:, 1].max()) / 2
        assert arm_centre > joint.origin_xyz[1] + 0.04
        assert v["arm"][:, 2].min() > p["foot_height"] + p["base_thickness"] + p["anvil_thickness"]
        opened = posed_vertices(spec, [joint.upper])["arm"]
        assert opened[:, 2].max() > v["arm"][:, 2].max() + 0.03


def test_cutter_sizes_and_limits():
    for spec in objects("cutter"):
        v = posed_vertices(spec)
        size = extents(v["handle"])
        assert 0.10 <= size[0] <= 0.18
        assert 0.010 <= size[2] <= 0.020
        assert 0.018 <= size[1] <= 0.028
        (joint,) = spec.joints
        assert joint.axis == (1.0, 0.0, 0.0)
        assert 0.02 <= joint.upper <= 0.06
        # Retracted at rest, out of the front at full travel (still held in the handle).
        front = v["handle"][:, 0].max()
        assert v["blade"][:, 0].max() < front
        extended = posed_vertices(spec, [joint.upper])["blade"]
        assert extended[:, 0].max() > front + 0.015
        blade_length = spec.params["blade_length"]
        assert extended[:, 0].max() - blade_length < front - 0.01


def test_scissors_sizes_and_limits():
    styles = set()
    for spec in objects("scissors"):
        p = spec.params
        styles.add(p["handle_style"])
        v = posed_vertices(spec)
        assert 0.10 <= extents(whole(spec))[0] <= 0.18
        if p["handle_material"] == "metal":
            # Stacked blades: b strictly above a.
            assert v["blade_b"][:, 2].min() > v["blade_a"][:, 2].max()
        for key in ("thickness_a", "thickness_b"):
            assert 0.0012 <= p[key] <= 0.0022
        thumb, finger = np.prod(p["thumb_axes"]), np.prod(p["finger_axes"])
        assert finger > thumb
        (joint,) = spec.joints
        assert joint.axis == (0.0, 0.0, 1.0)
        assert 0.7 <= joint.upper <= 1.05
        # Opening swings blade b's tip (its +x end) to +y.
        tip = v["blade_b"][:, 0].argmax()
        opened = posed_vertices(spec, [joint.upper])["blade_b"]
        assert opened[tip, 1] > v["blade_b"][tip, 1] + 0.02
    assert styles == {"sized", "loop", "double_loop"}


def test_drawer_sizes_and_limits():
    counts = set()
    for spec in objects("drawer"):
        counts.add(len(spec.joints))
        size = extents(whole(spec))
        assert 0.15 <= size[0] <= 0.30
        assert 0.119 <= size[1] <= 0.26  # a bar pull's facets fall a little short of its radius
    assert counts == {1, 2, 3}


def test_drawers_stack_without_overlap():
    for spec in objects("drawer"):
        v = posed_vertices(spec)
        boxes = [(v[j.child][:, 2].min(), v[j.child][:, 2].max()) for j in spec.joints]
        for (lo_a, _), (_, hi_b) in itertools.pairwise(boxes):
            assert hi_b < lo_a
