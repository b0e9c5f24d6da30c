"""Loading PartNet-Mobility directories: merging, meshes, joints, and clear errors."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from datasets.kinematics import SapienKinematics
from datasets.partnet_loader import PartNetError, load_partnet
from datasets.partnet_writer import write_partnet_dir
from datasets.procedural import make_object
from geometry.joints import joint_motion
from geometry.rigid import from_urdf_origin
from tests.urdf_fixtures import write_chain_model, write_slider_plus_model


def test_fixed_links_merge_into_parts_in_joint_order(tmp_path):
    obj = load_partnet(write_chain_model(tmp_path))
    assert obj.category == "storagefurniture"  # from meta.json, lowercased
    assert obj.instance_id == "9001"
    assert obj.part_names == ["body", "door", "drawer"]
    assert obj.parts[0].links == ("base", "link_0")
    assert obj.parts[1].links == ("link_1", "link_2")
    assert [j.name for j in obj.joints] == ["joint_door", "joint_drawer"]
    assert [(j.parent, j.child, j.type) for j in obj.joints] == [
        (0, 1, "revolute"),
        (0, 2, "prismatic"),
    ]
    np.testing.assert_allclose(obj.joints[0].axis, np.array([0, 1, 1]) / np.sqrt(2))
    assert obj.joints[1].rest == pytest.approx(0.05)  # zero lies outside [0.05, 0.3]
    np.testing.assert_allclose(obj.rest_qpos, [0.0, 0.05])


def test_meshes_are_moved_into_the_part_root_frame(tmp_path):
    obj = load_partnet(write_chain_model(tmp_path))
    box = trimesh.creation.box((0.4, 0.3, 0.5))
    # body mesh: visual origin, then the fixed root joint, into the frame of link "base"
    root_from_link0 = from_urdf_origin([0, 0, 0.1], [np.pi / 2, 0, -np.pi / 2])
    pose = root_from_link0 @ from_urdf_origin([0.01, 0, 0], [0, 0, 0.2])
    expected = box.vertices @ pose[:3, :3].T + pose[:3, 3]
    np.testing.assert_allclose(obj.parts[0].mesh.vertices, expected, atol=1e-12)
    # the door's joint is expressed in the body part's root (base) frame
    np.testing.assert_allclose(
        obj.joints[0].parent_from_joint,
        root_from_link0 @ from_urdf_origin([0.2, -0.1, 0.05], [0.1, -0.2, 0.3]),
        atol=1e-12,
    )
    # the handle (scale 0.5) is merged into the door with its fixed offset
    assert len(obj.parts[1].mesh.vertices) == 16


def test_procedural_object_round_trips_through_the_writer(tmp_path):
    spec = make_object("laptop", 7)
    obj = load_partnet(write_partnet_dir(spec, tmp_path / "0007"))
    assert obj.category == "laptop"
    assert obj.part_names == ["base", "lid"]
    n_faces = sum(len(m.faces) for m in spec.links[1].meshes)
    assert len(obj.parts[1].mesh.faces) == n_faces


def test_missing_urdf_is_one_clear_error(tmp_path):
    with pytest.raises(PartNetError, match="has no mobility.urdf"):
        load_partnet(tmp_path)


def test_missing_mesh_is_one_clear_error(tmp_path):
    d = write_chain_model(tmp_path)
    (d / "textured_objs" / "door.obj").unlink()
    with pytest.raises(PartNetError, match="door.obj is missing"):
        load_partnet(d)


def test_malformed_urdf_is_one_clear_error(tmp_path):
    d = write_chain_model(tmp_path)
    (d / "mobility.urdf").write_text("<robot><link name='a'>")
    with pytest.raises(PartNetError, match="not valid XML"):
        load_partnet(d)


def test_continuous_joint_reads_as_revolute_with_a_full_turn(tmp_path):
    d = write_chain_model(tmp_path)
    text = (d / "mobility.urdf").read_text().replace('type="revolute"', 'type="continuous"')
    (d / "mobility.urdf").write_text(text.replace('<limit lower="-0.5" upper="1.5"/>', ""))
    joint = load_partnet(d).joints[0]
    assert (joint.type, joint.lower, joint.upper) == ("revolute", -np.pi, np.pi)


def test_a_slider_plus_part_is_one_part_with_a_slide_and_a_turn(tmp_path):
    obj = load_partnet(write_slider_plus_model(tmp_path))
    assert obj.part_names == ["body", "door", "drawer"]  # the helper is no part
    assert [(j.name, j.type, j.parent, j.child, j.slides_turn) for j in obj.joints] == [
        ("joint_door", "revolute", 0, 1, False),
        ("joint_drawer", "prismatic", 0, 2, True),
        ("joint_turn", "revolute", 0, 2, False),
    ]
    slide, turn = obj.joints[1:]
    assert (turn.lower, turn.upper) == (-np.pi, np.pi)
    # the turn's frame is given with the slide at rest (0.05 m): base -> link_0 -> slide -> turn
    root_from_link0 = from_urdf_origin([0, 0, 0.1], [np.pi / 2, 0, -np.pi / 2])
    slide_frame = root_from_link0 @ from_urdf_origin([-0.1, 0, 0.02], [0, 0, 0.5])
    np.testing.assert_allclose(slide.parent_from_joint, slide_frame, atol=1e-12)
    at_rest = slide_frame @ from_urdf_origin([0.05, 0, 0], [0, 0, 0])
    np.testing.assert_allclose(
        turn.parent_from_joint, at_rest @ from_urdf_origin([0.02, 0.03, 0], [0.3, 0, 0]), atol=1e-12
    )


def test_a_slider_plus_part_moves_in_sapien_as_the_joints_say(tmp_path):
    obj = load_partnet(write_slider_plus_model(tmp_path))
    kin = SapienKinematics(obj)
    slide, turn = obj.joints[1:]
    d_s = slide.parent_from_joint[:3, :3] @ slide.axis  # in the body's root-link frame
    for q in ([0.3, 0.05, 0.0], [0.0, 0.2, 1.0], [1.0, 0.3, -2.5]):
        expected = (
            from_urdf_origin((q[1] - slide.rest) * d_s, [0, 0, 0])
            @ turn.parent_from_joint
            @ joint_motion("revolute", turn.axis, np.zeros(3), q[2])
        )
        np.testing.assert_allclose(kin.link_poses(np.array(q))[2], expected, atol=1e-5)
