"""One driver per store or results folder: an exclusive lock file beside it.

``<path>.lock`` is created atomically (``O_CREAT | O_EXCL``) and holds the owner's host, process
id and start time. A second driver finds it and refuses with a sentence. A lock whose owner was
on this host and no longer runs (a killed driver) is stale: it is taken over, since every job
writes under a temporary name and the same command resumes.
"""

from __future__ import annotations

import json
import os
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


class LockedError(ValueError):
    """Another driver holds the lock; the message says who."""


def lock_path(path: Path) -> Path:
    return Path(str(path).rstrip("/") + ".lock")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def _owner() -> dict:
    return {
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "since": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


@contextmanager
def exclusive(path: str | os.PathLike, what: str = "it") -> Iterator[Path]:
    """Hold ``<path>.lock`` for the duration of the block.

    Args:
        path: the store or results folder.
        what: how to name the holder's work in the refusal (e.g. ``"generating"``).

    Raises:
        LockedError: another live driver holds the lock.
    """
    lock = lock_path(Path(path))
    lock.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                owner = json.loads(lock.read_text())
            except (OSError, json.JSONDecodeError):
                owner = {}
            if owner.get("host") == socket.gethostname() and not _alive(int(owner.get("pid", -1))):
                lock.unlink(missing_ok=True)  # stale: its driver died
                continue
            raise LockedError(
                f"{path} is locked by another ppfbench {what} (pid {owner.get('pid', '?')} on "
                f"{owner.get('host', '?')} since {owner.get('since', '?')}); wait for it to "
                f"finish, or remove {lock} if that process is gone"
            ) from None
        with os.fdopen(fd, "w") as f:
            json.dump(_owner(), f)
        break
    try:
        yield lock
    finally:
        lock.unlink(missing_ok=True)
