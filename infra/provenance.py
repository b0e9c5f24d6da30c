"""Where a result came from: package versions, git revision, machine, threads."""

from __future__ import annotations

import os
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from infra.machine import describe_machine

PACKAGES = (
    "ppfbench",
    "numpy",
    "scipy",
    "open3d",
    "torch",
    "zarr",
    "pandas",
    "sapien",
    "rerun-sdk",
)


def package_version(name: str = "ppfbench", missing: str = "unknown") -> str:
    """The installed version of the distribution ``name``, or ``missing`` when it is not
    installed (a store's ``package_version`` is ppfbench's, ``"unknown"`` when not installed)."""
    try:
        return version(name)
    except PackageNotFoundError:
        return missing


def package_versions() -> dict[str, str]:
    """The installed version of every package in :data:`PACKAGES` (``"not installed"``)."""
    return {name: package_version(name, missing="not installed") for name in PACKAGES}


def git_revision(repo: Path | None = None) -> str:
    """``git describe``-like: the commit hash, with ``-dirty`` when the tree has changes."""
    repo = repo or Path(__file__).resolve().parents[1]
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=repo,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return rev + ("-dirty" if dirty else "")


def thread_counts(workers: int) -> dict:
    """The run's parallelism: its workers, the driver's ``OMP_NUM_THREADS`` and the machine's
    cores. A pool's workers set one thread for numpy and torch themselves
    (``infra.executors.single_threaded_worker``) and PPF-Tracker sets torch's threads to
    ``TrackerConfig.threads`` in its own process, so the driver's torch threads would say nothing
    about the run; torch is not imported here (2.4 s of an evaluation's start)."""
    return {
        "workers": workers,
        "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS"),
        "cpu_count": os.cpu_count(),
    }


def provenance(workers: int) -> dict:
    return {
        "packages": package_versions(),
        "git_revision": git_revision(),
        "machine": describe_machine(),
        "threads": thread_counts(workers),
    }
