"""PartNet-Mobility's real layout: empty base link, fixed joints with rpy, several visuals per
link, visual origins that undo joint origins, the dataset's semantics labels mapped to our part
names; and the whole workflow (generate, train, evaluate, leaderboard) on such models."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from datasets.config import profile_config
from datasets.generate import generation_notes
from datasets.part_names import PART_NAME_TABLE, name_parts
from datasets.partnet_loader import ArticulatedObject, load_partnet
from datasets.partnet_writer import write_partnet_dir
from datasets.procedural import make_object
from datasets.store import open_store
from geometry.joints import joint_motion
from geometry.rigid import apply, invert, make_pose
from harness.episode import EpisodeResult
from harness.scoring import score_episode
from leaderboards.recordings import record_video, verify_recording
from ppfbench.cli import app
from tests.partnet_fixtures import REAL_LABELS, write_real_layout
from tests.urdf_fixtures import write_slider_plus_model


def _rest_world(obj: ArticulatedObject) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per part name: its rest-state vertices in the root frame, and its joint axis there."""
    pose = {0: make_pose()}
    axis = {0: np.zeros(3)}
    for j in obj.joints:
        pose[j.child] = (
            pose[j.parent] @ j.parent_from_joint @ joint_motion(j.type, j.axis, np.zeros(3), j.rest)
        )
        axis[j.child] = (pose[j.parent] @ j.parent_from_joint)[:3, :3] @ j.axis
    return {p.name: (apply(pose[i], p.mesh.vertices), axis[i]) for i, p in enumerate(obj.parts)}


@pytest.mark.parametrize("category", sorted(REAL_LABELS))
@pytest.mark.parametrize("reverse", [False, True])
def test_a_real_layout_model_loads_as_the_procedural_one(tmp_path, category, reverse):
    spec = make_object(category, 3)
    labels, model_cat = REAL_LABELS[category]
    real_dir = write_real_layout(spec, tmp_path / "real", labels, model_cat, reverse)
    real = load_partnet(real_dir, category)
    ours = load_partnet(write_partnet_dir(spec, tmp_path / "ours"))
    assert sorted(real.part_names) == sorted(ours.part_names) and real.unknown_labels == ()
    got, want = _rest_world(real), _rest_world(ours)
    for name, (vertices, axis) in want.items():
        np.testing.assert_allclose(got[name][0].min(0), vertices.min(0), atol=1e-9)
        np.testing.assert_allclose(got[name][0].max(0), vertices.max(0), atol=1e-9)
        np.testing.assert_allclose(got[name][1], axis, atol=1e-9)


def test_label_rules_order_shared_labels_and_report_unknown_ones():
    centroids = np.array([[0, 0, 0.1], [0.1, 0, 0.2], [-0.1, 0, 0.9], [0, 0, 0.5]])
    names, unknown = name_parts(
        "drawer", ["furniture_body", "drawer", "drawer", "drawer"], centroids
    )
    assert names == ["body", "drawer_2", "drawer_0", "drawer_1"] and unknown == []
    names, unknown = name_parts("eyeglasses", ["glasses_body", "leg", "leg", None], centroids)
    assert names == ["frame", "right_temple", "left_temple", None]
    names, unknown = name_parts("laptop", ["base_body", "keyboard"], centroids[:2])
    assert names == ["base", None] and unknown == ["keyboard"]
    names, unknown = name_parts("toaster", ["body", "lever"], centroids[:2])
    assert names == [None, None] and unknown == []  # a category the table does not cover
    for rules in PART_NAME_TABLE.values():  # no label in two rules of one category
        labels = [label for rule in rules for label in rule.labels]
        assert len(labels) == len(set(labels))


def test_labels_the_table_does_not_know_are_listed_in_one_sentence(tmp_path):
    spec = make_object("laptop", 1)
    write_real_layout(spec, tmp_path / "m1", {"base": "keyboard_base", "lid": "screen"}, "Laptop")
    obj = load_partnet(tmp_path / "m1")
    assert obj.part_names == ["keyboard_base", "lid"] and obj.unknown_labels == ("keyboard_base",)
    cfg = profile_config(
        "quick", categories=("laptop",), partnet_root=str(tmp_path), partnet_ids=("m1",)
    )
    notes = [n for n in generation_notes(cfg) if "part-name table" in n]
    assert notes == [
        "laptop: semantics labels the part-name table (docs/PROTOCOL.md) does not know: "
        "keyboard_base (m1); those parts keep them as names"
    ]


def run(*args: str) -> str:
    """Run one ppfbench command; it must succeed. Returns what it printed."""
    result = CliRunner().invoke(app, list(args))
    assert result.exit_code == 0, result.output
    return result.output


