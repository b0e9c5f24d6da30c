"""The ``ppfbench`` command line: a thin layer over the packages.

Every user mistake (a bad path, an unknown name, an invalid store) ends in one sentence on stderr
and exit status 2; nothing is written before the request has been checked.
"""

from __future__ import annotations

import json
import math
import re
import signal
import sys
import warnings
from pathlib import Path
from typing import Annotated, Any

import typer
from typer.core import TyperCommand, TyperGroup

from infra.memory import keep_freed_memory

warnings.filterwarnings("ignore", message="Failed to find system libvulkan")


class _FlagsShownAsFlags:
    """typer 0.29's rich help prints a value type after every option, flags included
    (``--overwrite <bool>``, ``--help <bool>``); an empty metavar leaves a flag bare."""

    def get_params(self, ctx: typer.Context) -> list[Any]:
        params = super().get_params(ctx)  # type: ignore[misc]
        for param in params:
            if getattr(param, "is_flag", False) and param.metavar is None:
                param.metavar = ""
        return params


class _Command(_FlagsShownAsFlags, TyperCommand):
    pass


class _Group(_FlagsShownAsFlags, TyperGroup):
    pass


class _Typer(typer.Typer):
    """A Typer whose groups and commands show flags as flags."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(cls=_Group, **kwargs)

    def command(self, name: str | None = None, **kwargs: Any):  # type: ignore[override]
        return super().command(name, cls=kwargs.pop("cls", None) or _Command, **kwargs)


app = _Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="ppfbench: a benchmark for category-level articulated object pose tracking.",
)
generate_app = _Typer(no_args_is_help=True, help="Generate a dataset as a Zarr store.")
app.add_typer(generate_app, name="generate")
import_app = _Typer(no_args_is_help=True, help="Convert real annotated data into a store.")
app.add_typer(import_app, name="import")


def _package_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ppfbench")
    except PackageNotFoundError:
        fail("ppfbench is not installed (pip install -e .), so it has no version")


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"ppfbench {_package_version()}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option(
            "--version", is_eager=True, callback=_print_version, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    pass


def fail(message: str, code: int = 2) -> None:
    """Print one sentence and exit non-zero."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _command_line() -> str:
    """The command as the user typed it (program name without its directory), with absolute
    paths inside the working directory made relative to it (the record is committed)."""
    import shlex

    here = Path.cwd()

    def relative(arg: str) -> str:
        path = Path(arg)
        inside = path.is_absolute() and path.is_relative_to(here)
        return str(path.relative_to(here)) if inside else arg

    return shlex.join(["ppfbench", *(relative(a) for a in sys.argv[1:])])


def _absolute(where: str) -> str:
    """A local path made absolute (workers may run elsewhere); a URL as it is."""
    return where if "://" in where else str(Path(where).resolve())


def _start_executor(kind: str, workers: int, address: str | None):
    """The executor of ``--executor``/``--workers``/``--address``, or exit with a sentence."""
    from infra.executors import make_executor

    try:
        return make_executor(kind, workers, address)
    except ValueError as exc:
        fail(str(exc))
    except (ConnectionError, RuntimeError, TimeoutError) as exc:
        fail(f"cannot start the {kind} executor: {' '.join(str(exc).split())[:300]}")


def _progress(desc: str):
    from tqdm import tqdm

    def wrap(iterable, total):
        return tqdm(iterable, total=total, desc=desc, unit="video", dynamic_ncols=True)

    return wrap


def _train_progress(desc: str):
    """A tqdm bar for ``progress(step, total, loss)`` callbacks (closed at the last step)."""
    from tqdm import tqdm

    bar = None

    def update(step: int, total: int, loss: float) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=total, desc=desc, unit="step", dynamic_ncols=True)
        bar.update(step - bar.n)
        bar.set_postfix(loss=f"{loss:.3f}")
        if step >= total:
            bar.close()

    return update


_Out = Annotated[str, typer.Option(help="The store to write: a path or an fsspec URL.")]
_Profile = Annotated[str, typer.Option(help="quick or paper.")]
_Seed = Annotated[int, typer.Option(help="Store seed.")]
_Workers = Annotated[int, typer.Option(help="Worker processes (local) or CPUs (local Ray).")]
_Executor = Annotated[str, typer.Option("--executor", help="local (a process pool) or ray.")]
_Address = Annotated[
    str | None, typer.Option(help="An existing Ray cluster (with --executor ray).")
]
_Overwrite = Annotated[
    bool, typer.Option("--overwrite", help="Replace an existing store (default: resume it).")
]
_Store = Annotated[str, typer.Argument(metavar="STORE", help="The store (path or URL).")]
_Categories = Annotated[
    str | None, typer.Option(help="Comma-separated categories (default: all five).")
]


