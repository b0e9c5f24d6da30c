"""``ppfbench reproduce``'s checkpoint choice (the committed checkpoints cover every category of
both profiles, so nothing is trained unless asked) and its evaluations (README "Results")."""

from __future__ import annotations

from pathlib import Path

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


def _readme_method_lists() -> dict[str, tuple[str, ...]]:
    """The method lists of README "Results": the PM-Videos list, CORE and S4."""
    import re
    from pathlib import Path

    text = (Path(__file__).parents[1] / "README.md").read_text(encoding="utf-8")
    pm = re.search(r"--out \$R/pm_videos --methods \\\n(.*?)\nCORE=", text, re.S)
    assert pm, "README Results lost its PM-Videos evaluate command"
    lists = {"pm_videos": re.sub(r"\\\n\s*", "", pm.group(1)).strip().split(",")}
    for name in ("CORE", "S4"):
        found = re.search(rf"^{name}=(\S+)$", text, re.M)
        assert found, f"README Results lost {name}="
        lists[name] = found.group(1).split(",")
    return {k: tuple(v) for k, v in lists.items()}


def test_the_job_runs_the_method_lists_readme_results_shows() -> None:
    lists = _readme_method_lists()
    runs = {(r.dataset, r.frame_stride): r.methods for r in evaluation_runs()}
    assert runs["pm_videos", 1] == lists["pm_videos"]
    for ds in DATASETS:
        if ds != "pm_videos":
            assert runs[ds, 1] == lists["CORE"]
        assert runs[ds, STRIDE4] == lists["S4"]


def test_reproduce_evaluates_each_run_and_writes_stride4_first(tmp_path, monkeypatch) -> None:
    """The job's order and what each evaluation is given, with the stages' work stubbed."""
    import ppfbench.reproduce as job

    calls = []
    monkeypatch.setattr(job, "generate", lambda *a, **k: None)
    monkeypatch.setattr(job, "open_store", lambda path: path)
    monkeypatch.setattr(job, "summarise", lambda store: "")
    monkeypatch.setattr(job, "_ensure_checkpoints", lambda *a: None)
    monkeypatch.setattr(
        job, "evaluate", lambda cfg, out, **k: calls.append(("eval", cfg, out, k["hidden"]))
    )
    monkeypatch.setattr(
        job, "write_leaderboards", lambda dirs, out, **k: calls.append(("boards", dirs, out)) or []
    )
    monkeypatch.setattr(job, "record_worst_of_each", lambda results, *a: [])
    monkeypatch.setattr(job, "link_recordings", lambda boards, rec: boards / "index.md")
    job.reproduce("quick", tmp_path, tmp_path / "boards", None, 1, lambda d: None, echo=str,
                  retrain=True)  # fmt: skip
    evals = [c for c in calls if c[0] == "eval"]
    assert [(c[1].frame_stride, c[2].name) for c in evals] == [
        (r.frame_stride, r.folder) for r in evaluation_runs()
    ]
    for _, cfg, _, _ in evals:  # --retrain: every PPF-Tracker row reads the trained folder
        ppf = {m for m in cfg.methods if m.startswith("ppf-tracker")}
        assert set(cfg.method_options) == ppf
    # every run hides the same paths (so the workers keep their tracker processes): all stores,
    # the results folders and the recordings, never the checkpoints trained into the profile's
    hidden = {c[3] for c in evals}
    assert len(hidden) == 1
    (paths,) = hidden
    assert str((tmp_path / "quick" / "recordings").absolute()) in paths
    for _, cfg, out, _ in evals:
        assert cfg.store in paths and str(out.absolute().parent) in paths
    assert not any(Path(p).is_relative_to(tmp_path / "quick" / "checkpoints") for p in paths)
    boards = [c for c in calls if c[0] == "boards"]
    assert [c[2] for c in boards] == [tmp_path / "boards" / "stride4", tmp_path / "boards"]
    assert [d.name for d in boards[0][1]] == [f"{ds}_stride4" for ds in DATASETS]
    assert [d.name for d in boards[1][1]] == list(DATASETS)


def test_the_job_trains_only_where_asked_and_generates_the_train_split_only_then(tmp_path) -> None:
    from ppfbench.reproduce import checkpoint_sources, store_config

    def sources(folder, retrain):
        return set(checkpoint_sources("quick", folder, retrain).values())

    assert sources(CHECKPOINT_DIR, retrain=False) == {"there"}
    assert sources(tmp_path, retrain=False) == {"copy"}  # the committed ones, copied
    assert sources(tmp_path, retrain=True) == {"train"}
    trained = tmp_path / "pm_videos" / "laptop.pt"
    trained.parent.mkdir()
    trained.write_bytes(b"")
    assert checkpoint_sources("quick", tmp_path, False)["pm_videos", "laptop"] == "there"
    assert checkpoint_sources("quick", tmp_path, True)["pm_videos", "laptop"] == "train"
    for ds in DATASETS:
        full = profile_config("quick", ds)
        assert store_config("quick", ds, tmp_path / "none.zarr", with_train=True) == full
        cfg = store_config("quick", ds, tmp_path / "none.zarr", with_train=False)
        assert cfg.train.instances == 0 and cfg.test == full.test
        assert cfg == store_config("quick", ds, tmp_path / "not-a-store", with_train=False)


def test_a_store_without_its_train_split_has_the_same_test_videos(tmp_path) -> None:
    """Every video is seeded by (seed, category, instance, video) and a robot's test videos keep
    their indices; and a store already made with the train split is used as it is."""
    from dataclasses import replace

    from datasets.config import SplitPlan
    from datasets.generate import generate, plan_jobs
    from datasets.store import open_store
    from ppfbench.reproduce import store_config, without_train_split

    for ds, category in (("pm_videos", "laptop"), ("robotarm_videos", "panda")):
        full = replace(
            profile_config("quick", ds),
            categories=(category,),
            train=SplitPlan(1, 2, 3),
            test=SplitPlan(1, 1, 3),
        )
        part = without_train_split(full)
        jobs = {j.video_id: j for j in plan_jobs(full, tmp_path / "a")[1] if j.split == "test"}
        kept = {j.video_id: j for j in plan_jobs(part, tmp_path / "a")[1]}
        assert set(kept) == set(jobs) and {j.split for j in kept.values()} == {"test"}
        assert all(kept[v].video_index == jobs[v].video_index for v in jobs)
        generate(full, tmp_path / f"{ds}_full.zarr")
        generate(part, tmp_path / f"{ds}_test.zarr")
        a, b = open_store(tmp_path / f"{ds}_full.zarr"), open_store(tmp_path / f"{ds}_test.zarr")
        assert [v.video_id for v in b.videos()] == [v.video_id for v in a.videos("test")]
        for video in b.videos():
            assert video.checksums == a.video(video.video_id).checksums
    # a store already begun with the whole profile is resumed as it is, not refused
    from datasets.store import create_store
    from infra.config_io import to_dict

    quick = profile_config("quick", "robotarm_videos")
    attrs = {"dataset": quick.dataset, "config": to_dict(quick), "seed": 0, "splits": {}}
    create_store(tmp_path / "robot.zarr", {**attrs, "videos_planned": [], "package_version": ""})
    assert store_config("quick", "robotarm_videos", tmp_path / "robot.zarr", False) == quick
