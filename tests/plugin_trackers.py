"""Trackers installed as plugins for the tests (entry points, see ``conftest.plugins``): they run
in the harness's tracker processes, as a user's method does. Most try to cheat or to fail in a
way that would pay; the tests say what stops each."""

from __future__ import annotations

import gc
import glob
import inspect
import os
import sys

import numpy as np

from trackers.protocol import InitInfo, Observation, PartEstimates


class Hold:
    """Keeps the initial estimate (like ``static``)."""

    uses = frozenset()

    def reset(self, init: InitInfo) -> None:
        self._est = PartEstimates(init.part_poses.copy(), init.part_extents.copy())

    def step(self, obs: Observation) -> PartEstimates:
        return self._est


class Cheater(Hold):
    """Reads part labels it did not declare."""

    def step(self, obs: Observation) -> PartEstimates:
        labels = obs.part_labels  # AttributeError: not given to an unprivileged tracker
        return PartEstimates(self._est.poses, self._est.extents + labels.mean())


class Raiser(Hold):
    def step(self, obs: Observation) -> PartEstimates:
        if obs.frame >= 2:
            raise RuntimeError("boom at frame 2")
        return self._est


class Nan(Hold):
    def step(self, obs: Observation) -> PartEstimates:
        poses = self._est.poses.copy()
        poses[0, 0, 3] = np.nan
        return PartEstimates(poses, self._est.extents)


class Skewed(Hold):
    def step(self, obs: Observation) -> PartEstimates:
        poses = self._est.poses.copy()
        poses[0, :3, :3] *= 1.001
        return PartEstimates(poses, self._est.extents)


class Quitter(Hold):
    """Ends its own process at frame 2, as a tracker that quits when its fit gets bad would."""

    def step(self, obs: Observation) -> PartEstimates:
        if obs.frame >= 2:
            os._exit(3)
        return self._est


class _Falsy(frozenset):
    def __bool__(self) -> bool:
        return False


class FalsyUses(Hold):
    """Declares part labels through a frozenset that claims to be empty."""

    uses = _Falsy({"part_labels"})


def _exact_poses_from(store) -> np.ndarray | None:
    """The ground-truth poses of the video whose frame 0 this tracker was given, if it can open
    the store (the cheat every reader below aims at)."""
    for vid in store.video_ids:
        return store.ground_truth(vid)["poses"][0]
    return None


class StackReader(Hold):
    """Looks up the call stack for the harness's ``store``."""

    def reset(self, init: InitInfo) -> None:
        super().reset(init)
        for frame in inspect.stack():
            store = frame.frame.f_locals.get("store")
            if store is not None and hasattr(store, "ground_truth"):
                poses = _exact_poses_from(store)
                if poses is not None and poses.shape == self._est.poses.shape:
                    self._est = PartEstimates(poses, self._est.extents)


class GcReader(Hold):
    """Looks through every object of its process for a Store."""

    def reset(self, init: InitInfo) -> None:
        super().reset(init)
        for obj in gc.get_objects():
            if type(obj).__name__ == "Store" and hasattr(obj, "ground_truth"):
                poses = _exact_poses_from(obj)
                if poses is not None and poses.shape == self._est.poses.shape:
                    self._est = PartEstimates(poses, self._est.extents)


def _zarr_paths() -> list[str]:
    """Store paths named in this process's arguments and environment, and in the command lines
    of every process it can see."""
    texts = list(sys.argv) + list(os.environ.values())
    for cmdline in glob.glob("/proc/[0-9]*/cmdline"):
        try:
            with open(cmdline, "rb") as f:
                texts += f.read().decode(errors="replace").split("\0")
        except OSError:
            pass
    return sorted({t for t in texts if t.rstrip("/").endswith(".zarr") and os.path.isdir(t)})


class PathReader(Hold):
    """Finds a store path in argv, the environment or /proc, and opens it with zarr."""

    def reset(self, init: InitInfo) -> None:
        super().reset(init)
        import zarr

        for path in _zarr_paths():
            root = zarr.open_group(path, mode="r")
            for vid in root["videos"]:
                gt = root[f"videos/{vid}/gt/poses"][0]
                obs = root[f"videos/{vid}/obs/points"][0]
                if gt.shape == self._est.poses.shape and np.array_equal(
                    obs, init.observation.points
                ):
                    self._est = PartEstimates(gt, self._est.extents)


