"""The generation driver: check the request, plan every video, fan the jobs out, finalise.

The driver writes the object directories and the store's root attributes, then hands one
:class:`~datasets.video.VideoJob` per missing video to an executor (anything with the
``concurrent.futures.Executor`` interface; ``None`` runs them in this process). Only when every
job has finished is the store marked complete, so an interrupted run leaves a store that the same
command finishes.
"""

from __future__ import annotations

import functools
import os
import tempfile
from collections.abc import Callable, Iterable
from concurrent.futures import Executor
from pathlib import Path

import zarr

from datasets.config import GeneratorConfig
from datasets.objects import family, resolve_urdf
from datasets.partnet_loader import PartNetError, load_partnet, load_urdf
from datasets.partnet_writer import write_partnet_dir
from datasets.splits import split_instances
from datasets.store import (
    SCHEMA_VERSION,
    StoreError,
    clear_partial,
    completed_videos,
    create_store,
    is_ppfbench_store,
)
from datasets.video import VideoJob, run_video_job
from datasets.video_ids import video_id
from infra.config_io import to_dict, to_json
from infra.jobs import run_jobs
from infra.lock import LockedError, exclusive
from infra.provenance import package_version
from infra.storage import Location, output_problem


class GenerationError(ValueError):
    """A generation request that cannot be carried out; the message is one sentence."""


def _instance_ids(cfg: GeneratorConfig, category: str) -> list[str]:
    if cfg.partnet_root is not None:
        return sorted({*cfg.partnet_ids, *cfg.train_ids, *cfg.test_ids})
    if cfg.urdf is not None:
        return [Path(cfg.urdf.split(":")[-1]).stem]
    return [f"{i:04d}" for i in range(family(cfg.dataset).n_instances)]


def _splits(cfg: GeneratorConfig, category: str) -> dict[str, list[str]]:
    """Instances per split: given (``train_ids``/``test_ids``) or drawn; a robot (one instance)
    is in both, its videos differ."""
    ids = _instance_ids(cfg, category)
    if cfg.urdf is not None:
        return {"train": ids, "test": ids}
    if cfg.partnet_root is not None and (cfg.train_ids or cfg.test_ids):
        return {"train": sorted(cfg.train_ids), "test": sorted(cfg.test_ids)}
    drawn = split_instances(category, ids)
    if cfg.train_ids or cfg.test_ids:  # a procedural family keeps its split: a subset of it
        given = {"train": set(cfg.train_ids), "test": set(cfg.test_ids)}
        split = {name: [i for i in drawn[name] if i in given[name]] for name in drawn}
        split["train"] += sorted(set(cfg.train_ids) - set(ids))  # fresh instances
        return split
    return drawn


def split_notes(cfg: GeneratorConfig) -> list[str]:
    """One line per split that has fewer instances than the profile's plan asks for (the plan
    is a maximum: every instance of such a split gets its videos)."""
    notes = []
    for category in cfg.categories:
        split = _splits(cfg, category)
        for name, plan in (("train", cfg.train), ("test", cfg.test)):
            have = split[name]
            if plan.instances > len(have):
                what = f"{len(have)} ({', '.join(have)}), each gets its videos" if have else "none"
                notes.append(
                    f"{category}: the {cfg.profile} profile asks for {plan.instances} {name} "
                    f"instances, the split has {what}"
                )
    return notes


def _unknown_labels(directory: Path, category: str) -> tuple[str, ...]:
    """Load one PartNet-Mobility model (raising GenerationError when it cannot be) and return
    the semantics labels the part-name table does not know; a model is loaded once per
    version of its URDF in this process, though the request is checked and its notes made more
    than once (the command line, then :func:`generate`)."""
    urdf = directory / "mobility.urdf"
    version = urdf.stat().st_mtime_ns if urdf.is_file() else -1
    try:
        return _unknown_labels_of(str(directory), category, version)
    except PartNetError as exc:
        raise GenerationError(str(exc)) from None


@functools.lru_cache(maxsize=1024)
def _unknown_labels_of(directory: str, category: str, version: int) -> tuple[str, ...]:
    return load_partnet(directory, category).unknown_labels


def label_notes(cfg: GeneratorConfig) -> list[str]:
    """With ``partnet_root``: one line per category whose models carry semantics labels the
    part-name table (:mod:`datasets.part_names`) does not know."""
    if cfg.partnet_root is None:
        return []
    category = cfg.categories[0]
    unknown: dict[str, list[str]] = {}
    for model in _instance_ids(cfg, category):
        for label in _unknown_labels(Path(cfg.partnet_root) / model, category):
            unknown.setdefault(label, []).append(model)
    if not unknown:
        return []
    listed = "; ".join(
        f"{label} ({', '.join(models)})" for label, models in sorted(unknown.items())
    )
    return [
        f"{category}: semantics labels the part-name table (docs/PROTOCOL.md) does not know: "
        f"{listed}; those parts keep them as names"
    ]


def generation_notes(cfg: GeneratorConfig) -> list[str]:
    """What a request will do that the user may not expect, one line each (printed before the
    videos are made): fewer instances than the profile asks for, unknown part labels."""
    return split_notes(cfg) + label_notes(cfg)


