"""Tests of the procedural object families of both object sets (datasets.procedural, .reart).

The checks every family must pass run over both sets' categories; the PM-Videos sizes and the
primitives follow. ``tests/test_procedural_reart.py`` holds the ReArt-Videos sizes and motion
checks, on the helpers defined here.
"""

from __future__ import annotations

import functools
import json
import xml.etree.ElementTree as ET
from types import ModuleType

import numpy as np
import pytest

from datasets import procedural
from datasets.partnet_loader import load_partnet
from datasets.partnet_writer import write_partnet_dir
from datasets.procedural import primitives as P
from datasets.procedural import reart
from datasets.spec import ObjectSpec
from tests.geometry import axis_angle

SETS: dict[str, ModuleType] = {"pm": procedural, "reart": reart}
"""Object set name -> its registry module (CATEGORIES, N_INSTANCES, make_object)."""

CATEGORY_ORDER = {
    "pm": ["laptop", "eyeglasses", "dishwasher", "scissors", "drawer"],
    "reart": ["box", "stapler", "cutter", "scissors", "drawer"],
}
INSTANCES = {"pm": 50, "reart": 30}
MAX_TRIANGLES = {"pm": 6000, "reart": 4000}
LINKS = {
    "pm": {
        "laptop": ["base", "lid"],
        "eyeglasses": ["frame", "left_temple", "right_temple"],
        "dishwasher": ["body", "door"],
        "scissors": ["blade_a", "blade_b"],
        "drawer": ["body", "drawer_0", "drawer_1", "drawer_2"],
    },
    "reart": {
        "box": ["base", "lid"],
        "stapler": ["base", "arm"],
        "cutter": ["handle", "blade"],
        "scissors": ["blade_a", "blade_b"],
    },
}
"""Link names, root first; ReArt-Videos drawers have as many drawers as ``n_drawers``."""
JOINT_TYPE = {
    "laptop": "revolute",
    "eyeglasses": "revolute",
    "dishwasher": "revolute",
    "box": "revolute",
    "stapler": "revolute",
    "cutter": "prismatic",
    "scissors": "revolute",
    "drawer": "prismatic",
}
FAMILIES = [(name, category) for name, module in SETS.items() for category in module.CATEGORIES]
"""Every (object set, category) pair."""


def every_family(test):
    """Run ``test(name, category, ...)`` on every family of both object sets."""
    ids = [f"{name}-{category}" for name, category in FAMILIES]
    return pytest.mark.parametrize(("name", "category"), FAMILIES, ids=ids)(test)


@functools.cache
def objects(name: str, category: str) -> tuple[ObjectSpec, ...]:
    module = SETS[name]
    return tuple(module.make_object(category, i) for i in range(module.N_INSTANCES))


def expected_links(name: str, spec: ObjectSpec) -> list[str]:
    if spec.category in LINKS[name]:
        return LINKS[name][spec.category]
    return ["body"] + [f"drawer_{i}" for i in range(spec.params["n_drawers"])]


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


@pytest.mark.parametrize("name", list(SETS))
def test_registry_names_and_count(name):
    assert list(SETS[name].CATEGORIES) == CATEGORY_ORDER[name]
    assert SETS[name].N_INSTANCES == INSTANCES[name]


@pytest.mark.parametrize(("name", "unknown"), [("pm", "toaster"), ("reart", "laptop")])
def test_unknown_category_raises_with_known_names(name, unknown):
    module = SETS[name]
    first = CATEGORY_ORDER[name][0]
    with pytest.raises(ValueError, match=f"unknown category '{unknown}'; known: {first}") as info:
        module.make_object(unknown, 0)
    for category in module.CATEGORIES:
        assert category in str(info.value)


@pytest.mark.parametrize("name", list(SETS))
def test_negative_instance_id_raises(name):
    with pytest.raises(ValueError, match="non-negative"):
        SETS[name].make_object(CATEGORY_ORDER[name][0], -1)


# --------------------------------------------------------------------------- every family


@every_family
def test_names_order_and_joint_types(name, category):
    for spec in objects(name, category):
        names = expected_links(name, spec)
        assert spec.category == category
        assert [link.name for link in spec.links] == names
        assert [link.semantic for link in spec.links] == names
        assert [j.child for j in spec.joints] == names[1:]
        assert all(j.parent == names[0] for j in spec.joints)
        assert all(j.type == JOINT_TYPE[category] for j in spec.joints)
        assert all(j.origin_rpy == (0.0, 0.0, 0.0) for j in spec.joints)


