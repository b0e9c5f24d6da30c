"""The methods table: every method by name, ours as rows of :data:`METHODS`, third-party ones by
entry point.

A row names its target (a tracker class or factory, as ``"module:attribute"``, imported only when
the method is made), the keyword options it is built with, and a one-line description, as
nerfstudio's method configs do. One adapter class serves several rows: PPF-Tracker's ablations are
rows with other options, not subclasses. ``make_tracker(name, **overrides)`` builds a fresh
tracker; the harness hands overrides (for example ``checkpoints``) to its workers in the jobs it
plans, never through the environment.

A user adds a method with one file and one line in their own ``pyproject.toml``::

    [project.entry-points."ppfbench.trackers"]
    my-method = "my_package.my_tracker:MyTracker"

where ``MyTracker(**overrides)`` builds a :class:`~trackers.protocol.Tracker`. The entry point's
name is the method name in ``--methods``; the first line of its docstring is its description.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from typing import Any

from trackers.protocol import PRIVILEGED_INPUTS, Tracker

ENTRY_POINT_GROUP = "ppfbench.trackers"


class UnknownMethodError(ValueError):
    """An unknown method name; the message lists the known ones."""


@dataclass(frozen=True)
class MethodSpec:
    """One method: a row of the table.

    Attributes:
        name: the method name in ``--methods`` and in every table.
        target: ``"module:attribute"`` of a tracker class or factory, or the callable itself.
        description: one line, shown by ``ppfbench methods``.
        options: keyword arguments of ``target`` (JSON values); ``make_tracker``'s overrides
            may change only these.
        same_as: another row's name when this row is the same configuration under a second
            name (it is then evaluated once, under one of the two names).
        table2: the (study, setting) pairs of the paper's Table 2 this row measures.
        condition: what the tracker is given (docs/PROTOCOL.md): ``honest`` (the protocol's
            inputs), ``canonical`` (also the ground-truth canonical part clouds) or ``release``
            (canonical clouds and a ground-truth keyframe reset every 15 frames, the authors'
            released evaluation); Table 2 and the protocol-effect table group rows by it.
        groups: which runs include it: ``reproduce`` (every dataset's tables), ``ablation``
            (Table 2's ablations: evaluated on Table 2's dataset only), ``stride4`` (also
            evaluated at ``--frame-stride 4``), ``bench`` (timed), ``inspect`` (its worst videos
            are recorded for the rerun viewer).
        store_check: ``"module:function"`` that checks, before any video runs, that the
            method can track a store's categories (PPF-Tracker: a checkpoint per category that
            knows its parts); called as ``function(options, dataset, parts, store)`` and raises
            ValueError with one sentence. None: nothing to check.
    """

    name: str
    target: str | Callable[..., Tracker]
    description: str
    options: Mapping[str, Any] = field(default_factory=dict)
    same_as: str | None = None
    table2: tuple[tuple[str, str], ...] = ()
    condition: str = "honest"
    groups: tuple[str, ...] = ("reproduce",)
    store_check: str | None = None


_PPF = "baselines.ppf:PpfTracker"
_PPF_CHECK = "ppf_tracker.checkpoint:check_store_checkpoints"
_PPF_OPTIONS = {
    "keyframes": "dynamic",
    "keyframe_interval": 15,
    "kinematics": True,
    "canonical": False,
    "keyframe_reset": False,
    "checkpoints": None,  # None: the committed checkpoints (ppf_tracker/checkpoints)
    "settings": None,  # TrackerConfig fields by dotted name (evaluate --settings)
}
_CANONICAL = {**_PPF_OPTIONS, "canonical": True}

METHODS: tuple[MethodSpec, ...] = (
    MethodSpec(
        "ppf-tracker",
        _PPF,
        "PPF-Tracker: point-pair voting, dynamic keyframes and kinematic refinement",
        _PPF_OPTIONS,
        table2=(("Kinematic constraints", "on"), ("Keyframe selection", "dynamic")),
        groups=("reproduce", "stride4", "bench", "inspect"),
        store_check=_PPF_CHECK,
    ),
    MethodSpec(
        "ppf-tracker/kf-none",
        _PPF,
        "ablation: no keyframes, the previous frame is always the reference",
        {**_PPF_OPTIONS, "keyframes": "none"},
        table2=(("Keyframe selection", "none"),),
        groups=("ablation", "bench"),
        store_check=_PPF_CHECK,
    ),
    MethodSpec(
        "ppf-tracker/kf-fixed",
        _PPF,
        "ablation: a new keyframe every 15 tracked frames",
        {**_PPF_OPTIONS, "keyframes": "fixed"},
        table2=(("Keyframe selection", "fixed"),),
        groups=("ablation", "stride4"),
        store_check=_PPF_CHECK,
    ),
    MethodSpec(
        "ppf-tracker/kf-dynamic",
        _PPF,
        "Table 2's dynamic-keyframe row: the full method under the ablation's name",
        _PPF_OPTIONS,
        same_as="ppf-tracker",
        table2=(("Keyframe selection", "dynamic"),),
        groups=(),
        store_check=_PPF_CHECK,
    ),
    MethodSpec(
        "ppf-tracker/no-kin",
        _PPF,
        "ablation: dynamic keyframes, no kinematic term in the refinement",
        {**_PPF_OPTIONS, "kinematics": False},
        table2=(("Kinematic constraints", "off"),),
        groups=("ablation",),
        store_check=_PPF_CHECK,
    ),
    MethodSpec(
        "ppf-tracker/relocalise",
        _PPF,
        "experimental: also re-localises lost child parts along their joints against the depth "
        "image (off in ppf-tracker: measured worse on validation videos)",
        {**_PPF_OPTIONS, "relocalise": True},
        groups=(),
        store_check=_PPF_CHECK,
    ),
    MethodSpec(
        "ppf-tracker/canonical",
        _PPF,
        "PPF-Tracker whose part models are the ground-truth canonical part clouds (privileged)",
        _CANONICAL,
        table2=(("Kinematic constraints", "on"), ("Keyframe selection", "dynamic")),
        condition="canonical",
        groups=("reproduce", "stride4"),
        store_check=_PPF_CHECK,
    ),
    MethodSpec(
        "ppf-tracker/canonical/kf-none",
        _PPF,
        "ablation under the canonical condition: no keyframes (privileged)",
        {**_CANONICAL, "keyframes": "none"},
        table2=(("Keyframe selection", "none"),),
        condition="canonical",
        groups=("ablation",),
        store_check=_PPF_CHECK,
    ),
    MethodSpec(
        "ppf-tracker/canonical/kf-fixed",
        _PPF,
        "ablation under the canonical condition: a keyframe every 15 frames (privileged)",
        {**_CANONICAL, "keyframes": "fixed"},
        table2=(("Keyframe selection", "fixed"),),
        condition="canonical",
        groups=("ablation",),
        store_check=_PPF_CHECK,
    ),
    MethodSpec(
        "ppf-tracker/canonical/kf-dynamic",
        _PPF,
        "Table 2's dynamic-keyframe row under the canonical condition",
        _CANONICAL,
        same_as="ppf-tracker/canonical",
        table2=(("Keyframe selection", "dynamic"),),
        condition="canonical",
        groups=(),
        store_check=_PPF_CHECK,
    ),
    MethodSpec(
        "ppf-tracker/canonical/no-kin",
        _PPF,
        "ablation under the canonical condition: no kinematic term (privileged)",
        {**_CANONICAL, "kinematics": False},
        table2=(("Kinematic constraints", "off"),),
        condition="canonical",
        groups=("ablation",),
        store_check=_PPF_CHECK,
    ),
    MethodSpec(
        "ppf-tracker/release",
        _PPF,
        "PPF-Tracker under the authors' released evaluation: canonical clouds and a "
        "ground-truth keyframe reset every 15 frames (privileged)",
        {**_CANONICAL, "keyframe_reset": True},
        condition="release",
        groups=("reproduce", "stride4"),
        store_check=_PPF_CHECK,
    ),
    MethodSpec(
        "icp",
        "baselines.icp:IcpTracker",
        "per-part ICP (open3d, point-to-point); points go to the nearest posed part model",
        {"variant": "point_to_point", "oracle_segmentation": False},
        groups=("reproduce", "stride4", "bench", "inspect"),
    ),
    MethodSpec(
        "icp/point-to-plane",
        "baselines.icp:IcpTracker",
        "icp with the point-to-plane objective (normals of the observed points)",
        {"variant": "point_to_plane", "oracle_segmentation": False},
        groups=("bench",),
    ),
    MethodSpec(
        "icp-oracle-seg",
        "baselines.icp:IcpTracker",
        "per-part ICP on ground-truth part labels (privileged)",
        {"variant": "point_to_point", "oracle_segmentation": True},
        groups=("reproduce", "stride4", "bench"),
    ),
    MethodSpec(
        "static",
        "baselines.static:StaticTracker",
        "keeps the frame-0 estimate for the whole video: the floor every method must beat",
        groups=("reproduce", "bench"),
    ),
)
"""Our methods, in the order tables list them."""

_EXTRA: dict[str, MethodSpec] = {}


def add_method(spec: MethodSpec) -> MethodSpec:
    """Make a method known to this process only (tests, notebooks); workers in other processes
    do not see it: share a method through an entry point instead."""
    if spec.name in _builtin() or spec.name in _EXTRA:
        raise ValueError(f"method {spec.name!r} is defined twice")
    _EXTRA[spec.name] = spec
    return spec


def _builtin() -> dict[str, MethodSpec]:
    return {spec.name: spec for spec in METHODS}


def _entry_point_spec(ep) -> MethodSpec:
    """An entry point's row, from its metadata only (its code is not imported)."""
    return MethodSpec(ep.name, ep.value, "", groups=())


