"""PPF-Tracker end to end on a real (tiny) store: training lowers the loss, the checkpoint
round-trips, ``ppfbench train`` writes a manifest, and every adapter runs in the harness."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import torch
from typer.testing import CliRunner

from datasets.store import open_store
from ppf_tracker.checkpoint import build_net, load_checkpoint, save_checkpoint
from ppf_tracker.targets import BinSpec
from ppf_tracker.training import (
    TrainConfig,
    category_statistics,
    load_training_data,
    loss_terms,
    make_batch,
    train,
)
from trackers.methods import methods_in, option_for

SMALL = TrainConfig(
    steps=40,
    max_minutes=2,
    batch=4,
    frames_per_video=6,
    pairs_per_part=64,
    points=256,
    source="store",
    warmup_steps=5,
)
# every honest row, and release (canonical models plus keyframe resets: the canonical rows'
# code paths); the canonical ablations add no code path of their own
PPF_METHODS = tuple(
    m
    for m in methods_in("reproduce", "ablation")
    if m.startswith("ppf-tracker") and (m == "ppf-tracker/release" or "canonical" not in m)
)


@pytest.fixture(scope="module")
def checkpoints(tiny_store, tmp_path_factory):
    """Checkpoints for both categories of the tiny store, trained for a few steps."""
    folder = tmp_path_factory.mktemp("checkpoints")
    store = open_store(tiny_store)
    for category in ("laptop", "drawer"):
        data = load_training_data(store, category, SMALL)
        save_checkpoint(train(data, SMALL), folder / "pm_videos" / f"{category}.pt")
    return folder


def _test_video_start(store, category: str):
    """A category's first test video of ``store``: its metadata, initial state and joints (the
    perturbed ``InitInfo`` axes), as a tracker's ``reset`` takes them."""
    from harness.episode import initial_state
    from ppf_tracker.kinematics import Joint

    meta = next(m for m in store.videos("test") if m.category == category)
    init = initial_state(store, meta.video_id)
    joints = [
        Joint(j.type, j.parent, j.child, init.axis_directions[i], init.axis_points[i])
        for i, j in enumerate(meta.joints)
    ]
    return meta, init, joints


def test_a_few_training_steps_lower_the_loss(tiny_store) -> None:
    store = open_store(tiny_store)
    data = load_training_data(store, "laptop", SMALL)
    assert data.part_names == ("base", "lid") and data.train and not data.validation
    mean_extents, radius = category_statistics(data.train, 2)
    bins = BinSpec(radius_m=radius)
    batch = make_batch(data.train[:4], 2, mean_extents, bins, SMALL, np.random.default_rng(9))
    weights = dict(zip(("trans", "orient", "scale", "mask"), SMALL.loss_weights, strict=True))

    def total(net) -> float:
        with torch.no_grad():
            return float(sum(weights[k] * v for k, v in loss_terms(net, *batch, bins).items()))

    torch.manual_seed(SMALL.seed)
    before = total(build_net(2, bins, SMALL.net))
    ckpt = train(data, SMALL, bins=bins)
    assert ckpt.record["steps"] == SMALL.steps
    assert total(ckpt.net) < 0.9 * before
    # Deterministic with a seed.
    again = train(data, SMALL, bins=bins)
    for a, b in zip(ckpt.net.state_dict().values(), again.net.state_dict().values(), strict=True):
        assert torch.equal(a, b)


def test_checkpoint_round_trip_and_bad_files(checkpoints, tmp_path) -> None:
    from ppf_tracker.checkpoint import CheckpointError

    ckpt = load_checkpoint(checkpoints / "pm_videos" / "laptop.pt")
    assert ckpt.category == "laptop" and ckpt.part_names == ("base", "lid")
    assert (checkpoints / "pm_videos" / "laptop.pt").stat().st_size < 5_000_000
    with pytest.raises(CheckpointError, match="no PPF-Tracker checkpoint"):
        load_checkpoint(tmp_path / "missing.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a readable"):
        load_checkpoint(tmp_path / "junk.pt")


def test_train_command_writes_checkpoint_and_manifest(tiny_store, tmp_path) -> None:
    from ppfbench.cli import app

    out = tmp_path / "pm_videos" / "laptop.pt"
    args = ["train", "--data", str(tiny_store), "--category", "laptop", "--out", str(out)]
    result = CliRunner().invoke(app, [*args, "--steps", "5", "--source", "store"])
    assert result.exit_code == 0, result.output
    manifest = json.loads((out.parent / "manifest.json").read_text())
    entry = manifest["pm_videos/laptop"]
    assert entry["steps"] == 5 and entry["command"].startswith("ppfbench")
    assert load_checkpoint(out).record["steps"] == 5
    bad = CliRunner().invoke(app, ["train", "--data", str(tiny_store), "--category", "toaster"])
    assert bad.exit_code == 2 and "no videos of 'toaster'" in bad.output
    # --loss-weights reaches the loss: with the mask's weight alone, the loss is the mask's term
    mask_only = tmp_path / "mask" / "pm_videos" / "laptop.pt"
    args[-1] = str(mask_only)
    result = CliRunner().invoke(
        app, [*args, "--steps", "1", "--source", "store", "--loss-weights", "0,0,0,1"]
    )
    assert result.exit_code == 0, result.output
    first = load_checkpoint(mask_only).record["loss_history"][0]
    assert first["loss"] == pytest.approx(first["mask"]) and first["orient"] > 0
    bad = CliRunner().invoke(app, [*args, "--loss-weights", "1,2"])
    assert bad.exit_code == 2 and "--loss-weights takes four numbers" in bad.output


