"""Where each dataset's objects come from: a procedural family, or a robot's URDF."""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from datasets.spec import ObjectSpec


@dataclass(frozen=True)
class Family:
    """A procedural object family: its categories, instances per category and builder."""

    categories: tuple[str, ...]
    n_instances: int
    make_object: Callable[[str, int], ObjectSpec]


def family(dataset: str) -> Family:
    """The procedural family of a dataset.

    Raises:
        ValueError: a dataset without procedural objects.
    """
    if dataset == "pm_videos":
        from datasets import procedural as module
    elif dataset == "reart_videos":
        from datasets.procedural import reart as module
    else:
        raise ValueError(f"dataset {dataset!r} has no procedural objects (give --urdf)")
    return Family(tuple(module.CATEGORIES), module.N_INSTANCES, module.make_object)


def resolve_urdf(urdf: str) -> str:
    """A URDF path, where ``package:relative/path`` names a file inside an installed package
    (e.g. ``mani_skill:assets/robots/panda/panda_v2.urdf``).

    Raises:
        ValueError: the package is not installed or the file does not exist.
    """
    if ":" in urdf and not Path(urdf).exists():
        package, rel = urdf.split(":", 1)
        spec = importlib.util.find_spec(package)
        if spec is None or spec.origin is None:
            raise ValueError(f"cannot find the package {package!r} for the URDF {urdf}")
        path = Path(spec.origin).parent / rel
    else:
        path = Path(urdf)
    if not path.is_file():
        what = "is a folder, not a URDF file" if path.is_dir() else "does not exist"
        raise ValueError(f"the URDF {path} {what}")
    return str(path.resolve())