@generate_app.command("pm-videos")
def generate_pm_videos(
    out: _Out,
    profile: _Profile = "quick",
    seed: _Seed = 0,
    categories: _Categories = None,
    workers: _Workers = 2,
    executor_kind: _Executor = "local",
    address: _Address = None,
    overwrite: _Overwrite = False,
    renderer: Annotated[
        str, typer.Option(help="raycast (default) or sapien (needs Vulkan).")
    ] = "raycast",
    partnet_root: Annotated[
        Path | None, typer.Option(help="Use real PartNet-Mobility models from this directory.")
    ] = None,
    category: Annotated[
        str | None, typer.Option(help="Category of the --partnet-root models.")
    ] = None,
    ids: Annotated[
        str | None, typer.Option(help="Comma-separated model ids under --partnet-root.")
    ] = None,
    train_ids: Annotated[
        str | None,
        typer.Option(
            help="The train split's ids: models under --partnet-root (a published list), or "
            "procedural instances of the family's train split (e.g. the held-out validation "
            "instances), or fresh ones past the benchmark's ids (0050 on), in neither split."
        ),
    ] = None,
    test_ids: Annotated[
        str | None,
        typer.Option(help="The test split's ids (as --train-ids)."),
    ] = None,
) -> None:
    """Generate PM-Videos: synthetic depth videos of PartNet-Mobility-style objects."""
    overrides: dict = {"seed": seed, "renderer": renderer}
    if categories is not None:
        overrides["categories"] = _categories(categories)
    if partnet_root is None and (category is not None or ids is not None):
        fail("--category and --ids choose --partnet-root models; give --partnet-root too")
    if partnet_root is not None:
        if category is None:
            fail("with --partnet-root give --category")
        overrides["partnet_root"] = str(partnet_root.resolve())
        overrides["categories"] = (category.lower(),)
        overrides["partnet_ids"] = _names(ids)
    overrides["train_ids"] = _names(train_ids)
    overrides["test_ids"] = _names(test_ids)
    _run_generation(
        "pm_videos", profile, out, overrides, workers, executor_kind, address, overwrite
    )


def _settings(text: str) -> dict:
    """``NAME=VALUE,...`` as a dict (each value as JSON where it parses, else as text), checked
    against PPF-Tracker's settings; a bad one is one sentence and exit 2."""
    from ppf_tracker.settings import TrackerConfig

    chosen = {}
    # split at the commas that start another NAME= (a list value holds commas of its own)
    for item in filter(None, (i.strip() for i in re.split(r",(?=\s*[A-Za-z_][\w.]*=)", text))):
        name, eq, raw = item.partition("=")
        if not eq or not name.strip():
            fail(f"--settings: {item!r} is not NAME=VALUE")
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            value = raw.strip()
        if name.strip() in chosen:
            fail(f"--settings: {name.strip()} is given twice")
        chosen[name.strip()] = value
    try:
        TrackerConfig().with_settings(chosen)
    except ValueError as exc:
        fail(f"--settings: {exc}")
    return chosen


def _items(text: str | None) -> tuple[str, ...]:
    """A comma-separated list as a tuple, blanks dropped, repeats kept."""
    return tuple(i.strip() for i in (text or "").split(",") if i.strip())


def _names(text: str | None) -> tuple[str, ...]:
    """A comma-separated list as a tuple, blanks and repeats dropped (first order kept)."""
    return tuple(dict.fromkeys(_items(text)))


def _categories(text: str | None) -> tuple[str, ...]:
    """``--categories``: :func:`_names`, where a list given empty (``""``, ``","``) is one
    sentence and exit 2 instead of every category."""
    names = _names(text)
    if text is not None and not names:
        fail(f"--categories {text!r} names no category")
    return names


def _run_generation(
    dataset: str,
    profile: str,
    out: str,
    overrides: dict,
    workers: int,
    executor_kind: str,
    address: str | None,
    overwrite: bool,
) -> None:
    """Check the request, start the executor, generate, report."""
    from datasets.config import profile_config
    from datasets.generate import GenerationError, check_request, generate, generation_notes

    try:
        cfg = profile_config(profile, dataset, **overrides)
        check_request(cfg, out)  # before an executor (perhaps a Ray cluster) is started
    except (ValueError, GenerationError) as exc:
        fail(str(exc))
    for note in generation_notes(cfg):
        typer.echo(f"note: {note}", err=True)
    executor = _start_executor(executor_kind, workers, address)
    try:
        result = generate(
            cfg,
            out,
            overwrite=overwrite,
            executor=executor,
            progress=_progress(f"{dataset} {profile}"),
            render_threads=1 if executor is not None else 0,
        )
    except GenerationError as exc:
        fail(str(exc))
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)
    typer.echo(
        f"{out}: {result['written']} videos written, {result['skipped']} already there, "
        f"{result['planned']} planned"
    )


@generate_app.command("reart-videos")
def generate_reart_videos(
    out: _Out,
    profile: _Profile = "quick",
    seed: _Seed = 0,
    categories: _Categories = None,
    workers: _Workers = 2,
    executor_kind: _Executor = "local",
    address: _Address = None,
    overwrite: _Overwrite = False,
    train_ids: Annotated[
        str | None,
        typer.Option(
            help="Instances of the family's train split to make (default: the profile's), "
            "or fresh ones past the benchmark's ids (0030 on), in neither split."
        ),
    ] = None,
    test_ids: Annotated[
        str | None,
        typer.Option(help="Instances of the family's test split to make (as --train-ids)."),
    ] = None,
) -> None:
    """Generate ReArt-Videos: small objects, a consumer depth sensor's noise, a hand-held camera.

    Five families of small everyday objects at real scale on a table with clutter, seen by a
    hand-held camera through a consumer depth camera's noise model."""
    overrides: dict = {"seed": seed, "train_ids": _names(train_ids), "test_ids": _names(test_ids)}
    if categories is not None:
        overrides["categories"] = _categories(categories)
    _run_generation(
        "reart_videos", profile, out, overrides, workers, executor_kind, address, overwrite
    )


