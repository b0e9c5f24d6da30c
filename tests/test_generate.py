"""The PM-Videos generator and its store: content, determinism, resumption, refusals."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import numpy as np
import pytest
import zarr

from datasets.config import SplitPlan, profile_config
from datasets.generate import GenerationError, generate
from datasets.store import StoreError, open_store
from geometry.rigid import invert


def _tree_digest(path: Path, sub: str = "videos") -> dict[str, str]:
    """sha256 of every file under ``path/sub`` (arrays' chunks and metadata)."""
    return {
        str(p.relative_to(path)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted((path / sub).rglob("*"))
        if p.is_file()
    }


def _small_cfg(**kw):
    base = dict(
        categories=("laptop",), train=SplitPlan(1, 1, 4), test=SplitPlan(1, 1, 4), n_points=256
    )
    base.update(kw)
    return profile_config("quick", **base)


def test_store_validates_and_has_the_documented_arrays(tiny_store):
    store = open_store(tiny_store)
    assert store.attrs["dataset"] == "pm_videos"
    assert len(store.video_ids) == 4
    assert {v.split for v in store.videos()} == {"train", "test"}
    vid = store.videos(category="drawer")[0]
    assert vid.parts == ("body", "drawer_0", "drawer_1", "drawer_2")
    assert [j.type for j in vid.joints] == ["prismatic"] * 3
    obs = store.observations(vid.video_id)
    assert obs["points"].shape == (6, 512, 3) and obs["points"].dtype == np.float32
    assert obs["depth"].shape == (6, 480, 640)
    assert sorted(obs.array_keys()) == ["depth", "mask", "points", "timestamps"]
    assert "poses" not in obs  # ground truth lives in its own group


def test_points_lie_in_their_parts_ground_truth_boxes(tiny_store):
    """Rendering, kinematics and ground truth agree: every observed point, mapped by the inverse
    of its part's ground-truth pose, falls inside the part's box (PROTOCOL.md part frames)."""
    store = open_store(tiny_store)
    for info in store.videos():
        obs, gt = store.observations(info.video_id), store.ground_truth(info.video_id)
        points, labels = obs["points"][:], gt["part_labels"][:]
        poses, extents = gt["poses"][:], gt["extents"][:]
        for t in range(info.n_frames):
            for k in range(len(info.parts)):
                p = points[t][labels[t] == k].astype(np.float64)
                if len(p) == 0:
                    continue
                local = p @ invert(poses[t, k])[:3, :3].T + invert(poses[t, k])[:3, 3]
                assert (np.abs(local) <= extents[t, k] / 2 + 1e-4).all(), (info.video_id, t, k)


def test_observations_agree_with_depth_and_mask(tiny_store):
    store = open_store(tiny_store)
    info = store.videos()[0]
    obs, gt = store.observations(info.video_id), store.ground_truth(info.video_id)
    mask, ids = obs["mask"][2], gt["part_id_image"][2]
    np.testing.assert_array_equal(mask, (ids >= 0) & (ids < len(info.parts)))
    depth = store.depth_m(info.video_id, 2)
    pts = obs["points"][2]
    intr = info.intrinsics
    u = np.floor(pts[:, 0] / pts[:, 2] * intr.fx + intr.cx).astype(int)
    v = np.floor(pts[:, 1] / pts[:, 2] * intr.fy + intr.cy).astype(int)
    assert mask[v, u].all()
    np.testing.assert_allclose(depth[v, u], pts[:, 2], atol=1e-4)  # 0.1 mm storage unit


def test_same_seed_gives_byte_identical_arrays(tmp_path):
    cfg = _small_cfg()
    generate(cfg, tmp_path / "a.zarr")
    generate(cfg, tmp_path / "b.zarr")
    assert _tree_digest(tmp_path / "a.zarr") == _tree_digest(tmp_path / "b.zarr")
    generate(_small_cfg(seed=1), tmp_path / "c.zarr")
    assert _tree_digest(tmp_path / "a.zarr") != _tree_digest(tmp_path / "c.zarr")


def test_an_interrupted_run_resumes_with_only_the_missing_video(tmp_path):
    cfg = _small_cfg()
    out = tmp_path / "s.zarr"
    generate(cfg, out)
    reference = _tree_digest(out)
    # simulate an interruption: the last video never got renamed, a partial one is left behind
    victim = open_store(out).video_ids[-1]
    shutil.move(out / "videos" / victim, out / "partial" / victim)
    (out / "partial" / victim / "obs" / "points" / "zarr.json").unlink()
    zarr.open_group(str(out), mode="r+").attrs["complete"] = False
    with pytest.raises(StoreError, match="incomplete .* run the same generate command again"):
        open_store(out)
    lock = tmp_path / "s.zarr.lock"  # while a generation holds the store, it is said
    lock.write_text("{}")
    with pytest.raises(StoreError, match=f"incomplete .* a ppfbench run holds {lock}: wait"):
        open_store(out)
    lock.unlink()
    result = generate(cfg, out)
    assert result == {"planned": 2, "written": 1, "skipped": 1}
    assert _tree_digest(out) == reference
    assert not [p for p in (out / "partial").iterdir() if p.is_dir()]


def test_existing_store_is_not_replaced_without_overwrite(tmp_path):
    out = tmp_path / "s.zarr"
    generate(_small_cfg(), out)
    with pytest.raises(GenerationError, match="different configuration; pass --overwrite"):
        generate(_small_cfg(seed=5), out)
    assert open_store(out).attrs["seed"] == 0
    generate(_small_cfg(seed=5), out, overwrite=True)
    assert open_store(out).attrs["seed"] == 5


def test_overwrite_replaces_only_a_store(tmp_path):
    out = tmp_path / "notes"
    out.mkdir()
    (out / "mine.txt").write_text("not a store")
    with pytest.raises(GenerationError, match="replaces only a ppfbench store"):
        generate(_small_cfg(), out, overwrite=True)
    assert [p.name for p in out.iterdir()] == ["mine.txt"]


def test_bad_requests_write_nothing(tmp_path):
    with pytest.raises(GenerationError, match="unknown category 'toaster'; known: laptop"):
        generate(_small_cfg(categories=("toaster",)), tmp_path / "x.zarr")
    with pytest.raises(GenerationError, match="--seed must be at least 0, not -1"):
        generate(_small_cfg(seed=-1), tmp_path / "x.zarr")
    with pytest.raises(GenerationError, match="is not a directory"):
        generate(_small_cfg(), tmp_path / "missing" / "x.zarr")
    with pytest.raises(GenerationError, match="has no mobility.urdf"):
        generate(
            _small_cfg(
                partnet_root=str(tmp_path),
                partnet_ids=("123",),
                train=SplitPlan(0, 1, 4),
                test=SplitPlan(0, 1, 4),
            ),
            tmp_path / "y.zarr",
        )
    (tmp_path / "file").write_text("x")
    with pytest.raises(GenerationError, match="exists and is not a directory"):
        generate(_small_cfg(), tmp_path / "file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_reading_frames_gives_those_frames_whatever_their_spacing(tiny_store):
    store = open_store(tiny_store)
    vid = store.video_ids[0]
    for name in ("obs/points", "obs/mask", "obs/depth", "gt/poses"):
        whole = store.read(vid, name)
        for frames in ([0, 1, 2, 3, 4, 5], [1, 3, 5], [2], [0, 4], [5, 1], [0, 2, 3]):
            assert np.array_equal(store.read(vid, name, frames), whole[frames]), (name, frames)


def test_validation_names_what_is_wrong(tmp_path, tiny_store):
    copy = tmp_path / "copy.zarr"
    shutil.copytree(tiny_store, copy)
    store = open_store(copy)
    vid = store.video_ids[0]
    g = zarr.open_group(str(copy / "videos" / vid / "obs"), mode="r+")
    del g["points"]
    g.create_array("points", shape=(6, 512, 2), dtype="float32")
    with pytest.raises(
        StoreError, match=r"array obs/points is float32\[6, 512, 2\], expected float32\[6, 512, 3\]"
    ):
        open_store(copy)
    shutil.rmtree(copy / "videos" / vid)
    with pytest.raises(StoreError, match=f"video {vid} is planned but missing"):
        open_store(copy)
    zarr.open_group(str(copy), mode="r+").attrs["ppfbench_schema"] = 99
    with pytest.raises(StoreError, match="schema version 99; this ppfbench reads versions 1, 2"):
        open_store(copy)
    with pytest.raises(StoreError, match="does not exist"):
        open_store(tmp_path / "nothing")


def test_a_real_partnet_directory_goes_through_the_same_pipeline(tmp_path):
    from tests.urdf_fixtures import write_chain_model

    root = tmp_path / "partnet"
    for model in ("9001", "9002"):
        write_chain_model(root, model)
    cfg = _small_cfg(
        categories=("storagefurniture",),
        partnet_root=str(root),
        partnet_ids=("9001", "9002"),
        train=SplitPlan(1, 1, 3),
        test=SplitPlan(1, 1, 3),
    )
    generate(cfg, tmp_path / "pm.zarr")
    store = open_store(tmp_path / "pm.zarr")
    assert sorted(v.instance_id for v in store.videos()) == ["9001", "9002"]
    info = store.videos()[0]
    assert info.parts == ("body", "door", "drawer")
    assert not (tmp_path / "pm.zarr" / "objects").exists()  # real models are read in place
    assert {v.extra["object_dir"] for v in store.videos()} == {"9001", "9002"}  # under the root
    labels = store.ground_truth(info.video_id)["part_labels"][:]
    assert set(np.unique(labels)) <= {0, 1, 2}


def test_a_version_1_store_without_completion_marks_is_still_read(tmp_path):
    from datasets.store import VIDEO_COMPLETE

    out = tmp_path / "v1.zarr"
    generate(_small_cfg(), out)
    root = zarr.open_group(str(out), mode="r+")
    root.attrs["ppfbench_schema"] = 1
    for vid in root.attrs["videos_planned"]:
        del root[f"videos/{vid}"].attrs[VIDEO_COMPLETE]
    store = open_store(out)
    assert len(store.videos()) == 2
    with pytest.raises(GenerationError, match="not a store of this ppfbench"):
        generate(_small_cfg(), out)  # resuming writes version 2: a v1 store is not resumed
