"""The tracker's side of the process model: ``python -m trackers.worker`` makes one tracker and
answers the harness's messages (:mod:`trackers.wire`) until the pipe closes.

The process is started by the harness with nothing but this command line, a scratch folder as
its working directory and a short list of environment variables: it never holds a store, a store
path, a results folder or any ground truth. It reports the tracker's ``uses``; the harness
decides what to hand out. A tracker that prints writes to stderr (the protocol owns stdout).
"""

from __future__ import annotations

import os
import sys
from typing import Any, BinaryIO

import numpy as np

from geometry.camera import Intrinsics
from trackers.protocol import (
    PRIVILEGED_INPUTS,
    InitInfo,
    JointInfo,
    Observation,
    PartEstimates,
    PrivilegedInitInfo,
    PrivilegedObservation,
)
from trackers.wire import receive, send


def checked_uses(uses: object) -> list[str]:
    """A tracker's ``uses`` as a sorted list, if it is a plain frozenset of known input names.

    Raises:
        ValueError: anything else (a subclass, another container, an unknown name).
    """
    if type(uses) is not frozenset or not all(type(u) is str for u in uses):
        raise ValueError(f"uses must be a frozenset of names, got {type(uses).__name__}")
    unknown = sorted(set(uses) - PRIVILEGED_INPUTS)
    if unknown:
        raise ValueError(f"uses names unknown inputs {unknown}; known: {sorted(PRIVILEGED_INPUTS)}")
    return sorted(uses)


def observation(fields: dict[str, Any], arrays: dict[str, np.ndarray]) -> Observation:
    """An Observation (a PrivilegedObservation when privileged inputs were sent) from a
    message."""
    common = dict(
        frame=int(fields["frame"]),
        timestamp=float(fields["timestamp"]),
        points=arrays["points"],
        depth=arrays["depth"],
        mask=arrays["mask"],
    )
    if "part_labels" in arrays or "keyframe_poses" in arrays:
        return PrivilegedObservation(
            **common,
            part_labels=arrays.get("part_labels"),
            keyframe_poses=arrays.get("keyframe_poses"),
        )
    return Observation(**common)


def init_info(fields: dict[str, Any], arrays: dict[str, np.ndarray]) -> InitInfo:
    """The InitInfo of a ``reset`` message."""
    joints = tuple(
        JointInfo(
            name=j["name"],
            type=j["type"],
            parent=int(j["parent"]),
            child=int(j["child"]),
            axis_direction=arrays["axis_directions"][i],
            axis_point=arrays["axis_points"][i],
        )
        for i, j in enumerate(fields["joints"])
    )
    keys = [f"canonical_{k}" for k in range(len(fields["part_names"]))]
    canonical = tuple(arrays[k] for k in keys) if all(k in arrays for k in keys) else ()
    info = dict(
        dataset=fields["dataset"],
        category=fields["category"],
        part_names=tuple(fields["part_names"]),
        joints=joints,
        intrinsics=Intrinsics(**fields["intrinsics"]),
        observation=observation(fields, arrays),
        part_poses=arrays["part_poses"],
        part_extents=arrays["part_extents"],
    )
    if canonical:
        return PrivilegedInitInfo(**info, canonical_parts=canonical)
    return InitInfo(**info)


def _error(out: BinaryIO, exc: BaseException) -> None:
    send(out, "error", {"message": f"{type(exc).__name__}: {exc}".splitlines()[0][:500]})


def serve(inp: BinaryIO, out: BinaryIO) -> None:
    """Answer messages until ``close`` or the end of the pipe; ``make`` replaces the tracker."""
    from trackers.methods import make_tracker  # a plugin is imported here, in this process only

    tracker = None
    while True:
        try:
            kind, fields, arrays = receive(inp)
        except EOFError:
            return
        if kind == "close":
            return
        try:
            if kind == "make":
                tracker = None
                tracker = make_tracker(fields["method"], **fields.get("options", {}))
                send(out, "ready", {"uses": checked_uses(getattr(tracker, "uses", frozenset()))})
            elif tracker is None:
                raise RuntimeError(f"{kind} before a tracker was made")
            elif kind == "reset":
                tracker.reset(init_info(fields, arrays))
                send(out, "ok")
            elif kind == "step":
                est = tracker.step(observation(fields, arrays))
                if not isinstance(est, PartEstimates):
                    raise TypeError(f"step returned {type(est).__name__}, not PartEstimates")
                extra = {} if est.joint_states is None else {"joint_states": est.joint_states}
                send(out, "estimate", None, poses=est.poses, extents=est.extents, **extra)
            else:
                raise ValueError(f"unknown message {kind!r}")
        except Exception as exc:
            _error(out, exc)


def main() -> None:
    """Keep the protocol's pipes private: a tracker's prints go to stderr, stdin reads nothing.

    When the harness closes the process, it ends at once (``os._exit`` after flushing stderr),
    without the interpreter's teardown: that took 0.6 s of CPU per process with torch and
    open3d loaded, and a run ends a dozen processes per worker. A tracker's ``atexit``
    handlers do not run (docs/PROTOCOL.md "Process model")."""
    inp = os.fdopen(os.dup(0), "rb")
    out = os.fdopen(os.dup(1), "wb")
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    serve(inp, out)
    sys.stderr.flush()
    os._exit(0)


if __name__ == "__main__":
    main()
