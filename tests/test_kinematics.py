"""SAPIEN's link poses against the URDF's own joint transforms, computed here independently."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from datasets.kinematics import SapienKinematics
from datasets.partnet_loader import load_partnet
from datasets.partnet_writer import write_partnet_dir
from datasets.procedural import CATEGORIES, make_object
from geometry.rigid import make_pose
from tests.geometry import axis_angle as _axis_angle
from tests.geometry import rpy as _rpy
from tests.urdf_fixtures import write_chain_model


def urdf_fk(urdf_text: str, qpos: dict[str, float]) -> dict[str, np.ndarray]:
    """root_from_link for every link: the product of origin and motion along each chain."""
    robot = ET.fromstring(urdf_text)
    joints = {j.find("child").get("link"): j for j in robot.findall("joint")}
    poses: dict[str, np.ndarray] = {}

    def pose(link: str) -> np.ndarray:
        if link in poses:
            return poses[link]
        if link not in joints:
            poses[link] = np.eye(4)
            return poses[link]
        j = joints[link]
        origin = j.find("origin")
        xyz = (
            [float(v) for v in origin.get("xyz", "0 0 0").split()]
            if origin is not None
            else [0] * 3
        )
        rpy = (
            [float(v) for v in origin.get("rpy", "0 0 0").split()]
            if origin is not None
            else [0] * 3
        )
        o = np.eye(4)
        o[:3, :3], o[:3, 3] = _rpy(*rpy), xyz
        motion = np.eye(4)
        if j.get("type") != "fixed":
            axis = np.array([float(v) for v in j.find("axis").get("xyz").split()])
            axis /= np.linalg.norm(axis)
            q = qpos[j.get("name")]
            if j.get("type") == "revolute":
                motion[:3, :3] = _axis_angle(axis, q)
            else:
                motion[:3, 3] = axis * q
        poses[link] = pose(j.find("parent").get("link")) @ o @ motion
        return poses[link]

    for link in robot.findall("link"):
        pose(link.get("name"))
    return poses


def _check(obj, rng: np.random.Generator, n_states: int = 5) -> float:
    kin = SapienKinematics(obj)
    text = obj.urdf_path.read_text()
    worst = 0.0
    for _ in range(n_states):
        q = rng.uniform(obj.limits[:, 0], obj.limits[:, 1])
        ours = kin.link_poses(q)
        ref = urdf_fk(text, {j.name: float(v) for j, v in zip(obj.joints, q, strict=True)})
        canonical = make_pose(obj.canonical_from_root)  # poses are in the canonical frame
        for k, part in enumerate(obj.parts):
            worst = max(worst, float(np.abs(ours[k] - canonical @ ref[part.root_link]).max()))
    return worst


def test_sapien_matches_urdf_chain_with_fixed_links_and_offsets(tmp_path):
    obj = load_partnet(write_chain_model(tmp_path), "drawer")
    assert _check(obj, np.random.default_rng(0), n_states=20) < 1e-6


@pytest.mark.parametrize("category", sorted(CATEGORIES))
def test_sapien_matches_urdf_on_procedural_objects(tmp_path, category):
    obj = load_partnet(write_partnet_dir(make_object(category, 3), tmp_path / category))
    assert _check(obj, np.random.default_rng(1)) < 1e-6


def test_link_poses_are_float64_rotations(tmp_path):
    obj = load_partnet(write_chain_model(tmp_path), "drawer")
    poses = SapienKinematics(obj).link_poses(obj.rest_qpos)
    assert poses.dtype == np.float64
    for pose in poses:
        np.testing.assert_allclose(pose[:3, :3].T @ pose[:3, :3], np.eye(3), atol=1e-12)
        assert np.linalg.det(pose[:3, :3]) == pytest.approx(1.0, abs=1e-12)


def test_sapien_matches_urdf_on_the_panda_with_its_fingers_merged():
    from datasets.config import PANDA_FINGERS, PANDA_URDF
    from datasets.objects import resolve_urdf
    from datasets.partnet_loader import load_urdf

    obj = load_urdf(resolve_urdf(PANDA_URDF), "panda", merge_joints=PANDA_FINGERS)
    assert len(obj.parts) == 8 and len(obj.joints) == 7  # link0, links 1-7 (hand merged)
    assert obj.merged_joints == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    kin = SapienKinematics(obj)
    text = obj.urdf_path.read_text()
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(obj.limits[:, 0], obj.limits[:, 1])
        ours = kin.link_poses(q)
        states = {j.name: float(v) for j, v in zip(obj.joints, q, strict=True)}
        ref = urdf_fk(text, {**states, **obj.merged_joints})
        for k, part in enumerate(obj.parts):
            assert np.abs(ours[k] - ref[part.root_link]).max() < 1e-6