@every_family
def test_instances_are_distinct(name, category):
    specs = objects(name, category)
    n = SETS[name].N_INSTANCES
    assert [s.instance_id for s in specs] == list(range(n))
    params = {json.dumps(s.params, sort_keys=True) for s in specs}
    assert len(params) == n
    shapes = {whole(s).round(9).tobytes() for s in specs}
    assert len(shapes) == n


@every_family
def test_deterministic(name, category):
    module = SETS[name]
    for i in (0, 7, module.N_INSTANCES - 1):
        a, b = module.make_object(category, i), objects(name, category)[i]
        assert a.params == b.params
        for la, lb in zip(a.links, b.links, strict=True):
            for ma, mb in zip(la.meshes, lb.meshes, strict=True):
                np.testing.assert_array_equal(ma.vertices, mb.vertices)
                np.testing.assert_array_equal(ma.faces, mb.faces)
        assert a.joints == b.joints


@every_family
def test_params_are_json_plain(name, category):
    for spec in objects(name, category):
        text = json.dumps(spec.params)
        assert json.loads(text) == spec.params


@every_family
def test_rest_state_stands_on_floor_centred(name, category):
    for spec in objects(name, category):
        v = whole(spec)
        assert abs(v[:, 2].min()) < 1e-9
        centre = (v.min(axis=0) + v.max(axis=0)) / 2
        assert np.all(np.abs(centre[:2]) < 1e-9)


@every_family
def test_limits_contain_rest_state(name, category):
    for spec in objects(name, category):
        for j in spec.joints:
            assert j.lower <= 0.0 < j.upper
            assert j.lower == 0.0


@every_family
def test_mesh_quality(name, category):
    counts = []
    for spec in objects(name, category):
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
    assert max(counts) <= MAX_TRIANGLES[name]


@every_family
def test_every_part_has_several_pieces(name, category):
    for spec in objects(name, category)[:5]:
        for link in spec.links:
            assert sum(len(m.faces) for m in link.meshes) > 12, link.name


@every_family
def test_write_partnet_dir(name, category, tmp_path):
    spec = objects(name, category)[3]
    names = expected_links(name, spec)
    out = write_partnet_dir(spec, tmp_path / f"{category}_3")
    for file in ("mobility.urdf", "semantics.txt", "meta.json"):
        assert (out / file).is_file()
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


@pytest.mark.parametrize("name", list(SETS))
def test_drawers_slide_out_top_to_bottom(name):
    for spec in objects(name, "drawer"):
        heights = [j.origin_xyz[2] for j in spec.joints]
        assert heights == sorted(heights, reverse=True)  # top to bottom
        v = posed_vertices(spec)
        tray_depth = spec.params["tray_depth"]
        for joint in spec.joints:
            assert joint.axis == (0.0, 1.0, 0.0)
            assert tray_depth < extents(v[joint.child])[1]
            assert 0.6 * tray_depth <= joint.upper <= 0.85 * tray_depth


# --------------------------------------------------------------------------- PM-Videos sizes


def test_laptop_sizes_and_limits():
    for spec in objects("pm", "laptop"):
        v = posed_vertices(spec)
        size = extents(whole(spec))
        assert 0.28 <= size[0] <= 0.40 and 0.19 <= size[1] <= 0.27
        assert 0.012 <= extents(v["base"])[2] <= 0.025
        assert 0.004 <= extents(v["lid"])[2] <= 0.010
        # Closed lid lies above the base, clear of it.
        assert v["lid"][:, 2].min() > v["base"][:, 2].max()
        (joint,) = spec.joints
        assert joint.axis == (1.0, 0.0, 0.0)
        assert 1.9 <= joint.upper <= 2.4
        # Hinge at the back (-y) top edge of the base.
        assert joint.origin_xyz[1] == pytest.approx(v["base"][:, 1].min())


def test_eyeglasses_sizes_and_limits():
    for spec in objects("pm", "eyeglasses"):
        v = posed_vertices(spec)
        assert 0.12 <= extents(v["frame"])[0] <= 0.15
        for temple in ("left_temple", "right_temple"):
            assert 0.12 <= extents(v[temple])[1] <= 0.15
            # Open temples reach back (-y) from the frame.
            assert v[temple][:, 1].min() < v["frame"][:, 1].min() - 0.1
        assert v["left_temple"][:, 0].mean() < 0 < v["right_temple"][:, 0].mean()
        left, right = spec.joints
        assert left.axis == (0.0, 0.0, 1.0) and right.axis == (0.0, 0.0, -1.0)
        assert all(1.4 <= j.upper <= 1.65 for j in spec.joints)


