"""Real PartNet-Mobility models, any number of them: the profile's instance counts are maxima,
a single model is a test instance, and a published split list can be given."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from datasets.config import SplitPlan, profile_config
from datasets.generate import GenerationError, generate, split_notes
from datasets.splits import split_instances
from datasets.store import open_store
from ppfbench.cli import app
from tests.urdf_fixtures import write_chain_model


@pytest.fixture
def models(tmp_path):
    root = tmp_path / "partnet"
    for model in ("9001", "9002", "9003"):
        write_chain_model(root, model)
    return root


def _cfg(root, **kw):
    base = dict(
        categories=("storagefurniture",),
        partnet_root=str(root),
        train=SplitPlan(3, 1, 3),
        test=SplitPlan(2, 1, 3),
        n_points=256,
    )
    base.update(kw)
    return profile_config("quick", **base)


def test_split_keeps_a_test_instance_and_a_single_model_is_a_test_instance():
    assert split_instances("laptop", ["a"]) == {"train": [], "test": ["a"]}
    for n in range(2, 12):
        split = split_instances("laptop", [f"{i:02d}" for i in range(n)])
        assert len(split["test"]) >= 1 and len(split["train"]) >= 1
        assert len(split["test"]) + len(split["train"]) == n
    assert split_instances("laptop", []) == {"train": [], "test": []}


def test_fewer_models_than_the_profile_asks_for_are_all_used_and_said_so(models, tmp_path):
    cfg = _cfg(models, partnet_ids=("9001", "9002", "9003"))
    notes = split_notes(cfg)
    assert len(notes) == 2 and all(
        n.startswith("storagefurniture: the quick profile") for n in notes
    )
    generate(cfg, tmp_path / "three.zarr")
    store = open_store(tmp_path / "three.zarr")
    splits = store.attrs["splits"]["storagefurniture"]
    assert len(splits["test"]) == 1 and len(splits["train"]) == 2
    assert len(store.videos(split="train")) == 2 and len(store.videos(split="test")) == 1


def test_one_model_makes_a_store_of_test_videos(models, tmp_path):
    cfg = _cfg(models, partnet_ids=("9002",))
    assert any("train instances, the split has none" in n for n in split_notes(cfg))
    generate(cfg, tmp_path / "one.zarr")
    store = open_store(tmp_path / "one.zarr")
    assert [v.split for v in store.videos()] == ["test"]
    assert store.videos()[0].instance_id == "9002"


def test_a_published_split_list_is_followed(models, tmp_path):
    cfg = _cfg(models, train_ids=("9003",), test_ids=("9001", "9002"))
    generate(cfg, tmp_path / "listed.zarr")
    store = open_store(tmp_path / "listed.zarr")
    assert store.attrs["splits"]["storagefurniture"] == {
        "train": ["9003"],
        "test": ["9001", "9002"],
    }
    assert sorted(v.instance_id for v in store.videos(split="test")) == ["9001", "9002"]
    with pytest.raises(GenerationError, match="9001 is in both"):
        generate(_cfg(models, train_ids=("9001",), test_ids=("9001",)), tmp_path / "x")
    with pytest.raises(GenerationError, match="9003 of --ids is in neither"):
        generate(
            _cfg(models, partnet_ids=("9003",), train_ids=("9001",), test_ids=("9002",)),
            tmp_path / "x",
        )
    assert not (tmp_path / "x").exists()


def test_procedural_instances_can_be_picked_within_the_familys_split(tmp_path):
    from datasets.procedural import N_INSTANCES

    ids = [f"{i:04d}" for i in range(N_INSTANCES)]
    split = split_instances("laptop", ids)
    held = tuple(split["train"][-2:])  # the checkpoints' held-out validation instances
    cfg = profile_config(
        "quick", categories=("laptop",), train_ids=held, train=SplitPlan(3, 1, 3),
        test=SplitPlan(2, 1, 3), n_points=256,
    )  # fmt: skip
    generate(cfg, tmp_path / "val.zarr")
    store = open_store(tmp_path / "val.zarr")
    assert sorted(v.instance_id for v in store.videos(split="train")) == sorted(held)
    assert store.videos(split="test") == []
    with pytest.raises(GenerationError, match="is in the family's test split, not train"):
        generate(
            profile_config("quick", categories=("laptop",), train_ids=(split["test"][0],)),
            tmp_path / "x",
        )
    with pytest.raises(GenerationError, match="has no instance '9999'"):
        generate(
            profile_config("quick", categories=("laptop",), test_ids=("9999",)), tmp_path / "x"
        )
    with pytest.raises(GenerationError, match="instance ids are four digits"):
        generate(profile_config("quick", categories=("laptop",), train_ids=("50",)), tmp_path / "x")
    with pytest.raises(GenerationError, match="do not go with --urdf"):
        generate(profile_config("quick", "robotarm_videos", test_ids=("1",)), tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_fresh_instances_past_the_benchmarks_ids_are_train_instances_of_no_split(tmp_path):
    """Validation instances that no checkpoint was trained on: ids from N_INSTANCES on are drawn
    from the same family, go to the store's train split beside picked ones, and never to the
    test split."""
    from datasets.procedural import N_INSTANCES, make_object

    fresh = (f"{N_INSTANCES + 1:04d}", f"{N_INSTANCES:04d}")
    held = split_instances("drawer", [f"{i:04d}" for i in range(N_INSTANCES)])["train"][-1]
    cfg = profile_config(
        "quick", categories=("drawer",), train_ids=(*fresh, held), test_ids=(),
        train=SplitPlan(3, 1, 3), test=SplitPlan(2, 1, 3), n_points=256,
    )  # fmt: skip
    generate(cfg, tmp_path / "fresh.zarr")
    store = open_store(tmp_path / "fresh.zarr")
    assert store.attrs["splits"]["drawer"] == {"train": [held, *sorted(fresh)], "test": []}
    made = sorted(v.instance_id for v in store.videos(split="train"))
    assert made == sorted([held, *fresh])
    # a fresh instance is its own object, not a copy of a benchmark one
    shapes = {i: make_object("drawer", int(i)).params for i in (held, *fresh)}
    assert shapes[fresh[0]] != shapes[fresh[1]] != shapes[held]
    with pytest.raises(GenerationError, match="fresh instance, for --train-ids only"):
        generate(
            profile_config("quick", categories=("drawer",), test_ids=(fresh[0],)), tmp_path / "x"
        )
    assert not (tmp_path / "x").exists()


def test_the_cli_prints_what_it_did_with_fewer_models(models, tmp_path):
    out = tmp_path / "cli.zarr"
    args = ["generate", "pm-videos", "--out", str(out), "--partnet-root", str(models)]
    result = CliRunner().invoke(app, [*args, "--category", "storagefurniture", "--ids", "9001"])
    assert result.exit_code == 0, result.output
    assert "note: storagefurniture: the quick profile asks for 3 train instances" in result.output
    result = CliRunner().invoke(
        app, ["generate", "pm-videos", "--out", str(tmp_path / "y"), "--test-ids", "9001"]
    )
    assert result.exit_code == 2 and "no instance '9001'" in result.output


def test_a_category_without_a_checkpoint_names_the_train_command(models, tmp_path):
    out = tmp_path / "furniture.zarr"
    generate(_cfg(models, partnet_ids=("9001", "9002"), train=SplitPlan(0, 1, 3)), out)
    results = tmp_path / "results"
    result = CliRunner().invoke(
        app, ["evaluate", "--data", str(out), "--methods", "icp,ppf-tracker", "--out", str(results)]
    )
    assert result.exit_code == 2
    assert "no PPF-Tracker checkpoint for pm_videos/storagefurniture" in result.output
    assert f"ppfbench train --data {out} --category storagefurniture" in result.output
    assert not results.exists()  # refused before anything ran