@generate_app.command("robotarm-videos")
def generate_robotarm_videos(
    out: _Out,
    profile: _Profile = "quick",
    seed: _Seed = 0,
    urdf: Annotated[
        str | None,
        typer.Option(help="Another robot's URDF (default: mani-skill's Franka Panda)."),
    ] = None,
    merge_joints: Annotated[
        str | None,
        typer.Option(
            help="With --urdf: comma-separated joints merged into their parent (e.g. fingers; "
            "the Panda's are merged by default)."
        ),
    ] = None,
    category: Annotated[str | None, typer.Option(help="Name of the robot (with --urdf).")] = None,
    package_path: Annotated[
        str | None,
        typer.Option(
            help="With --urdf: folders holding the ROS packages its package:// meshes name, "
            "separated by ':' (the URDF's own package is found without it)."
        ),
    ] = None,
    workers: _Workers = 2,
    executor_kind: _Executor = "local",
    address: _Address = None,
    overwrite: _Overwrite = False,
) -> None:
    """Generate RobotArm-Videos: a robot arm at work seen by a camera on a tripod."""
    overrides: dict = {"seed": seed}
    if urdf is not None:
        overrides["urdf"] = _absolute(urdf) if ":" not in urdf or Path(urdf).exists() else urdf
        overrides["merge_joints"] = tuple(
            j.strip() for j in (merge_joints or "").split(",") if j.strip()
        )
        overrides["categories"] = (category or Path(urdf.split(":")[-1]).stem,)
        overrides["package_path"] = tuple(
            _absolute(p) for p in (package_path or "").split(":") if p.strip()
        )
    else:
        given = [
            name
            for name, value in (
                ("--package-path", package_path),
                ("--merge-joints", merge_joints),
                ("--category", category),
            )
            if value is not None
        ]
        if given:
            fail(f"{' and '.join(given)} {'go' if len(given) > 1 else 'goes'} with --urdf")
    _run_generation(
        "robotarm_videos", profile, out, overrides, workers, executor_kind, address, overwrite
    )


@import_app.command("reart")
def import_reart_command(
    root: Annotated[
        Path, typer.Option(help="The ReArt/AKB-48 annotation root (one folder per video).")
    ],
    out: Annotated[Path, typer.Option(help="The store to write.")],
    n_points: Annotated[int, typer.Option(help="Points per frame.")] = 3072,
    seed: Annotated[int, typer.Option(help="Point sampling seed.")] = 0,
    overwrite: Annotated[
        bool, typer.Option("--overwrite", help="Replace an existing store (default: refuse).")
    ] = False,
) -> None:
    """Import real ReArt / AKB-48 style data (per-frame JSON, depth PNGs, urdf_metas.json)."""
    from datasets.import_reart import ReartImportError, import_reart

    try:
        result = import_reart(root, out, n_points=n_points, seed=seed, overwrite=overwrite)
    except (ReartImportError, ValueError) as exc:
        fail(str(exc))
    typer.echo(
        f"{out}: {len(result['videos'])} videos, {result['frames']} frames "
        f"({len(result['skipped'])} folders without annotations skipped; "
        f"{result['depth_beyond_range_px']} depth pixels beyond the store's range kept as 0)"
    )
    for video, checks in result["joint_checks"].items():
        for c in checks:
            if "axis_deviation_deg" in c:
                offset = c.get("axis_point_offset_m")
                at = "" if offset is None else f", axis point off by {offset * 100:.1f} cm"
                measured = f"axis {c['axis_deviation_deg']:.1f} deg from the links' motion{at}"
            elif c["type"] == "fixed":
                measured = "holds its links rigid"
            else:
                measured = "moved too little to check its axis"
            typer.echo(f"  {video}: {c['type']} joint {c['joint']}: {measured}")


@app.command()
def validate(
    store: _Store,
    quick: Annotated[
        bool,
        typer.Option("--quick", help="Check the layout only, not the data's checksums."),
    ] = False,
) -> None:
    """Check a store's schema, groups, shapes, dtypes and data checksums; exit 2 if not valid."""
    from datasets.store import StoreError, open_store

    try:
        s = open_store(store)
        checked = 0
        for vid in [] if quick else s.video_ids:
            s.verify_data(vid)
            checked += bool(s.video(vid).checksums)
    except StoreError as exc:
        fail(str(exc))
    data = (
        "data not read (--quick)"
        if quick
        else f"the data of {checked} videos matches its checksums"
        + (
            f", {len(s.video_ids) - checked} written without checksums"
            if checked < len(s.video_ids)
            else ""
        )
    )
    typer.echo(
        f"{store}: valid ppfbench store "
        f"(schema {s.attrs['ppfbench_schema']}, {len(s.video_ids)} videos; {data})"
    )