def test_dishwasher_sizes_and_limits():
    for spec in objects("pm", "dishwasher"):
        size = extents(whole(spec))
        assert 0.55 <= size[0] <= 0.65
        assert 0.80 <= size[2] <= 0.90
        assert 0.55 <= size[1] <= 0.65
        v = posed_vertices(spec)
        assert v["door"][:, 1].mean() > v["body"][:, 1].mean()  # the door at +y
        (joint,) = spec.joints
        assert abs(joint.axis[0]) == 1.0
        assert 1.35 <= joint.upper <= 1.6


def test_scissors_sizes_and_limits():
    for spec in objects("pm", "scissors"):
        v = posed_vertices(spec)
        assert 0.15 <= extents(whole(spec))[0] <= 0.25
        # Stacked blades: b strictly above a.
        assert v["blade_b"][:, 2].min() > v["blade_a"][:, 2].max()
        for key in ("thickness_a", "thickness_b"):
            assert 0.0015 <= spec.params[key] <= 0.003
        (joint,) = spec.joints
        assert abs(joint.axis[2]) == 1.0
        assert 0.7 <= joint.upper <= 1.1


def test_drawer_sizes_and_limits():
    for spec in objects("pm", "drawer"):
        size = extents(whole(spec))
        assert 0.40 <= size[0] <= 0.80
        assert 0.50 <= size[2] <= 1.00
        assert 0.40 <= size[1] <= 0.60


# --------------------------------------------------------------------------- primitives


def test_open_box_is_hollow_and_open():
    mesh = P.open_box((0.4, 0.3, 0.2), 0.01, "+z")
    solid = 0.4 * 0.3 * 0.2
    cavity = 0.38 * 0.28 * 0.19
    assert mesh.volume == pytest.approx(solid - cavity)
    np.testing.assert_allclose(mesh.bounds, [[-0.2, -0.15, -0.1], [0.2, 0.15, 0.1]])
    with pytest.raises(ValueError):
        P.open_box((1, 1, 1), 0.1, "up")


def test_ring_and_prism_are_outward():
    outer = P.rounded_rect_outline(0.05, 0.03, 0.01)
    inner = P.rounded_rect_outline(0.04, 0.02, 0.005)
    ring = P.ring(outer, inner, 0.0, 0.002)
    plate = P.prism(outer, 0.0, 0.002)
    hole = P.prism(inner, 0.0, 0.002)
    assert ring.is_watertight and ring.volume > 0
    assert ring.volume == pytest.approx(plate.volume - hole.volume)
    mirrored = P.mirrored_y(plate)
    assert mirrored.volume == pytest.approx(plate.volume)


def test_floor_centre_offset():
    mesh = P.box((0.2, 0.4, 0.1), center=(1.0, -2.0, 3.0))
    moved = P.translated(mesh, P.floor_centre_offset([mesh]))
    np.testing.assert_allclose(moved.bounds, [[-0.1, -0.2, 0.0], [0.1, 0.2, 0.1]], atol=1e-12)


def test_rotated_and_axis_aligned_builders():
    bar = P.box((0.1, 0.01, 0.01), center=(0.05, 0.0, 0.0))
    turned = P.rotated(bar, np.pi / 2, (0.0, 0.0, 1.0))
    np.testing.assert_allclose(
        turned.bounds, [[-0.005, 0.0, -0.005], [0.005, 0.1, 0.005]], atol=1e-12
    )
    for axis, column in (("x", 0), ("y", 1), ("z", 2)):
        cyl = P.cylinder(0.01, 0.2, center=(1.0, 2.0, 3.0), axis=axis)
        assert extents(cyl.vertices)[column] == pytest.approx(0.2)
        washer = P.annulus(0.01, 0.02, 0.003, axis=axis)
        assert extents(washer.vertices)[column] == pytest.approx(0.003)
        assert washer.volume == pytest.approx(np.pi * (0.02**2 - 0.01**2) * 0.003, rel=0.03)
    rim = P.rounded_rim(0.1, 0.06, 0.01, 0.005, 0.002)
    assert rim.is_watertight and rim.volume > 0
    np.testing.assert_allclose(extents(rim.vertices), [0.1, 0.06, 0.002])
