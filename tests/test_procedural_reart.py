"""Tests of the procedural ReArt-Videos object families (datasets.procedural.reart)."""

from __future__ import annotations

import functools
import itertools
import json
import xml.etree.ElementTree as ET

import numpy as np
import open3d as o3d
import pytest
import trimesh

from datasets.partnet_loader import load_partnet
from datasets.partnet_writer import write_partnet_dir
from datasets.procedural import make_object as make_pm_object
from datasets.procedural.reart import CATEGORIES, N_INSTANCES, make_object
from datasets.spec import ObjectSpec
from tests.geometry import axis_angle

FIXED_LINKS = {
    "box": ["base", "lid"],
    "stapler": ["base", "arm"],
    "cutter": ["handle", "blade"],
    "scissors": ["blade_a", "blade_b"],
}
JOINT_TYPE = {
    "box": "revolute",
    "stapler": "revolute",
    "cutter": "prismatic",
    "scissors": "revolute",
    "drawer": "prismatic",
}
MAX_TRIANGLES = 4000


@functools.cache
def objects(category: str) -> tuple[ObjectSpec, ...]:
    return tuple(make_object(category, i) for i in range(N_INSTANCES))


def expected_links(spec: ObjectSpec) -> list[str]:
    if spec.category == "drawer":
        return ["body"] + [f"drawer_{i}" for i in range(spec.params["n_drawers"])]
    return FIXED_LINKS[spec.category]


def link_poses(spec: ObjectSpec, qpos) -> dict[str, np.ndarray]:
    """Every link's (4, 4) pose in the root frame (hand-written forward kinematics)."""
    pose = {spec.links[0].name: np.eye(4)}
    for joint, q in zip(spec.joints, qpos, strict=True):
        origin, motion = np.eye(4), np.eye(4)
        origin[:3, 3] = joint.origin_xyz
        if joint.type == "revolute":
            motion[:3, :3] = axis_angle(joint.axis, q)
        else:
            motion[:3, 3] = q * np.asarray(joint.axis)
        pose[joint.child] = pose[joint.parent] @ origin @ motion
    return pose


def posed_vertices(spec: ObjectSpec, qpos=None) -> dict[str, np.ndarray]:
    """Every link's vertices in the root frame (at the rest state unless qpos is given)."""
    qpos = np.zeros(len(spec.joints)) if qpos is None else qpos
    pose = link_poses(spec, qpos)
    out = {}
    for link in spec.links:
        v = np.concatenate([np.asarray(m.vertices) for m in link.meshes])
        out[link.name] = v @ pose[link.name][:3, :3].T + pose[link.name][:3, 3]
    return out


def extents(vertices: np.ndarray) -> np.ndarray:
    return vertices.max(axis=0) - vertices.min(axis=0)


def whole(spec: ObjectSpec) -> np.ndarray:
    return np.concatenate(list(posed_vertices(spec).values()))


# --------------------------------------------------------------------------- registry


def test_registry_names_and_count():
    assert list(CATEGORIES) == ["box", "stapler", "cutter", "scissors", "drawer"]
    assert N_INSTANCES == 30


def test_unknown_category_raises_with_known_names():
    with pytest.raises(ValueError, match="unknown category 'laptop'; known: box") as info:
        make_object("laptop", 0)
    for name in CATEGORIES:
        assert name in str(info.value)


def test_negative_instance_id_raises():
    with pytest.raises(ValueError, match="non-negative"):
        make_object("box", -1)


@pytest.mark.parametrize("category", ["scissors", "drawer"])
def test_differs_from_the_pm_family_of_the_same_name(category):
    for i in (0, 1):
        ours, pm = make_object(category, i), make_pm_object(category, i)
        assert ours.category == pm.category == category
        assert ours.params != pm.params


# --------------------------------------------------------------------------- every category


@pytest.mark.parametrize("category", list(CATEGORIES))
def test_names_order_and_joint_types(category):
    for spec in objects(category):
        names = expected_links(spec)
        assert spec.category == category
        assert [link.name for link in spec.links] == names
        assert [link.semantic for link in spec.links] == names
        assert [j.child for j in spec.joints] == names[1:]
        assert all(j.parent == names[0] for j in spec.joints)
        assert all(j.type == JOINT_TYPE[category] for j in spec.joints)
        assert all(j.origin_rpy == (0.0, 0.0, 0.0) for j in spec.joints)