@app.command()
def info(store: _Store) -> None:
    """Summarise a store: state (how many videos are missing), size, contents per category.

    Per category and split: the instances with videos, videos, frames, the instances the split
    assigns (in split) and the part names. An incomplete store (an interrupted generate) is
    summarised from the videos written so far; a complete one is validated first."""
    from datasets.store import StoreError, open_store
    from datasets.store_info import summarise

    try:
        s = open_store(store, require_complete=False, check_videos=False)
        if s.attrs.get("complete"):
            s = open_store(store)  # a complete store must hold every planned video, whole
        text = summarise(s)
    except StoreError as exc:
        fail(str(exc))
    except (KeyError, TypeError, ValueError) as exc:  # a written video with damaged attributes
        fail(f"{store} cannot be summarised ({type(exc).__name__}: {exc}); run ppfbench validate")
    typer.echo(text)


@app.command()
def bench(
    out: Annotated[Path, typer.Option(help="Where to write the JSON figures.")] = Path(
        "reports/bench"
    ),
    frames: Annotated[
        int, typer.Option(help="Frames per video of every benchmark (paper: 100).")
    ] = 100,
    workers: Annotated[
        int,
        typer.Option(
            help="Worker processes of the generation benchmark (the executor comparison always "
            "runs 1 and 2 local workers and a 2-CPU Ray cluster)."
        ),
    ] = 2,
) -> None:
    """Measure this machine: generation, metrics, trackers, executors; print and write JSON.

    Generation: frames per second per dataset and category (--workers processes). Metrics: every
    error function on 100,000 frame-parts. Trackers: each method of the bench group on two
    PM-Videos test videos per category, median and p95 ms per step and peak memory, with
    PPF-Tracker's ratio to icp and its speed targets. Tracker isolation: the per-frame round trip
    and start time of a tracker in its own process, sandboxed or not. Executors: generation and
    icp evaluation throughput of the local pool (1 and 2 workers) and of a local Ray cluster
    with 2 CPUs. The figures go to OUT/bench.json. Takes several minutes (about 8 on 2 cores)."""
    from ppfbench.bench import run_bench

    if frames < 2:
        fail("--frames must be at least 2")
    if workers < 1:
        fail("--workers must be at least 1")
    run_bench(out, frames=frames, workers=workers)


@app.command()
def methods() -> None:
    """List every method by name (ours and installed plugins) with what it is.

    A dagger marks a method given privileged inputs, and names them."""
    from trackers.methods import available, description_of, make_tracker, method_spec

    for name in available():
        spec = method_spec(name)
        uses = sorted(getattr(make_tracker(name), "uses", ()))
        mark = f"† uses {', '.join(uses)}; " if uses else ""
        same = f" (the same configuration as {spec.same_as})" if spec.same_as else ""
        typer.echo(f"{name:<22} {mark}{description_of(name)}{same}")


@app.command()
def evaluate(
    data: Annotated[str, typer.Option(help="The store to evaluate on (path or URL).")],
    methods: Annotated[str, typer.Option(help="Comma-separated method names.")],
    out: Annotated[str, typer.Option(help="The results folder (path or URL).")],
    split: Annotated[str, typer.Option(help="test or train.")] = "test",
    frame_stride: Annotated[int, typer.Option(help="Evaluate every S-th frame.")] = 1,
    categories: Annotated[
        str | None,
        typer.Option(help="Comma-separated categories to evaluate (default: all of the split's)."),
    ] = None,
    workers: _Workers = 2,
    executor_kind: _Executor = "local",
    address: _Address = None,
    overwrite: Annotated[
        bool,
        typer.Option(
            "--overwrite", help="Replace an existing results folder (default: resume it)."
        ),
    ] = False,
    checkpoints: Annotated[
        str | None,
        typer.Option(help="PPF-Tracker's checkpoint folder (DATASET/CATEGORY.pt; default: ours)."),
    ] = None,
    sandbox: Annotated[
        str,
        typer.Option(
            help="auto (namespaces of their own for the trackers' processes where this machine "
            "allows it), on (refuse to run without), or off.",
        ),
    ] = "auto",
    methods_file: Annotated[
        Path | None,
        typer.Option(
            help="A TOML file of methods that live in other Python environments (README, "
            "'A method from another environment')."
        ),
    ] = None,
    settings: Annotated[
        str | None,
        typer.Option(
            help="PPF-Tracker settings for every PPF-Tracker row of the run, NAME=VALUE "
            "comma-separated (TrackerConfig fields, a group's as group.field; values as JSON: "
            "velocity=0.7,refine.joint_motion_deg_per_s=30)."
        ),
    ] = None,
) -> None:
    """Run trackers on a split's videos, each in a process of its own, and score them.

    The results folder is described in docs/RESULTS.md."""
    from harness.runner import EvalConfig, EvaluationError, check_request
    from harness.runner import evaluate as run_evaluation
    from trackers.methods import UnknownMethodError, option_for

    names = tuple(m.strip() for m in methods.split(",") if m.strip())
    if sandbox not in ("auto", "on", "off"):
        fail(f"--sandbox must be auto, on or off, not {sandbox!r}")
    try:
        options = option_for(names, "checkpoints", _absolute(checkpoints)) if checkpoints else {}
        if settings is not None:
            chosen = _settings(settings)
            taking = option_for(names, "settings", chosen)
            if not taking:
                fail(f"--settings: none of {', '.join(names)} takes PPF-Tracker settings")
            for method, option in taking.items():
                options.setdefault(method, {}).update(option)
    except UnknownMethodError as exc:
        fail(str(exc))
    external = {}
    if methods_file is not None:
        from dataclasses import asdict

        from harness.external_methods import MethodsFileError, load_methods_file

        try:
            known = load_methods_file(methods_file)
        except MethodsFileError as exc:
            fail(str(exc))
        external = {n: asdict(known[n]) for n in names if n in known}
    cfg = EvalConfig(
        store=_absolute(data),
        methods=names,
        split=split,
        frame_stride=frame_stride,
        method_options=options,
        external=external,
        categories=_categories(categories),
    )
    executor = None
    if sandbox == "auto":
        from harness.tracker_process import sandbox_available

        can, why = sandbox_available()
        if not can:
            typer.echo(f"note: the trackers run without a sandbox here ({why})", err=True)
    try:
        check_request(cfg)  # before an executor (perhaps a Ray cluster) is started
        executor = _start_executor(executor_kind, workers, address)
        summary = run_evaluation(
            cfg,
            out,
            overwrite=overwrite,
            executor=executor,
            progress=_progress("evaluate"),
            workers=workers,
            command=_command_line(),
            sandbox={"auto": None, "on": True, "off": False}[sandbox],
        )
    except (EvaluationError, ValueError) as exc:
        fail(str(exc))
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)
    cols = [
        "method",
        "category",
        "part_name",
        "rot_err_deg",
        "trans_err_m",
        "iou_3d_pct",
        "acc_5deg5cm",
        "n_failed",
        "median_ms",
    ]
    typer.echo(summary[cols].to_string(index=False, float_format=lambda x: f"{x:.3f}"))
    typer.echo(
        f"results in {out} (per_frame.parquet, summary.csv, failures.csv, run.json, "
        "config.json, videos/; see docs/RESULTS.md)"
    )