def test_the_readme_workflow_on_real_layout_models(tmp_path):
    """PartNet-Mobility directory -> generate -> evaluate (committed checkpoint) -> train ->
    evaluate (the new checkpoint) -> leaderboard, as README "Real PartNet-Mobility models"."""
    labels, model_cat = REAL_LABELS["laptop"]
    root = tmp_path / "partnet-mobility"
    for i, model in enumerate(("10211", "10356", "11242")):
        write_real_layout(make_object("laptop", i), root / model, labels, model_cat)

    store = str(tmp_path / "pm_real.zarr")
    said = run(
        "generate", "pm-videos", "--out", store, "--partnet-root", str(root),
        "--category", "laptop", "--ids", "10211,10356,11242", "--workers", "1",
    )  # fmt: skip
    assert "note: laptop: the quick profile asks for 3 train instances" in said
    results = str(tmp_path / "results")
    run("evaluate", "--data", store, "--methods", "ppf-tracker,icp", "--out", results)
    ckpt = tmp_path / "ckpts" / "pm_videos" / "laptop.pt"
    run(
        "train", "--data", store, "--category", "laptop", "--out", str(ckpt),
        "--steps", "4", "--validate-every", "2", "--data-workers", "1",
    )  # fmt: skip
    retrained = str(tmp_path / "results_retrained")
    run(
        "evaluate", "--data", store, "--methods", "ppf-tracker", "--out", retrained,
        "--checkpoints", str(ckpt.parent.parent),
    )  # fmt: skip
    boards = tmp_path / "boards"
    run("leaderboard", results, "--out", str(boards))
    table = (boards / "table1.md").read_text()
    assert "ppf-tracker" in table and "icp" in table


def test_a_part_that_slides_and_turns_is_generated_tracked_and_scored_on_both(tmp_path):
    """A slider+ drawer: generate, train, evaluate (icp and PPF-Tracker); both of its joints
    get an error, and known answers score as they should."""
    root = tmp_path / "partnet-mobility"
    for model in ("9001", "9002"):
        write_slider_plus_model(root, model)

    store_path = str(tmp_path / "s.zarr")
    run(
        "generate", "pm-videos", "--out", store_path, "--partnet-root", str(root),
        "--category", "storagefurniture", "--ids", "9001,9002", "--workers", "1",
    )  # fmt: skip
    ckpt = tmp_path / "ckpts" / "pm_videos" / "storagefurniture.pt"
    run(
        "train", "--data", store_path, "--category", "storagefurniture", "--out", str(ckpt),
        "--steps", "2", "--validate-every", "2", "--data-workers", "1",
    )  # fmt: skip
    results = tmp_path / "results"
    run(
        "evaluate", "--data", store_path, "--methods", "ppf-tracker,icp", "--out", str(results),
        "--checkpoints", str(ckpt.parent.parent), "--workers", "1",
    )  # fmt: skip
    summary = pd.read_csv(results / "summary.csv").set_index(["method", "part_name"])
    for method in ("ppf-tracker", "icp"):
        drawer = summary.loc[(method, "drawer")]
        assert (drawer["joint_unit"], drawer["joint2_unit"]) == ("m", "deg")
        assert np.isfinite(drawer["joint_err"]) and np.isfinite(drawer["joint2_err"])
        assert np.isnan(summary.loc[(method, "door"), "joint2_err"])
    # the failure recording draws both of the drawer's axes and passes `rerun rrd verify`
    (video,) = pd.read_parquet(results / "per_frame.parquet")["video"].unique()
    verify_recording(record_video(results, "icp", video, tmp_path / "recordings"))

    # Known answers: the ground truth scores zero; the drawer moved 1 cm along its slide (in
    # the body's frame) scores 0.01 m on the slide and nothing on the turn.
    store = open_store(store_path)
    (video,) = [v for v in store.video_ids if store.video(v).split == "test"]
    meta = store.video(video)
    slide = meta.joints[1]
    gt = store.read(video, "gt/poses")
    moved = gt.copy()
    push = np.eye(4)
    push[:3, 3] = 0.01 * np.asarray(slide.axis_direction)
    moved[:, 2] = gt[:, 0] @ push @ invert(gt[:, 0]) @ gt[:, 2]
    extents = store.read(video, "gt/extents")
    frames = np.arange(len(gt))
    for poses, want in ((gt, 0.0), (moved, 0.01)):
        result = EpisodeResult(frames, poses, extents, np.zeros(len(gt), np.int64), init=None)
        rows = score_episode(store, video, "known", False, result)
        drawer = rows[rows["part_name"] == "drawer"]
        np.testing.assert_allclose(drawer["joint_err"], want, atol=1e-9)
        np.testing.assert_allclose(drawer["joint2_err"], 0.0, atol=1e-6)
