"""Paths as committed outputs show them: never an absolute path of this machine.

The leaderboards are committed, and results folders record absolute store and folder paths
(``Location.of`` makes local paths absolute). Before a path is written into a note or an index it
goes through :func:`shown_path`: relative to the working directory when it lies under it, else
just its last component (the store's or the folder's own name). URLs (``memory://``, ``s3://``)
name no path of this machine and are kept.
"""

from __future__ import annotations

import copy
import shlex
from collections.abc import Mapping
from pathlib import Path


def _local(text: str) -> str | None:
    """The local path that ``text`` names (a ``file://`` URL included), or ``None`` for a URL
    of another filesystem."""
    if text.startswith("file://"):
        return text[len("file://") :]
    return None if "://" in text else text


def shown_path(path: str | Path, cwd: Path | None = None) -> str:
    """``path`` as a committed output may show it (POSIX separators).

    Args:
        path: a local path (absolute or relative) or a URL.
        cwd: the directory it is shown relative to; ``None``: the current working directory.

    Returns:
        A relative path as it is; an absolute one under ``cwd`` relative to it ("." for ``cwd``
        itself); any other absolute path by its last component; a URL of another filesystem
        unchanged.
    """
    text = str(path)
    local = _local(text)
    if local is None:
        return text
    p = Path(local)
    if not p.is_absolute():
        return p.as_posix()
    here = Path.cwd() if cwd is None else Path(cwd)
    for base, target in ((here, p), (here.resolve(), p.resolve())):
        if target.is_relative_to(base):
            return target.relative_to(base).as_posix() or "."
    return p.name or "."


def _looks_absolute(token: str) -> bool:
    local = _local(token)
    return local is not None and Path(local).is_absolute()


def shown_command(command: str, cwd: Path | None = None) -> str:
    """A shell command line with every absolute path argument (``/a/b`` or ``--opt=/a/b``)
    shown as :func:`shown_path` shows it; other arguments unchanged."""
    try:
        tokens = shlex.split(command)
    except ValueError:
        return command
    shown = []
    for token in tokens:
        option, eq, value = token.partition("=")
        if eq and option.startswith("-") and _looks_absolute(value):
            shown.append(f"{option}={shown_path(value, cwd)}")
        elif _looks_absolute(token):
            shown.append(shown_path(token, cwd))
        else:
            shown.append(token)
    return shlex.join(shown)


def shown_run(run: Mapping, cwd: Path | None = None) -> dict:
    """A copy of a run.json record (with ``folder`` added) whose paths are shown paths:
    ``folder``, ``config.store`` and a recorded ``command`` (string or argv list)."""
    out = copy.deepcopy(dict(run))
    if out.get("folder"):
        out["folder"] = shown_path(out["folder"], cwd)
    config = out.get("config")
    if isinstance(config, dict) and config.get("store"):
        config["store"] = shown_path(config["store"], cwd)
    command = out.get("command")
    if isinstance(command, list):
        out["command"] = shown_command(shlex.join(str(c) for c in command), cwd)
    elif command:
        out["command"] = shown_command(str(command), cwd)
    return out
