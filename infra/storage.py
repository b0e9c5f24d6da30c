"""Where stores and results live: a local path or an fsspec URL, behind one small type.

:class:`Location` offers the few path operations the project needs (join, exists, read, write
atomically, list, remove) for a local path and for any fsspec URL alike (``file://``,
``s3://bucket/...``, ``gs://...`` with the matching fsspec package installed), and the Zarr store
of a location. Local paths keep the exact semantics they always had: atomic renames.
On object storage a "rename" is a copy, so every consumer that needs a whole unit (a video) also
checks a completion mark written after the unit is in place (see :mod:`datasets.store`).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import fsspec
from fsspec.implementations.local import LocalFileSystem


class LocationError(ValueError):
    """A URL no installed fsspec filesystem can open; one sentence."""


@dataclass(frozen=True)
class Location:
    """A file or folder on some filesystem.

    Attributes:
        fs: the fsspec filesystem.
        path: the path on it, without protocol.
    """

    fs: fsspec.AbstractFileSystem
    path: str

    @classmethod
    def of(cls, where: str | os.PathLike | Location) -> Location:
        """A location from a local path, a URL, or a location."""
        if isinstance(where, Location):
            return where
        text = os.fspath(where)
        if "://" not in text:
            return cls(LocalFileSystem(auto_mkdir=True), str(Path(text).absolute()))
        try:
            fs, path = fsspec.core.url_to_fs(text)
        except (ImportError, ValueError) as exc:  # an unknown protocol, or its package missing
            reason = " ".join(str(exc).split()).rstrip(".")
            raise LocationError(f"cannot open {text}: {reason}") from None
        if isinstance(fs, LocalFileSystem):
            fs = LocalFileSystem(auto_mkdir=True)
        return cls(fs, path.rstrip("/"))

    @property
    def is_local(self) -> bool:
        return isinstance(self.fs, LocalFileSystem)

    def __truediv__(self, part: str) -> Location:
        return Location(self.fs, f"{self.path.rstrip('/')}/{part}")

    def __str__(self) -> str:
        return self.path if self.is_local else self.fs.unstrip_protocol(self.path)

    @property
    def name(self) -> str:
        return self.path.rstrip("/").rsplit("/", 1)[-1]

    @property
    def parent(self) -> Location:
        return Location(self.fs, self.path.rstrip("/").rsplit("/", 1)[0] or "/")

    def with_suffix_added(self, suffix: str) -> Location:
        """This location with ``suffix`` appended to its name (``a.zarr`` -> ``a.zarr.lock``)."""
        return Location(self.fs, self.path.rstrip("/") + suffix)

    def exists(self) -> bool:
        return self.fs.exists(self.path)

    def is_file(self) -> bool:
        return self.fs.isfile(self.path)

    def is_dir(self) -> bool:
        return self.fs.isdir(self.path)

    def read_bytes(self) -> bytes:
        return self.fs.cat_file(self.path)

    def read_text(self) -> str:
        return self.read_bytes().decode()

    def open(self, mode: str = "rb"):
        return self.fs.open(self.path, mode)

    def children(self) -> list[Location]:
        """The entries directly under this folder (none when it does not exist)."""
        if not self.is_dir():
            return []
        entries = sorted(self.fs.ls(self.path, detail=False))
        return [Location(self.fs, p.rstrip("/")) for p in entries]

    def mkdir(self) -> None:
        self.fs.makedirs(self.path, exist_ok=True)

    def remove(self) -> None:
        """Remove this file or folder and everything under it (nothing if it does not exist)."""
        if self.exists():
            self.fs.rm(self.path, recursive=True)

    def write_bytes_atomic(self, data: bytes) -> None:
        """Write a file whole: a temporary name, then a rename (local) or a single put (URL)."""
        if self.is_local:
            Path(self.path).parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{self.name}.", dir=Path(self.path).parent)
            try:
                with os.fdopen(fd, "wb") as f:
                    f.write(data)
                os.replace(tmp, self.path)
            except BaseException:
                Path(tmp).unlink(missing_ok=True)
                raise
        else:
            self.fs.pipe_file(self.path, data)

    def move_to(self, target: Location) -> None:
        """Move a folder: an atomic rename locally, a copy then delete on object storage."""
        if self.is_local:
            os.replace(self.path, target.path)
        else:
            self.fs.mv(self.path, target.path, recursive=True)

    def disk_usage(self) -> int:
        """Bytes under this folder."""
        return int(self.fs.du(self.path, total=True)) if self.exists() else 0

    def zarr_store(self, read_only: bool = False):
        """The Zarr store rooted here."""
        from zarr.storage import FsspecStore, LocalStore

        if self.is_local:
            return LocalStore(self.path, read_only=read_only)
        return FsspecStore.from_url(str(self), read_only=read_only)


def _comparable(loc: Location) -> str:
    """The path of ``loc`` as :func:`overlap` compares it: symlinks resolved where local."""
    path = os.path.realpath(loc.path) if loc.is_local else loc.path
    return path.rstrip("/") + "/"


def overlap(a: Location, b: Location) -> str | None:
    """How folder ``a`` overlaps ``b``: ``"is"`` (the same), ``"holds"`` (``b`` lies inside
    ``a``), ``"lies inside"`` (``a`` lies inside ``b``), or None. Locations on filesystems of
    different protocols never overlap."""
    if a.fs.protocol != b.fs.protocol:
        return None
    pa, pb = _comparable(a), _comparable(b)
    if pa == pb:
        return "is"
    if pb.startswith(pa):
        return "holds"
    if pa.startswith(pb):
        return "lies inside"
    return None


def output_problem(
    out: Location,
    inputs: Iterable[tuple[str, Location]],
    overwrite: bool,
    kind: str,
    is_kind: Callable[[Location], bool],
    never_in: Mapping[str, Callable[[Location], bool]] | None = None,
) -> str | None:
    """Why ``out`` may not be written, or None: one sentence for the user.

    Args:
        out: the folder a command is about to write (and, with ``overwrite``, remove first).
        inputs: what the command reads, each with its name ("the store", "the predictions
            folder"): an output that is one of them, holds one or lies inside one is refused,
            with or without ``overwrite``.
        overwrite: whether ``out`` would be removed first: then only an empty folder or a
            folder that ``is_kind`` recognises (a results folder, a store) may be there, so
            that a mistyped ``--out`` cannot delete someone's other files.
        kind: what ``is_kind`` recognises, for the sentence ("results folder", "ppfbench store").
        never_in: kinds of folder (name -> recogniser) that ``out`` may neither be nor lie
            inside (a leaderboard's files written into a store or a results folder).
    """
    for name, where in inputs:
        how = overlap(out, where)
        if how is not None:
            return f"the output {out} {how} {name} {where}; choose another output folder"
    for name, recognise in (never_in or {}).items():
        for above in (out, *_ancestors(out)):
            if above.is_dir() and recognise(above):
                how = "is" if above == out else "lies inside"
                return f"the output {out} {how} the {name} {above}; choose another output folder"
    if out.is_file():
        return f"{out} exists and is not a directory"  # as harness.results_io.out_folder_problem
    if overwrite and out.is_dir() and out.children() and not is_kind(out):
        return (
            f"{out} is not a {kind}, and --overwrite replaces only a {kind}: remove it yourself "
            "or choose another output folder"
        )
    return None


def _ancestors(loc: Location) -> list[Location]:
    """The folders above ``loc``, nearest first."""
    out, here = [], loc
    while here.parent.path != here.path:
        here = here.parent
        out.append(here)
    return out
