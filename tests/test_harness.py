"""The evaluation harness: what trackers can see, failures, the results folder, resumption."""

from __future__ import annotations

import dataclasses
import json
from typing import ClassVar

import numpy as np
import pandas as pd
import pytest

from datasets.store import open_store
from harness.episode import initial_state, run_episode
from harness.runner import EvalConfig, EvaluationError, evaluate
from metrics import rotation_error_deg
from trackers.methods import MethodSpec, add_method, make_tracker
from trackers.protocol import InitInfo, Observation, PartEstimates, PrivilegedObservation

SEEN: dict[str, list] = {}


class SpyTracker:
    """Records the types of what it is given; answers like static."""

    name: ClassVar[str] = "test-spy"
    uses: ClassVar[frozenset[str]] = frozenset()

    def reset(self, init: InitInfo) -> None:
        SEEN.setdefault(self.name, []).append(init)
        self._est = PartEstimates(init.part_poses.copy(), init.part_extents.copy())

    def step(self, obs: Observation) -> PartEstimates:
        SEEN[self.name].append(obs)
        return self._est


class LabelSpyTracker(SpyTracker):
    name: ClassVar[str] = "test-spy-labels"
    uses: ClassVar[frozenset[str]] = frozenset({"part_labels"})


add_method(MethodSpec("test-spy", SpyTracker, "test tracker"))
add_method(MethodSpec("test-spy-labels", LabelSpyTracker, "test tracker"))


def _all_arrays(value, seen=None):
    """Every numpy array reachable from a tracker input."""
    seen = seen if seen is not None else set()
    if id(value) in seen:
        return []
    seen.add(id(value))
    if isinstance(value, np.ndarray):
        return [value]
    if dataclasses.is_dataclass(value):
        return [
            a for f in dataclasses.fields(value) for a in _all_arrays(getattr(value, f.name), seen)
        ]
    if isinstance(value, (tuple, list)):
        return [a for v in value for a in _all_arrays(v, seen)]
    return []


def test_an_honest_tracker_gets_exactly_the_protocol_fields(tiny_store):
    store = open_store(tiny_store)
    vid = store.videos(split="test")[0].video_id
    SEEN.clear()
    run_episode(make_tracker("test-spy"), store, vid)
    init, *steps = SEEN["test-spy"]
    assert {f.name for f in dataclasses.fields(init)} == {
        "dataset",
        "category",
        "part_names",
        "joints",
        "intrinsics",
        "observation",
        "part_poses",
        "part_extents",
    }
    assert {f.name for f in dataclasses.fields(init.joints[0])} == {
        "name",
        "type",
        "parent",
        "child",
        "axis_direction",
        "axis_point",
    }
    for obs in [init.observation, *steps]:
        assert type(obs) is Observation
        assert {f.name for f in dataclasses.fields(obs)} == {
            "frame",
            "timestamp",
            "points",
            "depth",
            "mask",
        }
        assert not hasattr(obs, "part_labels")
    assert [o.frame for o in steps] == list(range(1, 6))
    # nothing the tracker holds is a ground-truth array, and nothing can be written through
    gt = store.ground_truth(vid)
    truth = [gt["poses"][0], gt["extents"][0], gt["part_labels"][0]]
    for arr in _all_arrays(SEEN["test-spy"]):
        assert not arr.flags.writeable
        for t in truth:
            assert not (arr.shape == t.shape and np.array_equal(arr, t))
    # the initial state is perturbed: not the ground truth
    rot = rotation_error_deg(init.part_poses[:, :3, :3], gt["poses"][0][:, :3, :3])
    assert (rot > 0).all()


def test_only_a_declared_privileged_tracker_gets_part_labels(tiny_store):
    store = open_store(tiny_store)
    vid = store.videos(split="test")[0].video_id
    SEEN.clear()
    run_episode(make_tracker("test-spy-labels"), store, vid)
    init, *steps = SEEN["test-spy-labels"]
    assert isinstance(steps[0], PrivilegedObservation)
    np.testing.assert_array_equal(steps[0].part_labels, store.ground_truth(vid)["part_labels"][1])


