"""Reading and writing the files of a results folder (docs/RESULTS.md), on a local path or an
fsspec URL alike. Every write is whole: a temporary name then a rename locally, a single put on
object storage."""

from __future__ import annotations

import io
import json
import os

import numpy as np
import pandas as pd

from infra.storage import Location

Where = str | os.PathLike | Location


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
    return json.loads(Location.of(where).read_text())


def read_parquet(where: Where) -> pd.DataFrame:
    return pd.read_parquet(io.BytesIO(Location.of(where).read_bytes()))


def read_csv(where: Where) -> pd.DataFrame:
    return pd.read_csv(io.BytesIO(Location.of(where).read_bytes()))


def read_npz(where: Where) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(Location.of(where).read_bytes())) as data:
        return {k: data[k] for k in data.files}
