"""One driver per store or results folder: an exclusive lock file beside it.

``<path>.lock`` is created exclusively (mode ``x``: ``O_CREAT | O_EXCL`` on a local disk) and
holds the owner's host, process id and start time. A second driver finds it and refuses with a
sentence. A lock whose owner was on this host and no longer runs (a killed driver) is stale: it is
taken over, since every job writes under a temporary name and the same command resumes. On a
filesystem without exclusive creation (some object stores) the lock is best effort: checked,
then written.
"""

from __future__ import annotations

import json
import os
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager

from infra.storage import Location


class LockedError(ValueError):
    """Another driver holds the lock; the message says who."""


def lock_path(where: str | os.PathLike | Location) -> Location:
    """The lock file of a store or results folder."""
    return Location.of(where).with_suffix_added(".lock")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def _owner() -> bytes:
    owner = {
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "since": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    return json.dumps(owner).encode()


def _create_exclusive(lock: Location) -> bool:
    """Create the lock file; False when it exists already."""
    lock.parent.mkdir()
    try:
        with lock.open("xb") as f:
            f.write(_owner())
        return True
    except FileExistsError:
        return False
    except (NotImplementedError, ValueError):  # no exclusive creation here: best effort
        if lock.exists():
            return False
        lock.write_bytes_atomic(_owner())
        return True


@contextmanager
def exclusive(where: str | os.PathLike | Location, what: str = "run") -> Iterator[Location]:
    """Hold ``<where>.lock`` for the duration of the block.

    Args:
        where: the store or results folder.
        what: how to name the holder's work in the refusal (e.g. ``"generation"``).

    Raises:
        LockedError: another live driver holds the lock.
    """
    lock = lock_path(where)
    for _ in range(2):
        if _create_exclusive(lock):
            break
        try:
            owner = json.loads(lock.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            owner = {}
        owner = owner if isinstance(owner, dict) else {}  # a lock file someone else wrote
        pid = owner.get("pid")
        known = isinstance(pid, int) and not isinstance(pid, bool) and pid > 0
        if known and owner.get("host") == socket.gethostname() and not _alive(pid):
            lock.remove()  # stale: its driver died
            continue
        raise LockedError(
            f"{where} is locked by another ppfbench {what} (pid {owner.get('pid', '?')} on "
            f"{owner.get('host', '?')} since {owner.get('since', '?')}); wait for it to "
            f"finish, or remove {lock} if that process is gone"
        )
    try:
        yield lock
    finally:
        lock.remove()