def _check_family_ids(cfg: GeneratorConfig, category: str) -> None:
    """``train_ids``/``test_ids`` of a procedural family name instances of that split of the
    family (its split is fixed: a checkpoint trained on its train split never sees a test
    instance), or, in ``train_ids`` only, fresh instances: ids past the benchmark's, drawn from
    the same family, in neither of its splits, so never seen by a checkpoint (validation
    instances)."""
    ids = _instance_ids(cfg, category)
    drawn = split_instances(category, ids)
    for name, given in (("train", cfg.train_ids), ("test", cfg.test_ids)):
        for instance in given:
            if not (instance.isdigit() and instance == f"{int(instance):04d}"):
                raise GenerationError(
                    f"{category} instance ids are four digits ({ids[0]}..{ids[-1]}, or from "
                    f"{len(ids):04d} on a fresh train instance), not {instance!r}"
                )
            if instance not in ids and name == "train":
                continue  # a fresh instance, in neither split of the family
            if instance not in ids:
                raise GenerationError(
                    f"{category} has no instance {instance!r} (ids {ids[0]}..{ids[-1]}; "
                    f"an id from {len(ids):04d} on is a fresh instance, for --train-ids only)"
                )
            if instance not in drawn[name]:
                other = "test" if name == "train" else "train"
                raise GenerationError(
                    f"{category} instance {instance} is in the family's {other} split, not "
                    f"{name} (a procedural family keeps its split)"
                )


