"""Reading and writing the files of a results folder (docs/RESULTS.md), on a local path or an
fsspec URL alike. Every write is whole: a temporary name then a rename locally, a single put on
object storage. A file that is there but cannot be parsed is a :class:`ResultsFileError` naming
it (a missing one is the filesystem's ``FileNotFoundError``)."""

from __future__ import annotations

import io
import json
import os
import zipfile
import zlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from pyarrow import ArrowException

from infra.storage import Location, output_problem

Where = str | os.PathLike | Location


class ResultsFileError(ValueError):
    """A results file that is there but cannot be read; the message is one sentence naming it."""


def _unreadable(where: Location, kind: str) -> ResultsFileError:
    return ResultsFileError(f"{where} is not a readable {kind} file")


def out_folder_problem(where: Where, make_parents: bool = False) -> str | None:
    """Why no output folder can be made at ``where`` (one sentence), or ``None``.

    A file in its place; on a local path also, with ``make_parents``, a file in place of a
    folder above it, and without, a parent folder that is not there.
    """
    loc = Location.of(where)
    if loc.exists() and not loc.is_dir():
        return f"{loc} exists and is not a directory"
    if not loc.is_local:
        return None
    if not make_parents:
        parent = loc.parent
        return None if parent.is_dir() else f"cannot write {loc}: {parent} is not a directory"
    above = next((p for p in Path(loc.path).parents if p.exists()), None)
    if above is not None and not above.is_dir():
        return f"cannot write {loc}: {above} is not a directory"
    return None


def is_results_folder(where: Where) -> bool:
    """Whether ``where`` is a results folder (it holds the ``config.json`` of its run)."""
    return (Location.of(where) / "config.json").is_file()


def report_folder_problem(where: Where, results: Sequence[Where]) -> str | None:
    """Why tables, plots or recordings of ``results`` (results folders) cannot be written into
    ``where`` (one sentence), or ``None``: as :func:`out_folder_problem` with its parents made,
    and never one of the results folders, nor in a store or any results folder."""
    from datasets.store import is_ppfbench_store

    problem = out_folder_problem(where, make_parents=True)
    if problem:
        return problem
    return output_problem(
        Location.of(where),
        [("the results folder", Location.of(r)) for r in results],
        overwrite=False,
        kind="folder",
        is_kind=lambda _: True,
        never_in={"ppfbench store": is_ppfbench_store, "results folder": is_results_folder},
    )


def method_slug(method: str) -> str:
    """A method name as a path component: ``ppf-tracker/kf-none`` -> ``ppf-tracker__kf-none``."""
    return method.replace("/", "__")


def write_json(where: Where, data: dict) -> None:
    text = json.dumps(data, indent=2, sort_keys=True) + "\n"
    Location.of(where).write_bytes_atomic(text.encode())


def write_npz(where: Where, **arrays: np.ndarray) -> None:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    Location.of(where).write_bytes_atomic(buf.getvalue())


def write_parquet(where: Where, frame: pd.DataFrame) -> None:
    buf = io.BytesIO()
    frame.to_parquet(buf, index=False)
    Location.of(where).write_bytes_atomic(buf.getvalue())


def write_csv(where: Where, frame: pd.DataFrame) -> None:
    Location.of(where).write_bytes_atomic(frame.to_csv(index=False).encode())


def read_json(where: Where) -> dict:
    """A JSON object file.

    Raises:
        ResultsFileError: the file is not JSON, or holds something else than an object.
    """
    loc = Location.of(where)
    raw = loc.read_bytes()
    try:
        data = json.loads(raw.decode())
    except ValueError:  # not UTF-8, or not JSON
        raise _unreadable(loc, "JSON") from None
    if not isinstance(data, dict):
        raise ResultsFileError(f"{loc} holds no JSON object")
    return data


def read_parquet(where: Where) -> pd.DataFrame:
    """A parquet file as a frame.

    Raises:
        ResultsFileError: the file is not parquet (or is cut short).
    """
    loc = Location.of(where)
    raw = loc.read_bytes()
    try:
        return pd.read_parquet(io.BytesIO(raw))
    except (ArrowException, ValueError, OSError):  # pyarrow's errors, as its readers raise them
        raise _unreadable(loc, "parquet") from None


def read_csv(where: Where) -> pd.DataFrame:
    """A CSV file with a header row as a frame.

    Raises:
        ResultsFileError: an empty file, or one that is not CSV text.
    """
    loc = Location.of(where)
    raw = loc.read_bytes()
    try:
        return pd.read_csv(io.BytesIO(raw))
    except ValueError:  # pandas' EmptyDataError and ParserError, or not UTF-8
        raise _unreadable(loc, "CSV") from None


def read_npz(where: Where) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz`` file (plain arrays only: pickled objects are not loaded).

    Raises:
        ResultsFileError: not a zip archive of ``.npy`` arrays, one cut short, or one holding
            pickled objects.
    """
    loc = Location.of(where)
    raw = loc.read_bytes()
    if not raw.startswith(b"PK"):  # numpy would take any other bytes for a pickle
        raise _unreadable(loc, "npz")
    try:
        with np.load(io.BytesIO(raw)) as data:
            return {k: data[k] for k in data.files}
    except (zipfile.BadZipFile, zlib.error, ValueError, OSError, EOFError):
        raise _unreadable(loc, "npz") from None
