"""``ppfbench reproduce``'s checkpoint choice: the committed checkpoints cover every category of
both profiles, so nothing is trained unless asked."""

from __future__ import annotations

from datasets.config import profile_config
from ppf_tracker.checkpoint import CHECKPOINT_DIR, load_checkpoint
from ppfbench.reproduce import DATASETS, METHODS, checkpoint_folder


def test_committed_checkpoints_cover_both_profiles(tmp_path) -> None:
    for profile in ("quick", "paper"):
        assert checkpoint_folder(profile, tmp_path, retrain=False) == CHECKPOINT_DIR
        assert (
            checkpoint_folder(profile, tmp_path, retrain=True) == tmp_path / profile / "checkpoints"
        )
    for ds in DATASETS:
        for category in profile_config("paper", ds).categories:
            path = CHECKPOINT_DIR / ds / f"{category}.pt"
            assert path.stat().st_size < 5_000_000
            ckpt = load_checkpoint(path)
            assert (ckpt.dataset, ckpt.category) == (ds, category)


def test_every_method_of_the_reproduce_group_is_reproduced() -> None:
    from trackers.methods import METHODS as TABLE

    assert set(METHODS) == {s.name for s in TABLE if "reproduce" in s.groups}
    # every Table 2 setting is measured by a reproduced method
    from leaderboards.tables import ABLATIONS

    assert all(set(a.methods) & set(METHODS) for a in ABLATIONS)