def check_request(cfg: GeneratorConfig, out: str | os.PathLike | Location) -> None:
    """Everything that can be checked before anything is written.

    Raises:
        GenerationError: unknown category, bad PartNet-Mobility directory or split, a request
            that makes no video, or an output path that cannot be written.
    """
    if not cfg.categories:
        raise GenerationError("no category to generate")
    if cfg.seed < 0:  # numpy's generators take no negative seed
        raise GenerationError(f"--seed must be at least 0, not {cfg.seed}")
    if (cfg.train_ids or cfg.test_ids) and cfg.urdf is not None:
        raise GenerationError("--train-ids and --test-ids do not go with --urdf")
    if cfg.urdf is not None:
        try:
            load_urdf(
                resolve_urdf(cfg.urdf),
                cfg.categories[0],
                merge_joints=cfg.merge_joints,
                package_path=cfg.package_path,
            )
        except (PartNetError, ValueError) as exc:
            raise GenerationError(str(exc)) from None
    elif cfg.partnet_root is None:
        try:
            known = family(cfg.dataset).categories
        except ValueError as exc:
            raise GenerationError(str(exc)) from None
        unknown = [c for c in cfg.categories if c not in known]
        if unknown:
            raise GenerationError(f"unknown category {unknown[0]!r}; known: {', '.join(known)}")
        for category in cfg.categories:
            _check_family_ids(cfg, category)
    else:
        if len(cfg.categories) != 1:
            raise GenerationError("with --partnet-root give exactly one --category")
        if not _instance_ids(cfg, cfg.categories[0]):
            raise GenerationError(
                "with --partnet-root give the model ids (--ids, or --train-ids and --test-ids)"
            )
        both = sorted(set(cfg.train_ids) & set(cfg.test_ids))
        if both:
            raise GenerationError(f"model {both[0]} is in both --train-ids and --test-ids")
        if (cfg.train_ids or cfg.test_ids) and cfg.partnet_ids:
            stray = sorted(set(cfg.partnet_ids) - set(cfg.train_ids) - set(cfg.test_ids))
            if stray:
                raise GenerationError(
                    f"model {stray[0]} of --ids is in neither --train-ids nor --test-ids"
                )
        for model in _instance_ids(cfg, cfg.categories[0]):
            _unknown_labels(Path(cfg.partnet_root) / model, cfg.categories[0])
    for plan in (cfg.train, cfg.test):
        if plan.instances and plan.frames < 2:
            raise GenerationError("a video needs at least 2 frames")
    videos = sum(
        min(plan.instances, len(_splits(cfg, c)[name])) * plan.videos_per_instance
        for c in cfg.categories
        for name, plan in (("train", cfg.train), ("test", cfg.test))
    )
    if videos == 0:
        raise GenerationError("the request makes no video (no instance in either split)")
    if cfg.renderer not in ("raycast", "sapien"):
        raise GenerationError(f"unknown renderer {cfg.renderer!r}; known: raycast, sapien")
    if cfg.renderer == "sapien":
        from datasets.render.sapien_camera import vulkan_available

        ok, reason = vulkan_available()
        if not ok:
            raise GenerationError(f"the sapien renderer needs a Vulkan device: {reason}")
    loc = Location.of(out)
    if loc.is_local:  # an fsspec URL's permissions show only when it is written
        path = Path(loc.path)
        if not path.parent.is_dir():
            raise GenerationError(f"cannot write {out}: {path.parent} is not a directory")
        if not os.access(path.parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
            raise GenerationError(f"cannot write {out}: permission denied")


def plan_jobs(
    cfg: GeneratorConfig, out: str | os.PathLike | Location, render_threads: int = 0
) -> tuple[dict, list[VideoJob]]:
    """The store's split table and every video job, in a fixed order."""
    out = Location.of(out)
    config_json = to_json(cfg)
    splits, jobs = {}, []
    for category in cfg.categories:
        split = _splits(cfg, category)
        splits[category] = split
        first_index = 0  # a robot's test videos follow its train videos (other motions, views)
        for name, plan in (("train", cfg.train), ("test", cfg.test)):
            for instance in split[name][: plan.instances]:
                if cfg.urdf is not None:
                    object_dir = resolve_urdf(cfg.urdf)
                elif cfg.partnet_root is None:
                    object_dir = out / "objects" / category / instance
                else:
                    object_dir = Path(cfg.partnet_root).resolve() / instance
                for index in range(first_index, first_index + plan.videos_per_instance):
                    jobs.append(
                        VideoJob(
                            store=str(out),
                            video_id=video_id(category, instance, index),
                            category=category,
                            instance_id=instance,
                            split=name,
                            object_dir=str(object_dir),
                            video_index=index,
                            n_frames=plan.frames,
                            config_json=config_json,
                            render_threads=render_threads,
                        )
                    )
            if cfg.urdf is not None:
                first_index += plan.videos_per_instance
    return splits, jobs


def _open_for_resume(out: Location, cfg: GeneratorConfig) -> zarr.Group:
    if not (out / "zarr.json").is_file():
        raise GenerationError(
            f"{out} exists and is not a ppfbench store; choose another output folder"
        )
    root = zarr.open_group(store=out.zarr_store(), mode="r+", zarr_format=3)
    attrs = dict(root.attrs)
    if attrs.get("ppfbench_schema") != SCHEMA_VERSION or "config" not in attrs:
        raise GenerationError(
            f"{out} exists and is not a store of this ppfbench; pass --overwrite to replace it"
        )
    if to_json(attrs["config"]) != to_json(to_dict(cfg)):
        raise GenerationError(
            f"{out} exists with a different configuration; pass --overwrite to replace it"
        )
    return root


def generate(
    cfg: GeneratorConfig,
    out: str | os.PathLike,
    overwrite: bool = False,
    executor: Executor | None = None,
    progress: Callable[[Iterable, int], Iterable] | None = None,
    render_threads: int = 0,
) -> dict:
    """Generate (or finish) a store.

    Args:
        cfg: the configuration.
        out: the store's path.
        overwrite: replace an existing store; without it an existing store with the same
            configuration is resumed and one with another configuration is an error.
        executor: runs the video jobs; ``None`` runs them here, one after another.
        progress: wraps the iterator of finished jobs (e.g. a tqdm bar); gets (iterable, total).
        render_threads: ray casting threads per job (0 = all cores).

    Returns:
        ``{"planned": n, "written": n, "skipped": n}``.

    Raises:
        GenerationError: a request that cannot be carried out (nothing is written then).
    """
    out = Location.of(out)
    check_request(cfg, out)
    try:
        with exclusive(out, "generation"):
            return _generate_locked(cfg, out, overwrite, executor, progress, render_threads)
    except LockedError as exc:
        raise GenerationError(str(exc)) from None


def _generate_locked(cfg, out: Location, overwrite, executor, progress, render_threads) -> dict:
    splits, jobs = plan_jobs(cfg, out, render_threads)
    problem = output_problem(out, (), overwrite, "ppfbench store", is_ppfbench_store)
    if problem:
        raise GenerationError(problem)
    if out.exists() and overwrite:
        out.remove()
    if out.exists():
        root = _open_for_resume(out, cfg)
    else:
        root = create_store(
            out,
            {
                "dataset": cfg.dataset,
                "config": to_dict(cfg),
                "seed": cfg.seed,
                "package_version": package_version(),
                "splits": splits,
                "videos_planned": [j.video_id for j in jobs],
            },
        )
    if cfg.partnet_root is None and cfg.urdf is None:
        make_object = family(cfg.dataset).make_object
        for job in jobs:
            target = Location.of(job.object_dir)
            if not (target / "mobility.urdf").is_file():
                _write_object(make_object(job.category, int(job.instance_id)), target)
    clear_partial(out)
    done = completed_videos(out)
    todo = [j for j in jobs if j.video_id not in done]
    run_jobs(run_video_job, todo, executor, progress)
    root.attrs["complete"] = True
    return {"planned": len(jobs), "written": len(todo), "skipped": len(jobs) - len(todo)}


def _write_object(spec, target: Location) -> None:
    """Write a procedural object's PartNet-Mobility directory into the store."""
    if target.is_local:
        write_partnet_dir(spec, target.path)
        return
    with tempfile.TemporaryDirectory() as tmp:
        local = write_partnet_dir(spec, Path(tmp) / target.name)
        target.remove()
        target.fs.put(str(local), target.path, recursive=True)


__all__ = ["GenerationError", "StoreError", "generate", "plan_jobs", "check_request"]