@app.command()
def train(
    data: Annotated[
        str,
        typer.Option(
            help="The store whose train split is used: its instances are drawn afresh "
            "(--source stream) or its training frames are read (--source store)."
        ),
    ],
    category: Annotated[str, typer.Option(help="The category to train, e.g. laptop.")],
    out: Annotated[
        Path | None,
        typer.Option(help="The checkpoint (default ppf_tracker/checkpoints/DATASET/CATEGORY.pt)."),
    ] = None,
    minutes: Annotated[float, typer.Option(help="Wall-clock budget of this run, minutes.")] = 10.0,
    steps: Annotated[
        int, typer.Option(help="Optimiser steps of the whole schedule (learning-rate decay).")
    ] = 3000,
    resume: Annotated[
        bool, typer.Option("--resume", help="Train on from the checkpoint at --out (if any).")
    ] = False,
    source: Annotated[
        str, typer.Option(help="stream (new frames drawn while training) or store.")
    ] = "stream",
    data_workers: Annotated[
        int, typer.Option(help="Processes that render the stream (one core each).")
    ] = 1,
    fresh_per_step: Annotated[
        int,
        typer.Option(help="New frames per step of 8 (the rest: from the ring of recent frames)."),
    ] = 4,
    validate_every: Annotated[
        int, typer.Option(help="Steps between validation points (and saved checkpoints).")
    ] = 500,
    device: Annotated[str, typer.Option(help="cpu, or cuda where a GPU is present.")] = "cpu",
    seed: Annotated[int, typer.Option(help="Training seed.")] = 0,
    threads: Annotated[int, typer.Option(help="Torch threads.")] = 1,
    loss_weights: Annotated[
        str | None,
        typer.Option(
            help="Four comma-separated weights of the translation, orientation, scale and mask "
            "losses (default: the paper's 0.3,0.3,0.2,0.2)."
        ),
    ] = None,
) -> None:
    """Train PPF-Tracker's network for one category on a store's train split.

    The checkpoint, its validation curve (PNG) and its manifest entry are saved at every
    validation point; the test split is never read."""
    from datasets.store import StoreError, open_store
    from infra.machine import machine_line
    from infra.provenance import git_revision
    from ppf_tracker.checkpoint import default_path
    from ppf_tracker.training import TrainConfig, TrainingError, train_category

    if min(minutes, steps, threads, data_workers, validate_every, fresh_per_step) <= 0:
        fail(
            "--minutes, --steps, --threads, --data-workers, --fresh-per-step and "
            "--validate-every must be positive"
        )
    if source not in ("stream", "store"):
        fail(f"unknown --source {source!r}; known: stream, store")
    if device not in ("cpu", "cuda"):
        fail(f"unknown --device {device!r}; known: cpu, cuda")
    weights = TrainConfig.loss_weights
    if loss_weights is not None:
        try:
            weights = tuple(float(w) for w in loss_weights.split(","))
        except ValueError:
            weights = ()
        if len(weights) != 4 or not all(math.isfinite(w) and w >= 0 for w in weights):
            fail(f"--loss-weights takes four numbers of at least 0, not {loss_weights!r}")
    try:
        store = open_store(data)
    except StoreError as exc:
        fail(str(exc))
    target = out or default_path(str(store.attrs["dataset"]), category)
    cfg = TrainConfig(
        steps=steps,
        max_minutes=minutes,
        seed=seed,
        threads=threads,
        source=source,
        data_workers=data_workers,
        fresh_per_step=min(fresh_per_step, TrainConfig.batch),
        validate_every=validate_every,
        device=device,
        loss_weights=weights,
    )
    progress = _train_progress(f"train {category}")
    try:
        entry = train_category(
            store,
            category,
            target,
            cfg,
            progress,
            {"command": _command_line(), "git_revision": git_revision(), "machine": machine_line()},
            resume=resume,
        )
    except TrainingError as exc:
        fail(str(exc))
    v = entry["validation"]
    figures = (
        f"rotation {v['rotation_error_deg']:.2f} deg, centre {v['centre_error_m'] * 100:.2f} cm "
        f"from a {v['reference_rotation_deg']:g} deg / {v['reference_translation_m'] * 100:g} cm "
        f"reference, mask accuracy {v['mask_accuracy']:.2f}"
        if "rotation_error_deg" in v
        else "no validation frames"
    )
    typer.echo(
        f"{target}: {entry['steps']} of {entry['schedule_steps']} steps in "
        f"{entry['train_seconds']:.0f} s, {entry['size_bytes'] / 1e6:.2f} MB; validation "
        f"({v['frames']} held-out frames): {figures}"
    )


