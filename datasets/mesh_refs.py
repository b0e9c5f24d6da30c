"""Where a URDF's mesh reference points: a relative path, ``file://`` or ``package://``.

Robot descriptions written for ROS name their meshes ``package://NAME/meshes/link.stl``: the
file ``meshes/link.stl`` inside the package folder of package ``NAME``. A package folder is a
folder with a ``package.xml`` whose ``<name>`` is ``NAME`` (or, without a ``package.xml``, a
folder named ``NAME``). It is looked for in this order:

1. the URDF's own tree: the URDF's folder and each folder above it (a package's
   ``urdf/robot.urdf`` finds its own package);
2. the search path the user gives (``--package-path``, folders separated by ``:`` as in
   ``ROS_PACKAGE_PATH``): each folder is a package itself or holds packages up to
   :data:`SEARCH_DEPTH` levels below it.

PartNet-Mobility's ``textured_objs/x.obj`` references are relative to the URDF's folder.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from urllib.parse import unquote, urlparse

SEARCH_DEPTH = 3
"""How many folder levels below a search-path entry a ``package.xml`` is looked for."""

MESH_FORMATS = (".stl", ".obj", ".dae", ".glb", ".gltf", ".ply", ".off")
"""Mesh files the loader reads (through trimesh; ``.dae`` needs pycollada)."""


class MeshRefError(ValueError):
    """A mesh reference that does not lead to a file; the message is one sentence."""


def package_name(folder: Path) -> str | None:
    """The package a folder is: its ``package.xml``'s ``<name>``, or None without one."""
    manifest = folder / "package.xml"
    if not manifest.is_file():
        return None
    try:
        name = ET.parse(manifest).getroot().findtext("name")
    except ET.ParseError:
        return None
    return name.strip() if name else None


def _is_package(folder: Path, name: str) -> bool:
    declared = package_name(folder)
    return declared == name if declared is not None else folder.name == name


def find_package(name: str, urdf_path: Path, search_path: tuple[str, ...] = ()) -> Path | None:
    """The folder of package ``name`` for the URDF at ``urdf_path`` (see the module docstring),
    or None where there is none."""
    for folder in (urdf_path.parent.resolve(), *urdf_path.parent.resolve().parents):
        if _is_package(folder, name):
            return folder
    for entry in search_path:
        root = Path(entry).expanduser()
        if not root.is_dir():
            continue
        if _is_package(root, name):
            return root
        for depth in range(1, SEARCH_DEPTH + 1):
            for manifest in sorted(root.glob("/".join(["*"] * depth) + "/package.xml")):
                if package_name(manifest.parent) == name:
                    return manifest.parent
        if (root / name).is_dir():
            return root / name
    return None


def resolve_mesh_ref(ref: str, urdf_path: Path, search_path: tuple[str, ...] = ()) -> Path:
    """The file a ``<mesh filename=...>`` names.

    Args:
        ref: the attribute: ``package://NAME/REL``, ``file:///ABS`` or a path relative to the
            URDF's folder.
        urdf_path: the URDF file.
        search_path: folders holding packages, for ``package://`` references.

    Raises:
        MeshRefError: no such package, or no such file; one sentence.
    """
    if ref.startswith("package://"):
        name, _, rel = ref[len("package://") :].partition("/")
        folder = find_package(name, urdf_path, search_path)
        if folder is None:
            where = "the URDF's folders" + (
                f" or the package path {':'.join(search_path)}" if search_path else ""
            )
            raise MeshRefError(
                f"{urdf_path}: mesh {ref} names the package {name!r}, which is not in "
                f"{where} (give its parent folder with --package-path)"
            )
        path = folder / rel
    elif ref.startswith("file://"):
        path = Path(unquote(urlparse(ref).path))
    else:
        path = urdf_path.parent / ref
    if not path.is_file():
        raise MeshRefError(f"{urdf_path}: mesh {ref} is missing (looked for {path})")
    if path.suffix.lower() not in MESH_FORMATS:
        raise MeshRefError(
            f"{urdf_path}: mesh {ref} has the format {path.suffix!r}; readable: "
            f"{', '.join(MESH_FORMATS)}"
        )
    return path