def test_validate_checkpoint_refuses_another_category_s_network(tiny_store, checkpoints):
    """`ppfbench validate-checkpoint`: another category's network, a missing file, or a store
    with no held-out frames is one sentence and exit 2 (the frames it scores on are
    ``validate_checkpoints``', tested in tests/test_training_stream.py)."""
    from ppfbench.cli import app

    laptop = checkpoints / "pm_videos" / "laptop.pt"
    args = ["validate-checkpoint", "--data", str(tiny_store)]
    for extra, message in (
        (["--category", "drawer", "--checkpoints", str(laptop)], "not one for pm_videos/drawer"),
        (["--category", "laptop", "--checkpoints", "none.pt"], "no PPF-Tracker checkpoint"),
        (["--category", "laptop", "--checkpoints", str(laptop), "--source", "store"], "no held"),
        (["--category", "laptop", "--source", "cache"], "unknown --source"),
        (["--category", "toaster"], "no training videos of 'toaster'; it has drawer, laptop"),
    ):
        result = CliRunner().invoke(app, [*args, *extra])
        assert result.exit_code == 2 and message in result.output, result.output
        assert "Traceback" not in result.output


def test_every_adapter_tracks_the_test_split(tiny_store, checkpoints, tmp_path):
    from harness.runner import EvalConfig, evaluate

    cfg = EvalConfig(
        store=str(tiny_store),
        methods=PPF_METHODS,
        split="test",
        frame_stride=2,
        method_options=option_for(PPF_METHODS, "checkpoints", str(checkpoints)),
    )
    summary = evaluate(cfg, tmp_path / "results")
    failures = pd.read_csv(tmp_path / "results" / "failures.csv")
    assert failures.empty, failures.to_string()
    assert set(summary["method"]) == set(PPF_METHODS)
    assert np.isfinite(summary[["rot_err_deg", "trans_err_m"]].to_numpy()).all()
    frames = pd.read_parquet(tmp_path / "results" / "per_frame.parquet")
    assert sorted(frames["frame"].unique()) == [2, 4]


def test_missing_checkpoint_is_refused_before_any_video_and_fails_a_video_it_reaches(
    tiny_store, tmp_path
):
    from datasets.store import open_store
    from harness.episode import run_episode
    from harness.runner import EvalConfig, EvaluationError, evaluate
    from trackers.methods import make_tracker

    options = {"ppf-tracker": {"checkpoints": str(tmp_path / "none")}}
    cfg = EvalConfig(store=str(tiny_store), methods=("ppf-tracker",), method_options=options)
    with pytest.raises(EvaluationError, match="no PPF-Tracker checkpoint for pm_videos/drawer"):
        evaluate(cfg, tmp_path / "r")
    assert not (tmp_path / "r").exists()
    # a tracker that reaches a video without its checkpoint fails that video in one sentence
    store = open_store(tiny_store)
    video = store.videos(split="test")[0].video_id
    result = run_episode(
        make_tracker("ppf-tracker", checkpoints=str(tmp_path / "none")), store, video
    )
    assert result.failure is not None and "no PPF-Tracker checkpoint" in result.failure


def test_the_joint_search_runs_inside_the_tracker(tiny_store, checkpoints) -> None:
    """The opt-in re-localisation (the ``ppf-tracker/relocalise`` row) searches every child
    part of every frame with the depth image and mask the harness serves."""
    from harness.episode import run_episode
    from trackers.methods import make_tracker

    store = open_store(tiny_store)
    tracker = make_tracker("ppf-tracker", checkpoints=str(checkpoints))
    meta = store.videos("test")[0]
    assert run_episode(tracker, store, meta.video_id).failure is None
    assert all(frame["relocalise"] == 0 for frame in tracker.stage_frames)  # off by default
    tracker = make_tracker("ppf-tracker/relocalise", checkpoints=str(checkpoints))
    for meta in store.videos("test"):
        result = run_episode(tracker, store, meta.video_id)
        assert result.failure is None, result.failure
        assert len(tracker.stage_frames) == meta.n_frames - 1
        assert all(frame["relocalise"] > 0 for frame in tracker.stage_frames)


