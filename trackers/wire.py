"""The frame protocol between the harness and a tracker's process: messages of a JSON header and
raw array bytes over a pipe (docs/PROTOCOL.md "Process model").

A message is a 4-byte big-endian header length, the header (UTF-8 JSON: ``type``, ``fields``
and one ``{"name", "dtype", "shape"}`` entry per array), then each array's C-order bytes. Only
numpy and the standard library are used, so a tracker in another environment can speak it, and
nothing is unpickled: a message can carry data, never code.
"""

from __future__ import annotations

import json
import struct
from typing import Any, BinaryIO

import numpy as np

DTYPES = frozenset({"float32", "float64", "uint8", "uint16", "int64", "bool"})
"""The array dtypes a message may carry."""

MAX_HEADER_BYTES = 1 << 20
MAX_ARRAY_BYTES = 1 << 28


class WireError(ValueError):
    """A message that breaks the protocol; the message says how."""


def send(stream: BinaryIO, kind: str, fields: dict[str, Any] | None = None, **arrays) -> None:
    """Write one message: JSON ``fields`` and named numpy arrays.

    Each array is written from its own buffer (a 640 x 480 depth image is 1.2 MB a frame), not
    copied into one message first.
    """
    specs, payload = [], []
    for name, value in arrays.items():
        a = np.ascontiguousarray(value)
        if a.dtype.name not in DTYPES:
            raise WireError(f"array {name} has dtype {a.dtype.name}, not one of {sorted(DTYPES)}")
        specs.append({"name": name, "dtype": a.dtype.name, "shape": list(a.shape)})
        payload.append(a.reshape(-1).view(np.uint8).data)
    header = json.dumps({"type": kind, "fields": fields or {}, "arrays": specs}).encode()
    stream.write(struct.pack(">I", len(header)) + header)
    for data in payload:
        stream.write(data)
    stream.flush()


def _read_exactly(stream: BinaryIO, n: int) -> bytes:
    data = stream.read(n)
    if data is None or len(data) != n:
        raise EOFError("the other side closed the pipe")
    return data


def _read_into(stream: BinaryIO, buffer: memoryview) -> None:
    """Fill ``buffer`` from the stream (the array's own memory: no copy in between)."""
    got = 0
    while got < len(buffer):
        n = stream.readinto(buffer[got:])
        if not n:
            raise EOFError("the other side closed the pipe")
        got += n


def receive(stream: BinaryIO) -> tuple[str, dict[str, Any], dict[str, np.ndarray]]:
    """Read one message: its type, its fields and its arrays (each its own writeable copy).

    Raises:
        EOFError: the pipe was closed.
        WireError: a malformed header, an unknown dtype or an oversized array.
    """
    (size,) = struct.unpack(">I", _read_exactly(stream, 4))
    if size > MAX_HEADER_BYTES:
        raise WireError(f"a header of {size} bytes is over the limit")
    try:
        header = json.loads(_read_exactly(stream, size))
        kind, fields, specs = header["type"], header["fields"], header["arrays"]
    except (ValueError, KeyError, TypeError) as exc:
        raise WireError(f"a malformed header ({exc})") from None
    if not isinstance(kind, str) or not isinstance(fields, dict) or not isinstance(specs, list):
        raise WireError("a malformed header")
    arrays = {}
    for spec in specs:
        try:
            name, dtype, shape = str(spec["name"]), str(spec["dtype"]), tuple(spec["shape"])
        except (KeyError, TypeError) as exc:
            raise WireError(f"a malformed array entry ({exc})") from None
        if dtype not in DTYPES or not all(isinstance(n, int) and n >= 0 for n in shape):
            raise WireError(f"array {name}: dtype {dtype} or shape {shape} is not allowed")
        nbytes = int(np.prod(shape, dtype=np.int64)) * np.dtype(dtype).itemsize
        if nbytes > MAX_ARRAY_BYTES:
            raise WireError(f"array {name} of {nbytes} bytes is over the limit")
        out = np.empty(shape, dtype=dtype)
        _read_into(stream, memoryview(out.reshape(-1).view(np.uint8)))
        arrays[name] = out
    return kind, fields, arrays
