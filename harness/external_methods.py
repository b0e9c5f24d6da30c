"""Methods that live in another Python environment (research code often pins an old PyTorch or
CUDA): a methods file names the environment's interpreter, and the harness starts the tracker's
process with it (``python -m trackers.worker`` there, the same frame protocol).

A methods file (TOML), one table per method::

    [old-method]
    python = "/opt/envs/old/bin/python"   # that environment's interpreter
    method = "old-method"                 # its name there (default: the table's name)
    description = "our 2023 tracker, PyTorch 1.13"

The other environment needs numpy, ppfbench's ``trackers`` and ``geometry`` packages (for
example ``pip install --no-deps -e PATH/TO/ppfbench`` there) and the method as an entry point of
the ``ppfbench.trackers`` group.
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass
from pathlib import Path


class MethodsFileError(ValueError):
    """A methods file that cannot be used; the message is one sentence."""


@dataclass(frozen=True)
class ExternalMethod:
    """One method of a methods file.

    Attributes:
        python: the other environment's interpreter (absolute path).
        method: the method's name in that environment.
        description: one line.
    """

    python: str
    method: str
    description: str = ""


def load_methods_file(path: str | os.PathLike) -> dict[str, ExternalMethod]:
    """The methods of a methods file, by the names ``--methods`` uses.

    Raises:
        MethodsFileError: a missing or malformed file, or an interpreter that is not there.
    """
    path = Path(path)
    try:
        tables = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise MethodsFileError(f"methods file {path} does not exist") from None
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise MethodsFileError(f"methods file {path} cannot be read: {exc}") from None
    out = {}
    for name, table in tables.items():
        if not isinstance(table, dict) or not isinstance(table.get("python"), str):
            raise MethodsFileError(f'{path}: [{name}] needs python = "/path/to/bin/python"')
        unknown = set(table) - {"python", "method", "description"}
        if unknown:
            raise MethodsFileError(
                f"{path}: [{name}] has unknown keys {', '.join(sorted(unknown))}"
            )
        python = Path(table["python"]).expanduser()
        python = python if python.is_absolute() else (path.parent / python)
        if not os.access(python, os.X_OK):
            raise MethodsFileError(f"{path}: [{name}]: {python} is not an executable interpreter")
        out[name] = ExternalMethod(
            str(python.absolute()),
            str(table.get("method", name)),
            str(table.get("description", "")),
        )
    return out
