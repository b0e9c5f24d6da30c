"""Trackers by name: our adapters register with a decorator, third-party ones by entry point.

A user adds a method with one file and one line in their own ``pyproject.toml``::

    [project.entry-points."ppfbench.trackers"]
    my-method = "my_package.my_tracker:MyTracker"

where ``MyTracker()`` builds a :class:`~baselines.protocol.Tracker`. The entry point's name is
the method name in ``--methods``.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib.metadata import entry_points

from baselines.protocol import PRIVILEGED_INPUTS, Tracker

ENTRY_POINT_GROUP = "ppfbench.trackers"

_REGISTRY: dict[str, Callable[[], Tracker]] = {}


class UnknownMethodError(ValueError):
    """An unknown method name; the message lists the known ones."""


def register(name: str) -> Callable:
    """Class or factory decorator: ``@register("icp")``."""

    def deco(factory: Callable[[], Tracker]) -> Callable[[], Tracker]:
        if name in _REGISTRY:
            raise ValueError(f"tracker {name!r} is registered twice")
        _REGISTRY[name] = factory
        return factory

    return deco


def _load_builtin() -> None:
    # importing the adapter modules registers them
    from baselines import icp, ppf, static  # noqa: F401


def _entry_points() -> dict[str, Callable[[], Tracker]]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def available() -> list[str]:
    """Every known method name, ours and the installed third-party ones, sorted."""
    _load_builtin()
    return sorted(set(_REGISTRY) | set(_entry_points()))


def make_tracker(name: str) -> Tracker:
    """A fresh tracker by name.

    Raises:
        UnknownMethodError: listing the known names.
        ValueError: a tracker that declares an unknown privileged input.
    """
    _load_builtin()
    if name in _REGISTRY:
        tracker = _REGISTRY[name]()
    else:
        eps = _entry_points()
        if name not in eps:
            raise UnknownMethodError(f"unknown method {name!r}; known: {', '.join(available())}")
        tracker = eps[name].load()()
    unknown = set(getattr(tracker, "uses", frozenset())) - PRIVILEGED_INPUTS
    if unknown:
        raise ValueError(f"tracker {name!r} declares unknown inputs {sorted(unknown)}")
    return tracker
