"""``ppfbench reproduce``'s checkpoint choice (the committed checkpoints cover every category of
both profiles, so nothing is trained unless asked) and its evaluations (README "Results")."""

from __future__ import annotations

from datasets.config import profile_config
from ppf_tracker.checkpoint import CHECKPOINT_DIR, load_checkpoint
from ppfbench.reproduce import DATASETS, METHODS, STRIDE4, checkpoint_folder, evaluation_runs
from trackers.methods import methods_in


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


def test_every_method_of_the_reproduce_groups_is_reproduced() -> None:
    from trackers.methods import METHODS as TABLE

    wanted = {"reproduce", "ablation", "stride4"}
    assert set(METHODS) == {s.name for s in TABLE if wanted & set(s.groups)}
    assert "ppf-tracker/kf-dynamic" not in METHODS  # a second name is never evaluated again


def test_the_job_runs_readme_results_evaluations() -> None:
    """Every dataset at stride 1 and 4; the ablations on PM-Videos (Table 2's) only; each run
    into its own folder."""
    from leaderboards.tables import ABLATIONS

    runs = {(r.dataset, r.frame_stride): r for r in evaluation_runs()}
    assert len(runs) == len(evaluation_runs()) == 2 * len(DATASETS)
    assert set(runs) == {(ds, s) for ds in DATASETS for s in (1, STRIDE4)}
    ablation = set(methods_in("ablation"))
    for ds in DATASETS:
        stride1, stride4 = set(runs[ds, 1].methods), set(runs[ds, STRIDE4].methods)
        assert set(methods_in("reproduce")) <= stride1
        assert (ablation <= stride1) == (ds == "pm_videos")
        assert not ablation & stride1 or ds == "pm_videos"
        assert stride4 == set(methods_in("stride4"))
        assert {"ppf-tracker", "ppf-tracker/kf-fixed", "icp"} <= stride4
        assert runs[ds, 1].folder == ds and runs[ds, STRIDE4].folder == f"{ds}_stride4"
    # every Table 2 setting is measured on PM-Videos by a reproduced method
    assert all(set(a.methods) & set(runs["pm_videos", 1].methods) for a in ABLATIONS)