@app.command("validate-checkpoint")
def validate_checkpoint(
    data: Annotated[
        str, typer.Option(help="The store the checkpoints were trained on (its train split).")
    ],
    category: Annotated[str, typer.Option(help="The category, e.g. laptop.")],
    checkpoints: Annotated[
        str | None,
        typer.Option(
            help="Comma-separated checkpoint files (default: the committed one of the "
            "store's dataset)."
        ),
    ] = None,
    source: Annotated[
        str,
        typer.Option(help="stream or store: the validation frames `train --source` uses."),
    ] = "stream",
    data_workers: Annotated[
        int, typer.Option(help="Processes that render the validation frames.")
    ] = 1,
) -> None:
    """Score checkpoints on the validation frames `ppfbench train` uses.

    The frames of the held-out train instances (the test split is never read), drawn as the
    training drew them; per checkpoint one line: voted rotation and centre error from a
    5 deg / 2 cm reference, and mask accuracy. A retrained network is compared with the one
    it would replace on the same frames."""
    from datasets.store import StoreError, open_store
    from ppf_tracker.checkpoint import default_path
    from ppf_tracker.training import TrainConfig, TrainingError, validate_checkpoints

    if source not in ("stream", "store"):
        fail(f"unknown --source {source!r}; known: stream, store")
    if data_workers <= 0:
        fail("--data-workers must be positive")
    try:
        store = open_store(data)
    except StoreError as exc:
        fail(str(exc))
    paths = list(_names(checkpoints)) or [default_path(str(store.attrs["dataset"]), category)]
    cfg = TrainConfig(source=source, data_workers=data_workers)
    try:
        figures = validate_checkpoints(store, category, paths, cfg)
    except TrainingError as exc:
        fail(str(exc))
    for path, v in zip(paths, figures, strict=True):
        typer.echo(
            f"{path}: rotation {v['rotation_error_deg']:.2f} deg, centre "
            f"{v['centre_error_m'] * 100:.2f} cm, mask accuracy {v['mask_accuracy']:.3f} "
            f"({v['frames']} validation frames)"
        )


@app.command("checkpoints")
def checkpoints_command(
    checkpoints: Annotated[
        str | None,
        typer.Option(
            help="A checkpoint folder (DATASET/manifest.json beside DATASET/CATEGORY.pt; "
            "default: ours)."
        ),
    ] = None,
) -> None:
    """List PPF-Tracker's networks: training, validation figures, targets met.

    As their manifests record them: steps, minutes, validation figures against the targets,
    and the rotation error's slope over the last quarter of the training curve (still
    falling where negative). A flat end of a schedule says that its
    learning rate had decayed, not that more steps would not help (docs/PPF_TRACKER.md,
    Checkpoints)."""
    from ppf_tracker.checkpoint import CHECKPOINT_DIR
    from ppf_tracker.checkpoint_report import folder_manifests, manifest_rows

    folder = Path(checkpoints) if checkpoints else CHECKPOINT_DIR
    try:
        rows = manifest_rows(folder_manifests(folder))
    except ValueError as exc:
        fail(str(exc))
    if not rows:
        fail(f"no manifest.json in {folder} or its dataset folders")

    def number(value, fmt: str) -> str:
        return "-" if value is None else format(value, fmt)

    typer.echo(
        f"{'network':<24}{'steps':>12}{'minutes':>9}{'rot deg':>9}{'centre cm':>11}"
        f"{'mask':>7}{'deg/1000 steps':>16}  targets met"
    )
    for r in rows:
        steps = f"{number(r['steps'], 'd')}/{number(r['schedule_steps'], 'd')}"
        centre = None if r["centre_error_m"] is None else r["centre_error_m"] * 100
        met = [name for name, ok in r["met"].items() if ok]
        typer.echo(
            f"{r['network']:<24}{steps:>12}{number(r['train_minutes'], '.1f'):>9}"
            f"{number(r['rotation_error_deg'], '.2f'):>9}{number(centre, '.2f'):>11}"
            f"{number(r['mask_accuracy'], '.3f'):>7}"
            f"{number(r['rotation_per_1000_steps'], '+.2f'):>16}  "
            f"{', '.join(met) if met else 'none'} (of {len(r['met'])})"
        )