def _entry_points() -> dict:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def available() -> list[str]:
    """Every known method name, ours and the installed third-party ones, sorted."""
    return sorted(set(_builtin()) | set(_EXTRA) | set(_entry_points()))


def method_spec(name: str) -> MethodSpec:
    """The row of ``name`` (an entry point's is made from the entry point).

    Raises:
        UnknownMethodError: listing the known names.
    """
    spec = _builtin().get(name) or _EXTRA.get(name)
    if spec is not None:
        return spec
    eps = _entry_points()
    if name not in eps:
        raise UnknownMethodError(f"unknown method {name!r}; known: {', '.join(available())}")
    return _entry_point_spec(eps[name])


def process_host(name: str) -> str:
    """Which tracker process may host ``name``'s trackers one after another: our rows that
    share an adapter class (PPF-Tracker and its ablations) share its ``target``, so a
    harness worker keeps warm processes for all of them (``harness.tracker_process.tracker_for``
    says which may take which); any other method (an entry point, a method of this process
    only) is its own host.

    PPF-Tracker's rows differ only in options, and every tracker is made afresh in the
    process (its random generator seeded at ``reset``), so where a video runs does not
    change its answers; each PPF process holds torch and a checkpoint cache (about 2 s to
    start and up to 0.8 GB, ``make bench``), once instead of once per row.
    """
    spec = _builtin().get(name)
    return f"class {spec.target}" if spec is not None and isinstance(spec.target, str) else name