@pytest.mark.parametrize("category", list(CATEGORIES))
def test_instances_are_distinct(category):
    specs = objects(category)
    assert [s.instance_id for s in specs] == list(range(N_INSTANCES))
    params = {json.dumps(s.params, sort_keys=True) for s in specs}
    assert len(params) == N_INSTANCES
    shapes = {whole(s).round(9).tobytes() for s in specs}
    assert len(shapes) == N_INSTANCES


@pytest.mark.parametrize("category", list(CATEGORIES))
def test_deterministic(category):
    for i in (0, 7, N_INSTANCES - 1):
        a, b = make_object(category, i), objects(category)[i]
        assert a.params == b.params
        for la, lb in zip(a.links, b.links, strict=True):
            for ma, mb in zip(la.meshes, lb.meshes, strict=True):
                np.testing.assert_array_equal(ma.vertices, mb.vertices)
                np.testing.assert_array_equal(ma.faces, mb.faces)
        assert a.joints == b.joints


@pytest.mark.parametrize("category", list(CATEGORIES))
def test_params_are_json_plain(category):
    for spec in objects(category):
        text = json.dumps(spec.params)
        assert json.loads(text) == spec.params


@pytest.mark.parametrize("category", list(CATEGORIES))
def test_rest_state_stands_on_floor_centred(category):
    for spec in objects(category):
        v = whole(spec)
        assert abs(v[:, 2].min()) < 1e-9
        centre = (v.min(axis=0) + v.max(axis=0)) / 2
        assert np.all(np.abs(centre[:2]) < 1e-9)


@pytest.mark.parametrize("category", list(CATEGORIES))
def test_limits_contain_rest_state(category):
    for spec in objects(category):
        for j in spec.joints:
            assert j.lower == 0.0 < j.upper


@pytest.mark.parametrize("category", list(CATEGORIES))
def test_mesh_quality(category):
    counts = []
    for spec in objects(category):
        total = 0
        for link in spec.links:
            assert link.meshes, f"{link.name} has no mesh"
            for mesh in link.meshes:
                total += len(mesh.faces)
                assert mesh.area_faces.min() > 1e-10
                assert np.isfinite(mesh.vertices).all()
                assert mesh.is_winding_consistent
                assert mesh.volume > 0  # closed pieces wound outward
        counts.append(total)
    assert max(counts) <= MAX_TRIANGLES


@pytest.mark.parametrize("category", list(CATEGORIES))
def test_every_part_has_several_pieces(category):
    for spec in objects(category)[:5]:
        for link in spec.links:
            assert sum(len(m.faces) for m in link.meshes) > 12, link.name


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


@pytest.mark.parametrize("category", list(CATEGORIES))
def test_write_partnet_dir(category, tmp_path):
    spec = objects(category)[3]
    names = expected_links(spec)
    out = write_partnet_dir(spec, tmp_path / f"{category}_3")
    for name in ("mobility.urdf", "semantics.txt", "meta.json"):
        assert (out / name).is_file()
    robot = ET.parse(out / "mobility.urdf").getroot()
    filenames = [m.get("filename") for m in robot.iter("mesh")]
    assert filenames
    assert all((out / f).is_file() for f in filenames)
    assert [el.get("name") for el in robot.findall("link")] == names
    meta = json.loads((out / "meta.json").read_text())
    assert meta["model_cat"] == category
    assert meta["ppfbench_params"] == spec.params
    loaded = load_partnet(out)
    assert loaded.part_names == names
    np.testing.assert_allclose(loaded.limits[:, 1], [j.upper for j in spec.joints])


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
        heights = [j.origin_xyz[2] for j in spec.joints]
        assert heights == sorted(heights, reverse=True)  # top to bottom
        v = posed_vertices(spec)
        tray_depth = spec.params["tray_depth"]
        for joint in spec.joints:
            assert joint.axis == (0.0, 1.0, 0.0)
            assert tray_depth < extents(v[joint.child])[1]
            assert 0.6 * tray_depth <= joint.upper <= 0.85 * tray_depth
    assert counts == {1, 2, 3}


def test_drawers_stack_without_overlap():
    for spec in objects("drawer"):
        v = posed_vertices(spec)
        boxes = [(v[j.child][:, 2].min(), v[j.child][:, 2].max()) for j in spec.joints]
        for (lo_a, _), (_, hi_b) in itertools.pairwise(boxes):
            assert hi_b < lo_a