@app.command()
def export(
    data: Annotated[str, typer.Option(help="The store whose split is exported.")],
    out: Annotated[Path, typer.Option(help="The observations-only store to write.")],
    split: Annotated[str, typer.Option(help="test (default) or train.")] = "test",
) -> None:
    """Write an observations-only copy of a split: what trackers get, no ground truth at all.

    Per video: the observation arrays, the perturbed initial state and joint axes, the
    kinematic tree's structure and the camera; no pose, label, joint state, configuration or
    seed. Predictions made on it are scored by `ppfbench score`."""
    from harness.blind import export_observations
    from harness.runner import EvaluationError

    try:
        n = export_observations(data, split, out)
    except EvaluationError as exc:
        fail(str(exc))
    typer.echo(f"{out}: the {split} split's {n} videos, observations and initial states only")


@app.command()
def score(
    data: Annotated[str, typer.Option(help="The store with the ground truth.")],
    predictions: Annotated[
        Path, typer.Option(help="A folder of METHOD/VIDEO.npz predictions (docs/RESULTS.md).")
    ],
    out: Annotated[str, typer.Option(help="The results folder to write.")],
    split: Annotated[str, typer.Option(help="test (default) or train.")] = "test",
    frame_stride: Annotated[int, typer.Option(help="The stride the predictions used.")] = 1,
    overwrite: Annotated[
        bool, typer.Option("--overwrite", help="Replace an existing results folder.")
    ] = False,
) -> None:
    """Score predictions made anywhere (for example on an export) like `evaluate` does."""
    from harness.blind import score_predictions
    from harness.runner import EvaluationError

    try:
        score_predictions(_absolute(data), predictions, out, split, frame_stride, overwrite)
    except (EvaluationError, ValueError) as exc:  # ValueError: a results file of out unreadable
        fail(str(exc))
    _note_methods_that_failed_everywhere(out)
    typer.echo(f"wrote {out} (per_frame.parquet, summary.csv, failures.csv, run.json)")


def _note_methods_that_failed_everywhere(out: str) -> None:
    """A note on stderr for each method of the results folder ``out`` whose every video failed
    (a summary of such a run holds only the failure rule's numbers), with its first reason."""
    from harness.results_io import read_csv
    from infra.storage import Location

    folder = Location.of(out)
    summary, failures = read_csv(folder / "summary.csv"), read_csv(folder / "failures.csv")
    for method, rows in summary.groupby("method", sort=True):
        if (rows["n_failed"] >= rows["n_videos"]).all():
            reasons = failures.loc[failures["method"] == method, "reason"]
            first = f" (the first: {reasons.iloc[0]})" if len(reasons) else ""
            typer.echo(f"note: every video of {method} failed{first}", err=True)


@app.command()
def leaderboard(
    results: Annotated[
        list[str],
        typer.Argument(metavar="RESULTS", help="One or more results folders (paths or URLs)."),
    ],
    out: Annotated[Path, typer.Option(help="Where the tables and plots go.")],
) -> None:
    """Tables in the paper's layouts beside its reported numbers, with plots."""
    from leaderboards.build import write_leaderboards

    try:
        written = write_leaderboards(
            list(results), out, note=lambda text: typer.echo(f"note: {text}", err=True)
        )
    except (ValueError, FileNotFoundError) as exc:
        fail(str(exc))
    for path in written:
        typer.echo(str(path))


@app.command()
def compare(
    before: Annotated[
        str,
        typer.Argument(
            metavar="BEFORE", help="A results folder, or several comma-separated (pooled)."
        ),
    ],
    after: Annotated[
        str,
        typer.Argument(
            metavar="AFTER", help="As many results folders, each of the same store as BEFORE's."
        ),
    ],
    methods: Annotated[
        str | None, typer.Option(help="Comma-separated methods (default: those in both).")
    ] = None,
    by_category: Annotated[
        bool, typer.Option("--by-category", help="A row per category as well as per dataset.")
    ] = False,
) -> None:
    """Each method's means before and after, and their difference with a paired interval."""
    from leaderboards.build import read_results
    from leaderboards.compare import CompareError, compare_markdown, compare_results

    try:
        table = compare_results(
            [read_results(f) for f in _items(before)],  # a folder given twice is refused
            [read_results(f) for f in _items(after)],
            _names(methods),
            by_category,
        )
    except (CompareError, ValueError, FileNotFoundError) as exc:
        fail(str(exc))
    typer.echo(compare_markdown(table, before, after), nl=False)


