"""``ppfbench reproduce``: the main job, stage by stage, each resuming what an interrupted run left.

Stages:
1. generate PM-Videos, ReArt-Videos and RobotArm-Videos at the profile: the test split, and the
   train split too where stage 2 trains a checkpoint on it (:func:`store_config`);
2. PPF-Tracker checkpoints: the committed ones (``ppf_tracker/checkpoints``); a missing one, or
   every one with ``--retrain``, is trained on the store's train split into
   ``DATA/PROFILE/checkpoints``;
3. evaluate on every test split (:func:`evaluation_runs`): the methods table's ``reproduce``
   rows on every dataset and its ``ablation`` rows on Table 2's dataset (PM-Videos), then its
   ``stride4`` rows on every dataset at ``--frame-stride 4``;
4. write the leaderboards (Tables 1-4 layouts, the ablation table, plots), those of the
   stride-4 runs in ``stride4/`` beside them;
5. record, for the rerun viewer, the 2 worst videos per dataset of each method a user is likely
   to inspect (the full configuration of each tracker in the methods table, PPF-Tracker first),
   and link them from the leaderboards' index.md.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from datasets.config import DATASETS, GeneratorConfig, profile_config
from datasets.generate import generate
from datasets.store import StoreError, open_store
from datasets.store_info import summarise
from harness.runner import EvalConfig, evaluate
from infra.config_io import to_dict, to_json
from leaderboards.build import link_recordings, write_leaderboards
from leaderboards.recordings import record_worst_of_each
from leaderboards.tables import TABLE_DATASETS
from leaderboards.worst_videos import inspected_methods
from ppf_tracker.checkpoint import CHECKPOINT_DIR
from trackers.methods import methods_in, option_for

WORST_PER_METHOD = 2
"""Stage 5 records this many of the worst videos of each inspected method per dataset."""
STRIDE4 = 4
"""The frame stride of the second set of tables (``reports/PROFILE/stride4``)."""


@dataclass(frozen=True)
class EvalRun:
    """One evaluation of the job: ``methods`` on ``dataset``'s test split every
    ``frame_stride``-th frame, into ``results/FOLDER``."""

    dataset: str
    methods: tuple[str, ...]
    frame_stride: int = 1

    @property
    def folder(self) -> str:
        """``DATASET``, or ``DATASET_strideS`` for a strided run."""
        suffix = "" if self.frame_stride == 1 else f"_stride{self.frame_stride}"
        return f"{self.dataset}{suffix}"


def evaluation_runs() -> tuple[EvalRun, ...]:
    """The job's evaluations, those of README "Results": at stride 1 the ``reproduce`` rows on
    every dataset, with the ``ablation`` rows on Table 2's dataset only (Table 2 is a PM-Videos
    table); then the ``stride4`` rows on every dataset at stride :data:`STRIDE4`."""
    ablated = TABLE_DATASETS["table2"]
    stride1 = tuple(
        EvalRun(
            ds, methods_in("reproduce", "ablation") if ds == ablated else methods_in("reproduce")
        )
        for ds in DATASETS
    )
    return stride1 + tuple(EvalRun(ds, methods_in("stride4"), STRIDE4) for ds in DATASETS)


METHODS = tuple(dict.fromkeys(m for run in evaluation_runs() for m in run.methods))
"""Every method the job evaluates, in table order of first appearance."""


def _categories(profile: str, dataset: str) -> tuple[str, ...]:
    return profile_config(profile, dataset).categories


def checkpoint_folder(profile: str, data: Path, retrain: bool) -> Path:
    """Where the evaluation reads checkpoints: the committed folder when it has every category
    of the profile and ``retrain`` is off, else ``DATA/PROFILE/checkpoints``."""
    complete = all(
        (CHECKPOINT_DIR / ds / f"{c}.pt").is_file()
        for ds in DATASETS
        for c in _categories(profile, ds)
    )
    return (
        CHECKPOINT_DIR if complete and not retrain else (data / profile / "checkpoints").resolve()
    )


def checkpoint_sources(profile: str, folder: Path, retrain: bool) -> dict[tuple[str, str], str]:
    """Per (dataset, category), where stage 2 gets the checkpoint in ``folder``: ``"there"`` (the
    committed folder, or one already trained into ``folder``), ``"copy"`` (of the committed one)
    or ``"train"`` (on the store's train split)."""
    sources = {}
    for ds in DATASETS:
        for category in _categories(profile, ds):
            target = folder / ds / f"{category}.pt"
            if folder == CHECKPOINT_DIR or (target.is_file() and not retrain):
                sources[ds, category] = "there"
            elif (CHECKPOINT_DIR / ds / f"{category}.pt").is_file() and not retrain:
                sources[ds, category] = "copy"
            else:
                sources[ds, category] = "train"
    return sources


def store_config(profile: str, dataset: str, store: Path, with_train: bool) -> GeneratorConfig:
    """The configuration of the job's store of ``dataset``: the profile's, or, where no checkpoint
    is trained on it (``with_train`` false) and the store on disk is not already the profile's,
    the profile's without its train split. The test videos are the same either way (every video
    is seeded by (store seed, category, instance, video), and a robot's test videos keep their
    indices after its train videos), and the train split is most of a profile's frames (two
    thirds of PM-Videos', four fifths of ReArt-Videos')."""
    full = profile_config(profile, dataset)
    if with_train or _recorded_config(store) == to_json(to_dict(full)):
        return full
    return without_train_split(full)


def without_train_split(cfg: GeneratorConfig) -> GeneratorConfig:
    """``cfg`` without its train split's videos (its videos per instance kept, on which the
    indices of a robot's test videos depend)."""
    return replace(cfg, train=replace(cfg.train, instances=0))


def _recorded_config(store: Path) -> str | None:
    """The configuration a store on disk was made with, as JSON; None where there is no store."""
    try:
        attrs = open_store(store, require_complete=False, check_videos=False).attrs
    except StoreError:
        return None
    return to_json(attrs["config"])


def reproduce(
    profile: str,
    data: Path,
    boards: Path,
    executor,
    workers: int,
    progress: Callable[[str], Callable],
    echo: Callable[[str], None] = print,
    overwrite: bool = False,
    retrain: bool = False,
    train_progress: Callable[[str], Callable[[int, int, float], None]] | None = None,
) -> None:
    """Run every stage; ``progress(desc)`` wraps an iterator of finished jobs."""
    t0 = time.perf_counter()
    root = data / profile
    stores = {ds: root / f"{ds}.zarr" for ds in DATASETS}
    runs = evaluation_runs()
    stages = 5

    def stage(i: int, text: str) -> None:
        echo(f"[{i}/{stages}] {text}  (elapsed {time.perf_counter() - t0:.0f} s)")

    folder = checkpoint_folder(profile, data, retrain)
    sources = checkpoint_sources(profile, folder, retrain)
    (root / "results").mkdir(parents=True, exist_ok=True)
    for ds, store in stores.items():
        trained = any(sources[ds, c] == "train" for c in _categories(profile, ds))
        cfg = store_config(profile, ds, store, trained)
        splits = "train and test splits" if cfg.train.instances else "test split"
        stage(1, f"generate {ds} ({profile}, {splits}) -> {store}")
        generate(
            cfg,
            store,
            overwrite=overwrite,
            executor=executor,
            progress=progress(f"generate {ds}"),
            render_threads=1 if executor is not None else 0,
        )
        echo(summarise(open_store(store)))

    stage(2, f"PPF-Tracker checkpoints <- {folder}")
    _ensure_checkpoints(profile, stores, folder, sources, echo, train_progress)

    options = {} if folder == CHECKPOINT_DIR else option_for(METHODS, "checkpoints", str(folder))
    # Every run hides all the stores, results folders and recordings (their ground-truth boxes)
    # from the trackers, so that a worker keeps one process per method for all of them
    # (harness.runner.evaluate's ``hidden``); the checkpoints stay in view.
    recordings = root / "recordings"
    hidden = (
        *(str(s.resolve()) for s in stores.values()),
        str((root / "results").absolute()),
        str(recordings.absolute()),
    )
    for run in runs:
        stride = f" (frame stride {run.frame_stride})" if run.frame_stride > 1 else ""
        target = root / "results" / run.folder
        what = f"{len(run.methods)} methods on the {run.dataset} test split{stride}"
        stage(3, f"evaluate {what} -> {target}")
        evaluate(
            EvalConfig(
                store=str(stores[run.dataset].resolve()),
                methods=run.methods,
                frame_stride=run.frame_stride,
                method_options={m: o for m, o in options.items() if m in run.methods},
            ),
            target,
            overwrite=overwrite,
            executor=executor,
            progress=progress(f"evaluate {run.folder}"),
            workers=workers,
            hidden=hidden,
        )
    results = {r.dataset: root / "results" / r.folder for r in runs if r.frame_stride == 1}
    strided = [root / "results" / r.folder for r in runs if r.frame_stride > 1]
    stage(4, f"leaderboards -> {boards} (stride {STRIDE4}: {boards / 'stride4'})")
    # stride 4 first: the index of the stride-1 leaderboards links it
    for path in write_leaderboards(strided, boards / "stride4", executor=executor):
        echo(f"  {path}")
    for path in write_leaderboards(list(results.values()), boards, executor=executor):
        echo(f"  {path}")
    inspected = inspected_methods()
    stage(
        5,
        f"rerun recordings of the {WORST_PER_METHOD} worst videos of each of "
        f"{', '.join(inspected)} per dataset -> {recordings}, linked from {boards / 'index.md'}",
    )
    recorded = []
    for ds in DATASETS:
        for path in record_worst_of_each(results[ds], recordings / ds, WORST_PER_METHOD, inspected):
            echo(f"  {path}")
            recorded.append(path)
    echo(f"  {link_recordings(boards, recorded)}")
    echo(f"done in {time.perf_counter() - t0:.0f} s")


def _ensure_checkpoints(profile, stores, folder, sources, echo, train_progress) -> None:
    """Fill ``folder`` with a checkpoint per (dataset, category), as :func:`checkpoint_sources`
    says: committed ones are copied, the others trained on the profile's store."""
    from ppf_tracker.training import TrainConfig, train_category

    for ds, store_path in stores.items():
        for category in _categories(profile, ds):
            target = folder / ds / f"{category}.pt"
            source = sources[ds, category]
            if source == "there":
                echo(f"  {ds}/{category}: {target}")
                continue
            if source == "copy":
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(CHECKPOINT_DIR / ds / f"{category}.pt", target)
                echo(f"  {ds}/{category}: copied the committed checkpoint")
                continue
            echo(f"  {ds}/{category}: training on {store_path} (train split)")
            progress = train_progress(f"train {ds}/{category}") if train_progress else None
            entry = train_category(
                open_store(store_path), category, target, TrainConfig(), progress
            )
            echo(f"  {ds}/{category}: {entry['steps']} steps in {entry['train_seconds']:.0f} s")