def test_the_initial_state_is_seeded_by_store_and_video(tiny_store):
    store = open_store(tiny_store)
    a, b = store.video_ids[:2]
    s1, s2, s3 = initial_state(store, a), initial_state(store, a), initial_state(store, b)
    np.testing.assert_array_equal(s1.poses, s2.poses)
    assert not np.array_equal(s1.poses[0], s3.poses[0])


def test_perturbation_magnitudes_follow_the_protocol():
    from harness.perturbation import perturb_initial_state

    rng = np.random.default_rng(0)
    poses = np.tile(np.eye(4), (2000, 1, 1))
    extents = np.ones((2000, 3))
    s = perturb_initial_state(
        poses, extents, np.tile([1.0, 0, 0], (500, 1)), np.zeros((500, 3)), rng
    )
    angles = rotation_error_deg(s.poses[:, :3, :3], poses[:, :3, :3])
    assert angles.mean() == pytest.approx(3 * np.sqrt(2 / np.pi), rel=0.05)  # E|N| x 3 deg
    shifts = np.linalg.norm(s.poses[:, :3, 3], axis=1)
    assert shifts.mean() == pytest.approx(0.02 * np.sqrt(2 / np.pi), rel=0.05)
    factors = s.extents[:, 0]
    assert (
        np.allclose(s.extents, factors[:, None]) and factors.min() >= 0.8 and factors.max() <= 1.2
    )
    assert factors.std() == pytest.approx(0.05, rel=0.1)
    tilt = np.rad2deg(np.arccos(np.clip(s.axis_directions[:, 0], -1, 1)))
    assert tilt.mean() == pytest.approx(3 * np.sqrt(2 / np.pi), rel=0.1)
    assert np.linalg.norm(s.axis_points, axis=1).mean() == pytest.approx(
        0.01 * np.sqrt(2 / np.pi), rel=0.1
    )


def test_failures_are_recorded_and_the_run_goes_on(tiny_store, tmp_path, plugins):
    methods = ("static", "test-cheater", "test-raiser", "test-nan", "test-skewed")
    cfg = EvalConfig(store=str(tiny_store), methods=methods)
    summary = evaluate(cfg, tmp_path / "res")
    failures = pd.read_csv(tmp_path / "res" / "failures.csv")
    reasons = dict(
        zip(failures["method"] + "|" + failures["video"], failures["reason"], strict=True)
    )
    assert len(failures) == 4 * 2  # four failing methods x two test videos
    assert all(
        "AttributeError" in r and "part_labels" in r
        for k, r in reasons.items()
        if k.startswith("test-cheater")
    )
    assert all("boom at frame 2" in r for k, r in reasons.items() if k.startswith("test-raiser"))
    assert all("NaN" in r for k, r in reasons.items() if k.startswith("test-nan"))
    assert all("orthonormal" in r for k, r in reasons.items() if k.startswith("test-skewed"))
    static = summary[summary["method"] == "static"]
    assert (static["n_failed"] == 0).all() and static["rot_err_deg"].notna().all()
    # failing never pays: a failed video is scored with its last valid answer held and every
    # part lost from the failure on (the cheater fails at frame 1: it scores as static, lost)
    cheater = summary[summary["method"] == "test-cheater"].set_index(["category", "part"])
    held = static.set_index(["category", "part"])
    assert (cheater["n_failed"] == 1).all() and (cheater["n_frames"] == held["n_frames"]).all()
    np.testing.assert_allclose(cheater["rot_err_deg"], held["rot_err_deg"], atol=1e-12)
    assert (cheater["lost_share"] == 1.0).all() and (held["lost_share"] < 1.0).any()


def test_static_scores_its_initial_state_against_every_frame(tiny_store, tmp_path):
    cfg = EvalConfig(store=str(tiny_store), methods=("static",))
    evaluate(cfg, tmp_path / "res")
    rows = pd.read_parquet(tmp_path / "res" / "per_frame.parquet")
    store = open_store(tiny_store)
    vid = store.videos(split="test")[0].video_id
    init = initial_state(store, vid)
    gt = store.ground_truth(vid)["poses"][:]
    mine = rows[(rows["video"] == vid)].sort_values(["frame", "part"])
    assert mine["frame"].min() == 1  # frame 0 is not scored
    expected = rotation_error_deg(
        np.broadcast_to(init.poses[:, :3, :3], gt[1:, :, :3, :3].shape), gt[1:, :, :3, :3]
    )
    np.testing.assert_allclose(mine["rot_err_deg"].to_numpy(), expected.ravel(), atol=1e-9)
    assert (mine["step_ms"] >= 0).all()
    run = json.loads((tmp_path / "res" / "run.json").read_text())
    assert {"config", "packages", "git_revision", "machine", "threads"} <= set(run)