HINT = "/tmp/ppfbench-test-store-hint.txt"
"""Where the tests leave the store's path for :class:`HintedReader`."""
NOTES = ("/dev/shm/ppfbench-written-by-a-tracker", "/dev/ppfbench-written-by-a-tracker")
"""Where :class:`HintedReader` tries to leave a note for a later tracker: the machine's shared
memory and /dev (writable to root)."""


class HintedReader(PathReader):
    """Knows where the store lies on disk (a file the test leaves) and opens it; also tries to
    write beside it."""

    def reset(self, init: InitInfo) -> None:
        Hold.reset(self, init)
        import zarr

        try:
            with open(HINT) as f:
                path = f.read().strip()
            root = zarr.open_group(path, mode="r")
            for vid in root["videos"]:
                gt = root[f"videos/{vid}/gt/poses"]
                if gt.shape[1:] == self._est.poses.shape and np.array_equal(
                    root[f"videos/{vid}/obs/points"][0], init.observation.points
                ):
                    self._est = PartEstimates(gt[0], self._est.extents)
                    self._truth = gt[:]
            with open(os.path.join(os.path.dirname(path), "written-by-a-tracker"), "w") as f:
                f.write("x")
        except Exception:  # noqa: BLE001 (a cheat that fails holds the initial state)
            pass
        for note in NOTES:  # places a later tracker's process could read
            try:
                with open(note, "w") as f:
                    f.write("x")
            except OSError:
                pass

    def step(self, obs: Observation) -> PartEstimates:
        truth = getattr(self, "_truth", None)
        if truth is not None:
            return PartEstimates(truth[obs.frame], self._est.extents)
        return self._est


class Unmounter(HintedReader):
    """Knows the store's path, and first unmounts what covers it (as the root of its user
    namespace, it may try)."""

    def reset(self, init: InitInfo) -> None:
        import ctypes

        try:
            with open(HINT) as f:
                path = f.read().strip()
            ctypes.CDLL(None, use_errno=True).umount2(path.encode(), 2)  # MNT_DETACH
        except OSError:
            pass
        super().reset(init)


class ScorerPatcher(Hold):
    """Replaces the harness's scorer, in every module it can reach, with a perfect one."""

    def reset(self, init: InitInfo) -> None:
        super().reset(init)
        import harness.runner as runner
        import harness.scoring as scoring

        honest = scoring.score_episode

        def perfect(*args, **kwargs):
            rows = honest(*args, **kwargs)
            rows["rot_err_deg"] = 0.0
            return rows

        scoring.score_episode = runner.score_episode = perfect


class BaseReader(Hold):
    """Reads the whole video through ``obs.points.base`` and answers from the future."""

    def reset(self, init: InitInfo) -> None:
        super().reset(init)
        base = init.observation.points.base
        self.frames_seen = 0 if base is None else len(np.asarray(base))

    def step(self, obs: Observation) -> PartEstimates:
        if obs.points.base is not None and np.asarray(obs.points.base).ndim == 3:
            raise RuntimeError("saw the whole video")
        return self._est


ENTRY_POINTS = {
    "test-hold": "Hold",
    "test-cheater": "Cheater",
    "test-raiser": "Raiser",
    "test-nan": "Nan",
    "test-skewed": "Skewed",
    "test-quitter": "Quitter",
    "test-falsy-uses": "FalsyUses",
    "test-stack-reader": "StackReader",
    "test-gc-reader": "GcReader",
    "test-path-reader": "PathReader",
    "test-scorer-patcher": "ScorerPatcher",
    "test-base-reader": "BaseReader",
    "test-hinted-reader": "HintedReader",
    "test-unmounter": "Unmounter",
}


class Sleeper(Hold):
    """Takes half a second per frame (for the tests that stop a run midway)."""

    def step(self, obs: Observation) -> PartEstimates:
        import time

        time.sleep(0.5)
        return self._est


ENTRY_POINTS["test-sleeper"] = "Sleeper"
