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
from dataclasses import dataclass
from pathlib import Path

import fsspec
from fsspec.implementations.local import LocalFileSystem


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
        fs, path = fsspec.core.url_to_fs(text)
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