@app.command()
def inspect(
    results: Annotated[
        str, typer.Argument(metavar="RESULTS", help="A results folder (path or URL).")
    ],
    out: Annotated[Path, typer.Option(help="Where the .rrd recordings go.")],
    worst: Annotated[
        int, typer.Option(help="Record the K worst (method, video) pairs by mean rotation error.")
    ] = 3,
    video: Annotated[
        str | None, typer.Option(help="Record this video instead (for every method that has it).")
    ] = None,
    method: Annotated[str | None, typer.Option(help="Only this method.")] = None,
) -> None:
    """Rerun recordings of failures: point cloud, true and predicted boxes, joint axes, errors.

    Prints each recording with the command that opens it in the rerun viewer."""
    from leaderboards.recordings import inspect as record

    try:
        written = record(results, out, worst=worst, video=video, method=method)
    except (ValueError, FileNotFoundError) as exc:
        fail(str(exc))
    for path in written:
        typer.echo(f"{path}  (open with: {_rerun_command(path)})")


def _rerun_command(recording: Path) -> str:
    """The command that opens a recording: the rerun viewer installed beside the running Python
    (``.venv/bin/rerun`` in this repository), relative to the working directory when inside it;
    plain ``rerun`` (found on PATH) where there is none."""
    import shlex

    viewer = Path(sys.executable).parent / "rerun"
    if not viewer.is_file():
        return shlex.join(["rerun", str(recording)])
    here = Path.cwd()
    if viewer.is_absolute() and viewer.is_relative_to(here):
        viewer = viewer.relative_to(here)
    return shlex.join([str(viewer), str(recording)])


@app.command()
def reproduce(
    profile: Annotated[str, typer.Option(help="quick or paper.")] = "quick",
    data: Annotated[Path, typer.Option(help="Where stores, results and recordings go.")] = Path(
        "data"
    ),
    out: Annotated[
        Path | None, typer.Option(help="Where the leaderboards go (default reports/PROFILE).")
    ] = None,
    overwrite: Annotated[
        bool,
        typer.Option("--overwrite", help="Remake the stores and results instead of resuming them."),
    ] = False,
    retrain: Annotated[
        bool,
        typer.Option(
            "--retrain",
            help="Train every PPF-Tracker checkpoint (into DATA/PROFILE/checkpoints) instead of "
            "using the committed ones.",
        ),
    ] = False,
    workers: _Workers = 2,
    executor_kind: _Executor = "local",
    address: _Address = None,
) -> None:
    """The main job: generate, train what is missing, evaluate, leaderboards, recordings.

    Generates the three datasets (their test splits, and a train split where a checkpoint is
    trained on it), makes sure PPF-Tracker has its checkpoints, evaluates the
    methods table's reproduce rows on every test split (its ablation rows on PM-Videos only),
    and its stride4 rows every 4th frame, writes the leaderboards (--out, and its stride4/ for
    the stride-4 runs) and records the 2 worst videos of each inspected method per dataset; an
    interrupted run resumes."""
    from datasets.generate import GenerationError
    from datasets.store import StoreError
    from harness.runner import EvaluationError
    from ppf_tracker.checkpoint import CheckpointError
    from ppf_tracker.training import TrainingError
    from ppfbench.reproduce import reproduce as run_reproduce

    executor = None
    try:
        from datasets.config import profile_config

        profile_config(profile)
        executor = _start_executor(executor_kind, workers, address)
        run_reproduce(
            profile,
            data,
            out or Path("reports") / profile,
            executor,
            workers,
            progress=_progress,
            echo=typer.echo,
            overwrite=overwrite,
            retrain=retrain,
            train_progress=_train_progress,
        )
    except (
        GenerationError,
        StoreError,
        EvaluationError,
        CheckpointError,
        TrainingError,
        ValueError,
    ) as exc:
        fail(str(exc))
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)


class _Interrupted(BaseException):
    """Ctrl-C, raised past click (which would turn it into its own "Aborted!")."""


def _on_interrupt(signum, frame) -> None:
    raise _Interrupted


PATH_OPTIONS = ("--out", "--data", "--predictions", "--root", "--checkpoints", "--urdf")
"""Options that name a file or folder: an empty value would read as the working directory."""


def _empty_path_option(argv: list[str]) -> str | None:
    """The first of :data:`PATH_OPTIONS` given an empty value in ``argv``, or None."""
    for i, arg in enumerate(argv):
        name, eq, value = arg.partition("=")
        if name in PATH_OPTIONS:
            given = value if eq else (argv[i + 1] if i + 1 < len(argv) else None)
            if given is not None and not given.strip():
                return name
    return None


def main() -> None:
    """Console entry point; Ctrl-C ends a command with one line (the workers ignore it and end
    with the driver)."""
    from infra.storage import LocationError

    empty = _empty_path_option(sys.argv[1:])
    if empty:
        typer.echo(f"error: {empty} is empty; give a path", err=True)
        sys.exit(2)
    keep_freed_memory()  # the serial runs of this process reuse their image-sized temporaries
    signal.signal(signal.SIGINT, _on_interrupt)

    try:
        app()
    except LocationError as exc:  # a URL option of any command
        typer.echo(f"error: {exc}", err=True)
        sys.exit(2)
    except (_Interrupted, KeyboardInterrupt):
        typer.echo("interrupted; run the same command again to resume", err=True)
        sys.exit(130)


if __name__ == "__main__":
    main()