def description_of(name: str) -> str:
    """A method's one-line description; a plugin's is the first line of its docstring (this
    imports the plugin)."""
    spec = method_spec(name)
    if spec.description:
        return spec.description
    doc = (getattr(_resolve(spec.target), "__doc__", None) or "").strip().splitlines()
    return doc[0] if doc else "(no description)"


def check_method(name: str, options: Mapping[str, Any]) -> None:
    """Check a method request without importing any tracker's code: the name is known to every
    process (a row or an entry point) and the options are the row's.

    Raises:
        UnknownMethodError: listing the known names.
        ValueError: an option the row does not have, or a method known to this process only.
    """
    spec = method_spec(name)
    if name in _EXTRA:
        raise ValueError(
            f"method {name!r} was added in this process only; trackers run in processes of "
            "their own: install it through an entry point"
        )
    unknown = set(options) - set(spec.options)
    if unknown:
        raise ValueError(f"method {name!r} has no option {', '.join(sorted(unknown))}")


def check_store_for(
    name: str,
    options: Mapping[str, Any],
    dataset: str,
    parts: Mapping[str, tuple[str, ...]],
    store: str,
) -> None:
    """Run the row's ``store_check`` (if it has one) on a store's categories.

    Args:
        name: the method.
        options: the options it is evaluated with (the row's, changed by these).
        dataset: the store's dataset name.
        parts: category -> its part names, of the videos to be evaluated.
        store: the store's path, for the commands a message names.

    Raises:
        ValueError: with one sentence.
    """
    spec = method_spec(name)
    if spec.store_check is not None:
        _resolve(spec.store_check)({**spec.options, **options}, dataset, parts, store)


def methods_in(*groups: str) -> tuple[str, ...]:
    """Our method names in any of ``groups`` (``reproduce``, ``ablation``, ``stride4``,
    ``bench``, ``inspect``), in table order."""
    return tuple(spec.name for spec in METHODS if set(groups) & set(spec.groups))


def methods_for_setting(study: str, setting: str, condition: str = "honest") -> tuple[str, ...]:
    """Our method names that measure one of Table 2's settings under a condition; a second name
    of a configuration comes before the configuration's own name."""
    rows = [
        spec for spec in METHODS if (study, setting) in spec.table2 and spec.condition == condition
    ]
    return tuple(s.name for s in sorted(rows, key=lambda s: s.same_as is None))


def configuration_of(name: str) -> str:
    """The name under which ``name``'s configuration is evaluated (itself, or its ``same_as``)."""
    return method_spec(name).same_as or name


def _resolve(target: str | Callable[..., Tracker]) -> Callable[..., Tracker]:
    if not isinstance(target, str):
        return target
    module, _, attribute = target.partition(":")
    return getattr(importlib.import_module(module), attribute)


def make_tracker(name: str, **overrides: Any) -> Tracker:
    """A fresh tracker by name, its row's options changed by ``overrides``.

    Raises:
        UnknownMethodError: listing the known names.
        ValueError: an override the method does not have, or a tracker that declares an
            unknown privileged input.
    """
    spec = method_spec(name)
    unknown = set(overrides) - set(spec.options)
    if unknown:
        raise ValueError(f"method {name!r} has no option {', '.join(sorted(unknown))}")
    tracker = _resolve(spec.target)(**{**spec.options, **overrides})
    undeclared = set(getattr(tracker, "uses", frozenset())) - PRIVILEGED_INPUTS
    if undeclared:
        raise ValueError(f"tracker {name!r} declares unknown inputs {sorted(undeclared)}")
    return tracker


def option_for(methods: tuple[str, ...], option: str, value: Any) -> dict[str, dict[str, Any]]:
    """``{method: {option: value}}`` for those of ``methods`` that have ``option``."""
    return {m: {option: value} for m in methods if option in method_spec(m).options}