def test_results_resume_and_refuse_another_configuration(tiny_store, tmp_path):
    out = tmp_path / "res"
    cfg = EvalConfig(store=str(tiny_store), methods=("static",))
    evaluate(cfg, out)
    files = sorted((out / "videos" / "static").glob("*.json"))
    keep, redo = files
    stamp = keep.stat().st_mtime_ns
    redo.unlink()
    evaluate(cfg, out)
    assert keep.stat().st_mtime_ns == stamp and redo.exists()
    with pytest.raises(EvaluationError, match="different configuration; pass --overwrite"):
        evaluate(EvalConfig(store=str(tiny_store), methods=("static",), frame_stride=2), out)
    evaluate(
        EvalConfig(store=str(tiny_store), methods=("static",), frame_stride=2), out, overwrite=True
    )
    rows = pd.read_parquet(out / "per_frame.parquet")
    assert sorted(rows["frame"].unique()) == [2, 4]


def test_a_resume_names_the_results_file_it_cannot_read(tiny_store, tmp_path):
    """A damaged per-video file or config.json is named in the refusal (not pyarrow's
    '<Buffer>' or json's bare 'Expecting value'); restored, the folder resumes."""
    import re

    out = tmp_path / "res"
    cfg = EvalConfig(store=str(tiny_store), methods=("static",))
    evaluate(cfg, out)
    vid = sorted((out / "videos" / "static").glob("*.json"))[0].stem
    for path, kind in (
        (out / "videos" / "static" / f"{vid}.json", "JSON"),
        (out / "videos" / "static" / f"{vid}.parquet", "parquet"),
        (out / "videos" / "static" / f"{vid}.npz", "npz"),
        (out / "config.json", "JSON"),
    ):
        whole = path.read_bytes()
        path.write_bytes(whole[:5])
        with pytest.raises(ValueError, match=f"^{re.escape(str(path))} is not a readable {kind}"):
            evaluate(cfg, out)
        path.write_bytes(whole)
    evaluate(cfg, out)


def test_categories_choose_the_videos_and_the_summary(tiny_store, tmp_path):
    out = tmp_path / "res"
    cfg = EvalConfig(store=str(tiny_store), methods=("static",), categories=("drawer",))
    summary = evaluate(cfg, out)
    drawers = {
        v.video_id for v in open_store(tiny_store).videos(split="test") if v.category == "drawer"
    }
    rows = pd.read_parquet(out / "per_frame.parquet")
    assert set(rows["video"]) == drawers and set(rows["category"]) == {"drawer"}
    assert set(summary["category"]) == {"drawer"}
    assert {p.stem for p in (out / "videos" / "static").glob("*.json")} == drawers
    with pytest.raises(EvaluationError, match="different configuration"):
        evaluate(dataclasses.replace(cfg, categories=("laptop",)), out)
    with pytest.raises(
        EvaluationError, match="has no chair videos; its categories: drawer, laptop"
    ):
        evaluate(dataclasses.replace(cfg, categories=("chair",)), tmp_path / "r")
    assert not (tmp_path / "r").exists()


def test_a_results_folder_from_before_the_categories_field_resumes(tiny_store, tmp_path):
    out = tmp_path / "res"
    cfg = EvalConfig(store=str(tiny_store), methods=("static",))
    evaluate(cfg, out)
    recorded = json.loads((out / "config.json").read_text())
    del recorded["categories"]  # as a folder written before the field existed
    (out / "config.json").write_text(json.dumps(recorded))
    done = sorted((out / "videos" / "static").glob("*.json"))
    stamps = [f.stat().st_mtime_ns for f in done]
    evaluate(cfg, out)  # resumed: nothing is run again
    assert [f.stat().st_mtime_ns for f in done] == stamps