@pytest.mark.parametrize("category", ["drawer", "laptop"])  # a prismatic and a revolute joint
def test_moving_a_part_frame_moves_its_origin_and_changes_no_fit(tiny_store, checkpoints, category):
    """Re-anchoring (``TrackerConfig.reanchor_frames``) moves a part's frame origin; its model,
    its joint points and its poses move with it, so the model's fit to any cloud, every joint's
    disagreement and the joint search's placements at any poses are what they were, and the
    origin is where it was sent."""
    from geometry.rigid import apply, make_pose
    from ppf_tracker.kinematics import constraint_residuals
    from ppf_tracker.refine import geometric_residuals
    from ppf_tracker.relocalise import RelocaliseConfig, joint_placements
    from ppf_tracker.tracker import PPFTracker

    store = open_store(tiny_store)
    meta, init, joints = _test_video_start(store, category)
    tracker = PPFTracker(load_checkpoint(checkpoints / "pm_videos" / f"{category}.pt"))
    cloud = store.read(meta.video_id, "obs/points", [3])[0].astype(np.float64)
    tracker.reset(
        store.read(meta.video_id, "obs/points", [0])[0],
        meta.parts,
        init.poses,
        init.extents,
        joints,
    )
    moved: dict[int, np.ndarray] = {}  # the offsets applied so far, per part
    rng = np.random.default_rng(0)
    nudge = np.tile(np.eye(4), (len(init.poses), 1, 1))  # poses away from the initial ones
    nudge[:, :3, 3] = rng.normal(0, 0.01, (len(init.poses), 3))

    def fits() -> tuple[list[np.ndarray], list[np.ndarray]]:
        poses = nudge @ tracker._poses
        geometry = [
            geometric_residuals(poses[k], tracker._models[k], cloud, 0.05)[0]
            for k in range(len(poses))
        ]
        joints = [  # the joint search's placements, in the camera frame
            joint_placements(
                poses[j.parent],
                poses[j.child],
                j.type,
                j.axis_direction,
                j.axis_point,
                tracker._rest[j.child],
                RelocaliseConfig(),
            )
            @ make_pose(translation=-moved.get(j.child, np.zeros(3)))  # the child's origin
            for j in tracker._search_joints
        ]
        return geometry, [constraint_residuals(c, poses) for c in tracker._constraints] + joints

    before = fits()
    assert any(len(r) and np.abs(r).max() > 1e-3 for r in before[0])
    assert any(np.abs(r).max() > 1e-4 for r in before[1])  # the test can see a change
    offsets = {0: np.array([0.03, -0.02, 0.01]), 1: np.array([-0.01, 0.04, 0.02])}  # parent, child
    for k, offset in offsets.items():
        target = apply(tracker._poses[k], offset)
        tracker._shift_frame(k, offset)
        moved[k] = offset
        np.testing.assert_allclose(tracker._poses[k][:3, 3], target, atol=1e-12)
    after = fits()
    for a, b in zip(before[0] + before[1], after[0] + after[1], strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_part_frames_move_once_to_the_median_of_their_centre_votes(tiny_store, checkpoints):
    """With ``reanchor_frames`` N, every part voted in at least half of the first N tracked
    frames has its frame moved once, at frame N, to the median of its centre votes (each in
    the part's refined frame of its frame); no move before or after."""
    import dataclasses

    from baselines.ppf import PpfTracker
    from harness.episode import run_episode
    from ppf_tracker.tracker import PPFTracker

    moves = []
    real = PPFTracker._shift_frame

    def spy(self, k, offset):
        expected = np.median(np.stack(self._vote_offsets[k]), axis=0)
        moves.append((self._frame, k, len(self._vote_offsets[k]), offset, expected))
        real(self, k, offset)

    store = open_store(tiny_store)
    meta = store.videos("test")[0]
    tracker = PpfTracker(checkpoints=str(checkpoints))
    tracker.config = dataclasses.replace(tracker.config, reanchor_frames=3)
    PPFTracker._shift_frame = spy
    try:
        assert run_episode(tracker, store, meta.video_id).failure is None
    finally:
        PPFTracker._shift_frame = real
    assert moves and {frame for frame, *_ in moves} == {3}
    assert len({k for _, k, *_ in moves}) == len(moves)  # each part once
    for _, _, n_votes, offset, expected in moves:
        assert n_votes >= 2
        np.testing.assert_array_equal(offset, expected)
        assert np.linalg.norm(offset) > 0


@pytest.mark.parametrize("mode", ["off", "first", "every"])
def test_the_root_is_levelled_on_the_floor_it_stands_on(tiny_store, checkpoints, mode):
    """``level_root``: the root's tilt is taken from the support plane (its up axis along the
    plane's normal; the turn about the vertical and the position stay as given), at frame 0
    (``first``, ``every``) and on the previous estimate of every frame (``every``); ``off``
    keeps the given pose."""
    import dataclasses

    from ppf_tracker.lie import so3_exp
    from ppf_tracker.settings import TrackerConfig
    from ppf_tracker.tracker import PPFTracker

    store = open_store(tiny_store)
    meta, init, joints = _test_video_start(store, "laptop")
    ups = store.read(meta.video_id, "gt/poses", [0, 1])[:, 0, :3, 2]  # the root's true up axis

    def with_floor(t: int) -> np.ndarray:
        """Frame t's cloud and 1500 points of a floor through its lowest point, normal ``up``."""
        up = ups[t]
        cloud = store.read(meta.video_id, "obs/points", [t])[0].astype(np.float64)
        u = np.cross(up, [1.0, 0, 0])
        u /= np.linalg.norm(u)
        grid = np.random.default_rng(t).uniform(-0.4, 0.4, (1500, 2)) @ np.stack(
            [u, np.cross(up, u)]
        )
        return np.vstack([cloud, grid + cloud[np.argmin(cloud @ up)]])

    def tilt_deg(pose: np.ndarray, t: int = 0) -> float:
        return float(np.degrees(np.arccos(np.clip(pose[:3, 2] @ ups[t], -1, 1))))

    given = init.poses.copy()
    given[0, :3, :3] = given[0, :3, :3] @ so3_exp(np.array([0.05, 0.0, 0.0]))  # 2.9 deg more
    cfg = dataclasses.replace(TrackerConfig(), level_root=mode)
    tracker = PPFTracker(load_checkpoint(checkpoints / "pm_videos" / "laptop.pt"), cfg)
    tracker.reset(with_floor(0), meta.parts, given, init.extents, joints)
    if mode == "off":
        np.testing.assert_array_equal(tracker._poses, given)
    else:
        assert tilt_deg(tracker._poses[0]) < 0.5 < 2.0 < tilt_deg(given[0])
        np.testing.assert_array_equal(tracker._poses[0][:3, 3], given[0, :3, 3])
        turn = given[0, :3, :3].T @ tracker._poses[0][:3, :3]  # the least rotation: none about z
        assert abs(turn[0, 1] - turn[1, 0]) < 1e-3
        np.testing.assert_array_equal(tracker._poses[1:], given[1:])  # the root only
    # a frame that starts tilted: levelled before it is tracked only with ``every``
    tracker._poses[0][:3, :3] = tracker._poses[0][:3, :3] @ so3_exp(np.array([0.0, 0.05, 0.0]))
    tilted = tilt_deg(tracker._poses[0], 1)
    starts = []
    real = PPFTracker._encode

    def spy(self, points):  # the network runs after the support's stage
        starts.append(tilt_deg(self._poses[0], 1))
        return real(self, points)

    PPFTracker._encode = spy
    try:
        tracker.step(with_floor(1))
    finally:
        PPFTracker._encode = real
    assert starts == [tilted] if mode != "every" else starts[0] < 0.5 < 2.0 < tilted


def test_a_plane_too_weak_to_drop_can_still_level_the_root(tiny_store, checkpoints):
    """The support's points are dropped only where the plane holds half of the points outside
    the part boxes (``remove_min_share``); levelling asks for less (``level_min_share``)."""
    import dataclasses

    from harness.episode import initial_state
    from ppf_tracker.settings import TrackerConfig
    from ppf_tracker.tracker import PPFTracker

    store = open_store(tiny_store)
    meta = next(m for m in store.videos("test") if m.category == "laptop")
    init = initial_state(store, meta.video_id)
    up = store.read(meta.video_id, "gt/poses", [0])[0, 0, :3, 2]
    cloud = store.read(meta.video_id, "obs/points", [0])[0].astype(np.float64)
    u = np.cross(up, [1.0, 0, 0])
    u /= np.linalg.norm(u)
    rng = np.random.default_rng(0)
    lowest = cloud[np.argmin(cloud @ up)]
    floor = rng.uniform(-0.4, 0.4, (1500, 2)) @ np.stack([u, np.cross(up, u)]) + lowest
    clutter = rng.uniform(-0.1, 0.1, (2000, 3)) + lowest + 0.3 * up + 0.6 * u  # off the plane
    weak = np.vstack([cloud, floor, clutter])  # the floor: under half of the outside points
    strong = np.vstack([cloud, floor])
    for level_root in ("off", "every"):
        cfg = dataclasses.replace(TrackerConfig(), remove_support=True, level_root=level_root)
        tracker = PPFTracker(load_checkpoint(checkpoints / "pm_videos" / "laptop.pt"), cfg)
        tracker._poses, tracker._extents, tracker._root = init.poses.copy(), init.extents, 0
        support = tracker._support(weak)
        if level_root == "off":
            assert support is None
        else:
            assert 0.3 <= support.outside_share < 0.5
        assert len(tracker._without_support(weak, support)) == len(weak)  # nothing dropped
        support = tracker._support(strong)
        assert support.outside_share >= 0.5
        kept = tracker._without_support(strong, support)
        assert len(strong) - len(kept) >= 0.95 * len(floor)  # the floor is dropped


@pytest.mark.parametrize("distance", ["surface", "points"])
def test_the_keyframe_energy_uses_the_spacing_of_the_model_it_meets(
    tiny_store, checkpoints, distance
):
    """Every keyframe energy of a video is measured against the part's current model, with
    that model's own point spacing (``surface``; recomputed here) or none (``points``): the
    spacing kept per model follows every model change (fusion at each keyframe)."""
    import ppf_tracker.tracker as tracker_module
    from baselines.ppf import PpfTracker
    from harness.episode import run_episode
    from ppf_tracker.keyframes import sample_spacing

    calls = []
    real = tracker_module.keyframe_energy

    def spy(predicted, observed, tree=None, spacing=None):
        expected = sample_spacing(predicted) if distance == "surface" else None
        calls.append((len(predicted), expected, spacing))
        return real(predicted, observed, tree, spacing)

    store = open_store(tiny_store)
    tracker = PpfTracker(checkpoints=str(checkpoints))
    tracker.config = tracker.config.with_keyframes(distance=distance)
    tracker_module.keyframe_energy = spy
    try:
        for meta in store.videos("test"):
            assert run_episode(tracker, store, meta.video_id).failure is None
    finally:
        tracker_module.keyframe_energy = real
    assert calls and len({n for n, *_ in calls}) > 1  # the models grew
    for _, expected, spacing in calls:
        if expected is None:
            assert spacing is None
        else:
            np.testing.assert_array_equal(spacing, expected)


def test_the_dynamic_rule_keeps_each_keyframe_for_its_least_interval(tiny_store, checkpoints):
    """``KeyframeConfig.min_interval_s``: no two keyframes of a part under the dynamic rule
    closer in time than that, where the paper's rule (0) takes some that close; the timestamps
    are the store's."""
    from baselines.ppf import PpfTracker
    from harness.episode import run_episode

    store = open_store(tiny_store)
    gaps = {}
    for least in (0.0, 0.25):
        tracker = PpfTracker(checkpoints=str(checkpoints))
        tracker.config = tracker.config.with_keyframes(min_interval_s=least)
        gaps[least] = []
        for meta in store.videos("test"):
            assert run_episode(tracker, store, meta.video_id).failure is None
            stamps = store.read(meta.video_id, "obs/timestamps")
            for k, log in enumerate(tracker._tracker.keyframe_log):
                if k not in tracker._tracker._sliding:  # a drawer takes every frame
                    gaps[least] += list(np.diff(stamps[log]))
    assert gaps[0.0] and min(gaps[0.0]) < 0.25
    assert gaps[0.25] and min(gaps[0.25]) >= 0.25 - 1e-6


@pytest.mark.parametrize(
    ("steady", "joint_m", "taken"),
    [(True, np.inf, True), (False, np.inf, False), (True, 0.01, False)],
)
def test_a_part_whose_vote_disagrees_the_same_way_for_frames_takes_the_vote(
    tiny_store, checkpoints, monkeypatch, steady, joint_m, taken
):
    """``takeover_deg``: part 0's votes are turned 40 degrees from the tracker's estimate, the
    same way every frame (steady) or about a new axis every frame. A steady disagreement makes
    the part take its vote at exactly the ``takeover_frames``-th frame (pose and keyframe);
    an unsteady one never does, nor a steady one that breaks the part's joints by more than
    ``takeover_joint_m`` (a 40-degree turn of the root breaks them)."""
    import dataclasses

    from scipy.spatial.transform import Rotation

    from baselines.ppf import PpfTracker
    from harness.episode import run_episode
    from ppf_tracker.tracker import PPFTracker

    real_vote, real_take = PPFTracker._vote, PPFTracker._take_over
    seen = []

    def turned_vote(self, k, *args):
        vote = real_vote(self, k, *args)
        if k != 0:
            return vote
        axis = [0.0, 0.0, 1.0] if steady else np.eye(3)[self._frame % 3]
        turn = np.eye(4)
        turn[:3, :3] = Rotation.from_rotvec(np.deg2rad(40) * np.asarray(axis)).as_matrix()
        centre = self._poses[0][:3, 3]
        turn[:3, 3] = centre - turn[:3, :3] @ centre  # about the part's centre
        return turn @ self._poses[0]

    def spy(self, votes, *args):
        before = len(self.takeover_log)
        real_take(self, votes, *args)
        for frame, k in self.takeover_log[before:]:
            at_vote = np.allclose(self._poses[k], votes[k])
            seen.append((frame, k, at_vote, np.allclose(self._keyframes[k], votes[k])))

    store = open_store(tiny_store)
    meta = store.videos("test")[0]
    tracker = PpfTracker(checkpoints=str(checkpoints))
    tracker.config = dataclasses.replace(
        tracker.config, takeover_deg=15.0, takeover_frames=3, takeover_joint_m=joint_m
    )
    monkeypatch.setattr(PPFTracker, "_vote", turned_vote)
    monkeypatch.setattr(PPFTracker, "_take_over", spy)
    assert run_episode(tracker, store, meta.video_id).failure is None
    if not taken:
        assert seen == []
        return
    assert meta.n_frames > 4 and seen, "a steady 40-degree disagreement was never taken over"
    assert seen[0] == (3, 0, True, True)
    assert {k for _, k, *_ in seen} == {0}  # the other parts' votes are their own


def test_the_vote_sigma_is_the_networks_validation_error_where_that_is_smaller(
    tiny_store, checkpoints, tmp_path
) -> None:
    """``TrackerConfig.for_network``: read from the manifest beside the checkpoint; only ever
    tightens the vote term; a checkpoint without a recorded validation keeps the default."""
    import dataclasses
    import shutil

    from baselines.ppf import PpfTracker
    from harness.episode import run_episode
    from ppf_tracker.checkpoint import validation_rotation_deg
    from ppf_tracker.settings import TrackerConfig

    folder = tmp_path / "checkpoints"
    shutil.copytree(checkpoints, folder)
    laptop, drawer = folder / "pm_videos" / "laptop.pt", folder / "pm_videos" / "drawer.pt"
    assert validation_rotation_deg(laptop) is None  # no manifest
    manifest = {"pm_videos/laptop": {"validation": {"rotation_error_deg": 1.5}}}
    (folder / "pm_videos" / "manifest.json").write_text(json.dumps(manifest))
    assert validation_rotation_deg(laptop) == 1.5
    assert validation_rotation_deg(drawer) is None  # no entry

    default = TrackerConfig()
    assert default.refine.vote_sigma_deg == 3.0
    assert default.for_network(1.5).refine.vote_sigma_deg == 1.5
    assert default.for_network(4.0) == default.for_network(None) == default
    off = dataclasses.replace(default, vote_sigma_from_validation=False)
    assert off.for_network(1.5) == off

    store = open_store(tiny_store)
    for category, sigma in (("laptop", 1.5), ("drawer", 3.0)):
        video = store.videos("test", category)[0].video_id
        tracker = PpfTracker(checkpoints=str(folder))
        run_episode(tracker, store, video, frame_stride=4)
        assert tracker._tracker.cfg.refine.vote_sigma_deg == sigma


def test_the_motion_prior_holds_the_root_and_leaves_the_children(tiny_store, checkpoints):
    """``root_motion_*`` weighs the root's motion by its sigmas times the frames' time step;
    the children get no motion prior (they move with their joints as well)."""
    from ppf_tracker.refine import sigma_weights
    from ppf_tracker.tracker import PPFTracker

    store = open_store(tiny_store)
    meta, init, joints = _test_video_start(store, "laptop")
    tracker = PPFTracker(load_checkpoint(checkpoints / "pm_videos" / "laptop.pt"))
    points = store.read(meta.video_id, "obs/points", [0])[0]
    tracker.reset(points, meta.parts, init.poses, init.extents, joints, 0.0)
    weights = tracker._motion_weights(0.5)  # half a second after frame 0 (dt, seconds)
    refine = tracker.cfg.refine
    root = sigma_weights(refine.root_motion_deg_per_s * 0.5, refine.root_motion_m_per_s * 0.5)
    np.testing.assert_allclose(weights[0], root)
    np.testing.assert_allclose(weights[1], np.zeros(6))


def test_the_correspondence_limit_widens_with_the_time_between_tracked_frames(
    tiny_store, checkpoints, monkeypatch
):
    """``correspondence_m_per_s``: the fixed 3 cm at every frame of a 15 frames/s video, that
    speed times the interval where farther (every fourth frame tracked), in both the ICP
    registration and the refinement; off where the dataset's settings say so."""
    import dataclasses

    import ppf_tracker.tracker as tracker_module
    from ppf_tracker.settings import TrackerConfig
    from ppf_tracker.tracker import PPFTracker

    store = open_store(tiny_store)
    meta, init, joints = _test_video_start(store, "laptop")
    ckpt = load_checkpoint(checkpoints / "pm_videos" / "laptop.pt")
    points = store.read(meta.video_id, "obs/points", [0, 4])
    tracker = PPFTracker(ckpt)
    base = tracker.cfg.refine.max_correspondence_m
    tracker.reset(points[0], meta.parts, init.poses, init.extents, joints, 0.0)
    assert tracker._refine_config(1 / 15) is tracker.cfg.refine
    assert tracker._refine_config(4 / 15).max_correspondence_m == pytest.approx(0.2 * 4 / 15)
    assert 0.2 * 4 / 15 > base

    seen = {"refine": [], "align": []}
    refine, align = tracker_module.refine_poses, PPFTracker._align

    def spy_refine(*args, **kwargs):
        seen["refine"].append(args[4].max_correspondence_m)
        return refine(*args, **kwargs)

    def spy_align(self, k, pose, observed, max_corr, *rest):
        seen["align"].append(max_corr)
        return align(self, k, pose, observed, max_corr, *rest)

    monkeypatch.setattr(tracker_module, "refine_poses", spy_refine)
    monkeypatch.setattr(PPFTracker, "_align", spy_align)
    tracker.step(points[1], 4 / 15)
    assert seen["refine"] and seen["align"]
    assert seen["refine"] == pytest.approx([0.2 * 4 / 15] * len(seen["refine"]))
    assert seen["align"] == pytest.approx([0.2 * 4 / 15] * len(seen["align"]))

    off = PPFTracker(ckpt, dataclasses.replace(TrackerConfig(), correspondence_m_per_s=None))
    off.reset(points[0], meta.parts, init.poses, init.extents, joints, 0.0)
    assert off._refine_config(4 / 15) is off.cfg.refine
    assert TrackerConfig().for_dataset("reart_videos").correspondence_m_per_s is None
    assert TrackerConfig().for_dataset("robotarm_videos").correspondence_m_per_s == 0.2


def test_a_registration_that_slides_a_drawer_too_far_is_not_used(tiny_store, checkpoints) -> None:
    """``max_slide_m_per_s`` also gates the ICP registration: one that moves a drawer (a
    prismatic child) farther than the frame's reach returns its start; the root is not gated;
    there is no reach at the first tracked frame."""
    from geometry.rigid import apply
    from ppf_tracker.tracker import PPFTracker

    store = open_store(tiny_store)
    meta, init, joints = _test_video_start(store, "drawer")
    ckpt = load_checkpoint(checkpoints / "pm_videos" / "drawer.pt")
    points = store.read(meta.video_id, "obs/points", [0])
    tracker = PPFTracker(ckpt)
    tracker.reset(points[0], meta.parts, init.poses, init.extents, joints, 0.0)
    tracker._frame = 1
    assert tracker._slide_reach(1 / 15) is None
    tracker._frame = 2
    assert tracker._slide_reach(1 / 15) == pytest.approx(0.3 / 15)
    enough = tracker.cfg.min_part_points
    sliding = [j.child for j in joints if j.type == "prismatic"]
    k = max(sliding, key=lambda c: len(tracker._thin_models[c].points))
    root = next(r for r in range(len(meta.parts)) if r not in {j.child for j in joints})
    for part, gated in ((k, True), (root, False)):
        assert len(tracker._thin_models[part].points) >= enough
        observed = apply(tracker._poses[part], tracker._thin_models[part].points)
        start = tracker._poses[part].copy()
        start[:3, 3] += [0.04, 0.0, 0.0]
        free = tracker._align(part, start, observed, 0.08)
        assert np.linalg.norm(free[:3, 3] - start[:3, 3]) > 0.02
        np.testing.assert_array_equal(tracker._align(part, start, observed, 0.08, 0.1), free)
        held = tracker._align(part, start, observed, 0.08, 0.02)
        np.testing.assert_array_equal(held, start if gated else free)


def test_a_drawer_is_as_near_as_its_box_in_the_point_assignment(tiny_store, checkpoints) -> None:
    """``box_prior_sliding``: the assignment's distance of a prismatic child is the nearer of
    its posed model and its posed box; every other part keeps its model's distance, and so does
    the drawer with the setting off."""
    import dataclasses

    from scipy.spatial import cKDTree

    from geometry.boxes import box_distance
    from geometry.rigid import apply, invert
    from ppf_tracker.settings import TrackerConfig
    from ppf_tracker.tracker import PPFTracker

    store = open_store(tiny_store)
    meta, init, joints = _test_video_start(store, "drawer")
    ckpt = load_checkpoint(checkpoints / "pm_videos" / "drawer.pt")
    points = store.read(meta.video_id, "obs/points", [0])[0].astype(np.float64)
    sliding = {j.child for j in joints if j.type == "prismatic"}
    rng = np.random.default_rng(0)
    lo, hi = points.min(0) - 0.05, points.max(0) + 0.05
    probe = np.concatenate([points, rng.uniform(lo, hi, (500, 3))])
    found = {}
    for on in (True, False):
        tracker = PPFTracker(ckpt, dataclasses.replace(TrackerConfig(), box_prior_sliding=on))
        tracker.reset(points, meta.parts, init.poses, init.extents, joints, 0.0)
        found[on] = tracker._model_distance(probe)
        for k in range(len(meta.parts)):
            model = tracker._models[k].points
            near = cKDTree(model).query(apply(invert(tracker._poses[k]), probe))[0]
            box = box_distance(probe, tracker._poses[[k]], tracker._extents[[k]])[:, 0]
            want = np.minimum(near, box) if on and k in sliding else near
            np.testing.assert_allclose(found[on][:, k], want, atol=1e-9)
    k = next(iter(sliding))
    assert (found[True][:, k] < found[False][:, k] - 0.01).any()  # the box reaches farther


def test_a_drawer_takes_every_frame_as_keyframe_under_the_full_method(tiny_store, checkpoints):
    """``sliding_keyframes``: in the full method a prismatic child takes a keyframe at every
    frame it has enough points for, the cabinet keeps the dynamic rule; the ablations' rules
    (``keyframes='fixed'``, ``'none'``) are every part's."""
    from baselines.ppf import PpfTracker
    from harness.episode import run_episode
    from ppf_tracker.tracker import PPFTracker

    full = PpfTracker(checkpoints=str(checkpoints))
    assert full.config.keyframes_of(True).mode == "none"
    assert full.config.keyframes_of(False).mode == "dynamic"
    for mode in ("fixed", "none"):
        ablation = PpfTracker(keyframes=mode, checkpoints=str(checkpoints)).config
        assert ablation.keyframes_of(True).mode == ablation.keyframes_of(False).mode == mode

    store = open_store(tiny_store)
    meta = store.videos("test", category="drawer")[0]
    counts = []
    real = PPFTracker._update_keyframes

    def spy(self, observed, timestamp):
        counts.append([len(o) for o in observed])
        return real(self, observed, timestamp)

    PPFTracker._update_keyframes = spy
    try:
        assert run_episode(full, store, meta.video_id).failure is None
    finally:
        PPFTracker._update_keyframes = real
    tracker = full._tracker
    enough = tracker.cfg.min_part_points
    assert tracker._sliding
    for k in tracker._sliding:
        seen = [t + 1 for t, c in enumerate(counts) if c[k] >= enough]
        assert tracker.keyframe_log[k] == [0, *seen]
    assert max(len(tracker.keyframe_log[k]) for k in tracker._sliding) > 2
    root = int(np.flatnonzero(tracker._roots)[0])
    assert sum(c[root] >= enough for c in counts) > 2
    assert len(tracker.keyframe_log[root]) <= 2  # the cabinet: a third of a second apart


def test_a_part_without_a_model_takes_its_first_frame_with_points_as_keyframe(
    tiny_store, checkpoints
):
    """An empty model (no points of the part at frame 0) has an infinite keyframe energy, so
    under the dynamic rule alone it would never take a keyframe, nor get a model; the fixed
    rule of the ablation keeps its interval."""
    from baselines.ppf import PpfTracker
    from harness.episode import run_episode
    from ppf_tracker.refine import PartModel
    from ppf_tracker.tracker import PPFTracker

    store = open_store(tiny_store)
    meta = store.videos("test", category="laptop")[0]
    emptied = 1  # the lid
    real_reset, real_update = PPFTracker.reset, PPFTracker._update_keyframes
    counts = []

    def reset(self, *args, **kwargs):
        real_reset(self, *args, **kwargs)
        self._models[emptied] = PartModel.from_points(np.zeros((0, 3)))
        self._thin_model(emptied)
        counts.clear()

    def update(self, observed, timestamp):
        counts.append(len(observed[emptied]))
        return real_update(self, observed, timestamp)

    logs = {}
    PPFTracker.reset, PPFTracker._update_keyframes = reset, update
    try:
        for rule in ("dynamic", "fixed"):
            adapter = PpfTracker(keyframes=rule, checkpoints=str(checkpoints))
            assert run_episode(adapter, store, meta.video_id).failure is None
            logs[rule] = adapter._tracker.keyframe_log[emptied]
            assert adapter._tracker.cfg.keyframes_of(False).mode == rule
    finally:
        PPFTracker.reset, PPFTracker._update_keyframes = real_reset, real_update
    enough = adapter._tracker.cfg.min_part_points
    first = 1 + next(t for t, c in enumerate(counts) if c >= enough)
    assert logs["dynamic"][:2] == [0, first]
    interval = adapter._tracker.cfg.keyframes.interval
    assert logs["fixed"] == [0, *range(interval, len(counts) + 1, interval)]
    assert first < min(interval, len(counts))  # the dynamic rule took one the fixed did not


def test_points_of_no_part_reach_no_pair_and_no_part_s_points(tiny_store, checkpoints) -> None:
    """``segment_outliers``: a point labelled K (no part) gives no pair and none of the
    refinement's points (each full-cloud point takes its nearest subsampled point's label), and
    a tracker with the setting on tracks frames with clutter beside the object."""
    import dataclasses

    from scipy.spatial import cKDTree

    from ppf_tracker.inputs import pair_inputs
    from ppf_tracker.settings import TrackerConfig
    from ppf_tracker.tracker import PPFTracker

    store = open_store(tiny_store)
    meta, init, joints = _test_video_start(store, "laptop")
    ckpt = load_checkpoint(checkpoints / "pm_videos" / "laptop.pt")
    frames = store.read(meta.video_id, "obs/points", [0, 1, 2])
    points = frames[0].astype(np.float64)
    tracker = PPFTracker(ckpt, dataclasses.replace(TrackerConfig(), segment_outliers=True))
    tracker.reset(points, meta.parts, init.poses, init.extents, joints, 0.0)
    k_parts = len(meta.parts)
    cloud, _, _ = tracker._encode(points)
    labels = np.full(len(cloud.points), k_parts)
    labels[:60] = 0
    pairs = pair_inputs(cloud, labels, k_parts, 32, 2, np.random.default_rng(0))
    assert set(pairs.part.tolist()) == {0} and pairs.index.max() < 60
    observed = tracker._observed_parts(points, cloud, labels)
    assert all(len(observed[k]) == 0 for k in range(1, k_parts))
    _, nearest = cKDTree(cloud.points).query(observed[0])
    assert len(observed[0]) and (nearest < 60).all()

    rng = np.random.default_rng(1)
    clutter = points.mean(0) + np.array([0.0, 0.0, 0.4]) + rng.normal(0, 0.03, (400, 3))
    for t, frame in enumerate(frames[1:], start=1):
        cloud_t = np.concatenate([frame, clutter]).astype(np.float32)
        poses, extents = tracker.step(cloud_t, t / 15.0)
        assert np.isfinite(poses).all() and poses.shape == (k_parts, 4, 4)
