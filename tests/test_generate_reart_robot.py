"""ReArt-Videos and RobotArm-Videos: the same store and behaviour as PM-Videos, with a noisy
sensor, clutter in the crop, and a robot arm on a tripod-mounted camera's video."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from datasets.config import SplitPlan, profile_config
from datasets.generate import GenerationError, generate
from datasets.sampling import NOT_OBJECT
from datasets.store import open_store
from ppfbench.cli import app
from tests.test_generate import _tree_digest


@pytest.fixture(scope="module")
def reart_store(tmp_path_factory):
    cfg = profile_config(
        "quick",
        "reart_videos",
        categories=("box", "cutter"),
        train=SplitPlan(1, 1, 4),
        test=SplitPlan(1, 1, 4),
        n_points=512,
    )
    out = tmp_path_factory.mktemp("reart") / "reart.zarr"
    generate(cfg, out)
    return out, cfg


def test_reart_store_validates_with_clutter_in_the_crop_and_a_noisy_sensor(reart_store):
    out, cfg = reart_store
    store = open_store(out)
    assert store.attrs["dataset"] == "reart_videos"
    info = store.videos(category="cutter")[0]
    assert info.parts == ("handle", "blade")
    assert [j.type for j in info.joints] == ["prismatic"]
    assert info.extra["sensor_noise"] and info.extra["distractors"] == 3
    labels = np.concatenate(
        [store.ground_truth(v.video_id)["part_labels"][:].ravel() for v in store.videos()]
    )
    assert (labels == NOT_OBJECT).mean() > 0.01  # the crop holds support and clutter points
    # the sensor: depth quantised to the millimetre, with holes inside the object's mask
    vid = info.video_id
    depth = store.depth_m(vid, 1)
    mask = store.observations(vid)["mask"][1]
    valid = depth[depth > 0]
    np.testing.assert_allclose(valid * 1000, np.round(valid * 1000), atol=1e-3)
    exact_missing = (mask & (depth == 0)).sum()
    assert exact_missing > 0


def test_reart_generation_is_deterministic(reart_store, tmp_path):
    out, cfg = reart_store
    generate(cfg, tmp_path / "again.zarr")
    assert _tree_digest(tmp_path / "again.zarr") == _tree_digest(out)


def test_reart_points_of_a_part_lie_in_its_box_up_to_sensor_noise(reart_store):
    out, _ = reart_store
    store = open_store(out)
    from geometry.rigid import invert

    for info in store.videos():
        gt = store.ground_truth(info.video_id)
        points, labels = store.observations(info.video_id)["points"][:], gt["part_labels"][:]
        poses, extents = gt["poses"][:], gt["extents"][:]
        inside = []
        for t in range(info.n_frames):
            for k in range(len(info.parts)):
                p = points[t][labels[t] == k].astype(np.float64)
                local = p @ invert(poses[t, k])[:3, :3].T + invert(poses[t, k])[:3, 3]
                inside.append((np.abs(local) <= extents[t, k] / 2 + 0.01).all(axis=1))
        # flying pixels and noise may push a few points out; nearly all stay within 1 cm
        assert np.concatenate(inside).mean() > 0.97


def test_robotarm_store_one_robot_in_both_splits_with_different_videos(tmp_path):
    cfg = profile_config(
        "quick",
        "robotarm_videos",
        train=SplitPlan(1, 1, 3),
        test=SplitPlan(1, 1, 3),
        n_points=512,
    )
    generate(cfg, tmp_path / "robot.zarr")
    store = open_store(tmp_path / "robot.zarr")
    train, test = store.videos(split="train"), store.videos(split="test")
    assert train[0].instance_id == test[0].instance_id == "panda_v2"
    assert train[0].video_index != test[0].video_index
    assert len(train[0].parts) == 8 and len(train[0].joints) == 7
    q_train = store.ground_truth(train[0].video_id)["joint_states"][:]
    q_test = store.ground_truth(test[0].video_id)["joint_states"][:]
    assert not np.allclose(q_train, q_test)
    cams = store.ground_truth(test[0].video_id)["camera_poses"][:]
    assert np.ptp(cams[:, :3, 3], axis=0).max() < 0.01  # a tripod, not an orbit
    # the robot is recorded as the configuration names it, not by this machine's path to it
    assert {v.extra["object_dir"] for v in store.videos()} == {cfg.urdf}


def test_bad_requests_for_the_new_datasets(tmp_path):
    with pytest.raises(GenerationError, match="unknown category 'laptop'; known: box"):
        generate(profile_config("quick", "reart_videos", categories=("laptop",)), tmp_path / "x")
    with pytest.raises(GenerationError, match="does not exist"):
        generate(
            profile_config("quick", "robotarm_videos", urdf=str(tmp_path / "no.urdf")),
            tmp_path / "y",
        )
    with pytest.raises(GenerationError, match="is a folder, not a URDF file"):
        generate(profile_config("quick", "robotarm_videos", urdf=str(tmp_path)), tmp_path / "y")
    runner = CliRunner()
    result = runner.invoke(
        app,
        [
            "generate",
            "robotarm-videos",
            "--out",
            str(tmp_path / "z"),
            "--urdf",
            str(tmp_path / "none.urdf"),
        ],
    )
    assert result.exit_code == 2 and "does not exist" in result.output
    result = runner.invoke(
        app, ["generate", "reart-videos", "--out", str(tmp_path / "z"), "--categories", "toaster"]
    )
    assert result.exit_code == 2 and "unknown category 'toaster'" in result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_the_crop_grows_the_mask_as_a_dilation_of_the_whole_image() -> None:
    """``grown_mask`` dilates the mask's bounding box only; the crop is the same as scipy's
    dilation of the whole image, at the image's borders and for scattered masks too."""
    from scipy import ndimage

    from datasets.sampling import grown_mask

    rng = np.random.default_rng(0)
    for _ in range(100):
        h, w = rng.integers(5, 90, 2)
        mask = rng.random((h, w)) < rng.choice([0.0, 0.002, 0.03])
        r, c = rng.integers(0, h), rng.integers(0, w)
        mask[r : r + rng.integers(1, 30), c : c + rng.integers(1, 30)] = True
        for margin in (1, 4, 6):
            expected = ndimage.binary_dilation(mask, iterations=margin)
            np.testing.assert_array_equal(grown_mask(mask, margin), expected)
    assert not grown_mask(np.zeros((4, 5), bool), 3).any()
    with pytest.raises(ValueError, match="at least 1"):
        grown_mask(np.ones((4, 5), bool), 0)