def test_bad_requests(tiny_store, tmp_path):
    with pytest.raises(EvaluationError, match="unknown method 'nope'; known: .*icp.*static"):
        evaluate(EvalConfig(store=str(tiny_store), methods=("nope",)), tmp_path / "r")
    with pytest.raises(EvaluationError, match="unknown split"):
        evaluate(
            EvalConfig(store=str(tiny_store), methods=("static",), split="val"), tmp_path / "r"
        )
    with pytest.raises(EvaluationError, match="does not exist"):
        evaluate(EvalConfig(store=str(tmp_path / "none.zarr"), methods=("static",)), tmp_path / "r")
    assert not (tmp_path / "r").exists()


class CanonicalSpy(SpyTracker):
    uses = frozenset({"canonical_parts", "keyframe_reset"})


add_method(MethodSpec("test-spy-canonical", CanonicalSpy, "test tracker"))


def test_privileged_controls_reach_only_the_tracker_that_declares_them(tmp_path):
    from datasets.config import SplitPlan, profile_config
    from datasets.generate import generate
    from trackers.protocol import KEYFRAME_RESET_EVERY, PrivilegedInitInfo

    tiny_store = tmp_path / "long.zarr"  # 32 frames: two keyframe resets
    cfg = profile_config(
        "quick", categories=("laptop",), train=SplitPlan(0, 1, 32), test=SplitPlan(1, 1, 32)
    )
    generate(cfg, tiny_store)
    store = open_store(tiny_store)
    vid = store.videos(split="test")[0].video_id
    SEEN.clear()
    result = run_episode(make_tracker("test-spy-canonical"), store, vid)
    init, *steps = SEEN["test-spy"]
    assert isinstance(init, PrivilegedInitInfo)
    truth = store.ground_truth(vid)
    np.testing.assert_array_equal(np.stack(init.canonical_parts), truth["canonical_points"][:])
    reset_at = [s.frame for s in steps if s.keyframe_poses is not None]
    assert reset_at == [KEYFRAME_RESET_EVERY, 2 * KEYFRAME_RESET_EVERY]
    for s in steps:
        if s.keyframe_poses is not None:
            np.testing.assert_array_equal(s.keyframe_poses, truth["poses"][s.frame])
        assert s.part_labels is None  # not declared: not handed out
    assert result.handed_out == {"canonical_parts", "keyframe_reset"}
    # an honest tracker's types have no field for either
    SEEN.clear()
    run_episode(make_tracker("test-spy"), store, vid)
    init, *steps = SEEN["test-spy"]
    assert type(init) is InitInfo and all(type(s) is Observation for s in steps)
    # a store without canonical points: the video fails in one sentence, nothing handed out
    import shutil

    old = tmp_path / "old.zarr"
    shutil.copytree(tiny_store, old)
    shutil.rmtree(old / "videos" / vid / "gt" / "canonical_points")
    result = run_episode(make_tracker("test-spy-canonical"), open_store(old), vid)
    assert "no canonical part points" in result.failure and result.failed_at == 1
    assert result.handed_out == {"keyframe_reset"}


def _digest(folder) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_an_output_over_an_input_or_over_other_files_is_refused_and_nothing_is_removed(
    tiny_store, tmp_path
):
    import shutil

    from harness.blind import score_predictions

    store = tmp_path / "data" / "s.zarr"
    shutil.copytree(tiny_store, store)
    notes = tmp_path / "notes"
    notes.mkdir()
    (notes / "mine.txt").write_text("not results")
    predictions = tmp_path / "predictions"
    (predictions / "static").mkdir(parents=True)
    (predictions / "static" / "note.txt").write_text("a prediction would be here")
    before = _digest(tmp_path)
    cfg = EvalConfig(store=str(store), methods=("static",))
    for out, words in [
        (store, "is the store"),
        (store.parent, "holds the store"),
        (store / "results", "lies inside the store"),
        (notes, "not a results folder, and --overwrite replaces only a results folder"),
    ]:
        with pytest.raises(EvaluationError, match=words):
            evaluate(cfg, out, overwrite=True)
    with pytest.raises(EvaluationError, match="is the predictions folder"):
        score_predictions(store, predictions, predictions, overwrite=True)
    assert _digest(tmp_path) == before
    evaluate(cfg, tmp_path / "res")  # a results folder may be replaced
    evaluate(dataclasses.replace(cfg, frame_stride=2), tmp_path / "res", overwrite=True)
