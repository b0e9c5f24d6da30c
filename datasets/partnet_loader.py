"""Load a PartNet-Mobility directory into an :class:`ArticulatedObject`.

The same code reads the real dataset and the procedural objects that ``datasets.procedural``
writes in its format. Links connected by fixed joints are merged into one rigid part; a part's
mesh is expressed in the frame of its root link (the link of the part nearest the URDF root).

Part order: the URDF root's part first, then the child part of every moving joint in the order
the joints appear in ``mobility.urdf`` (this is the part order of our tables; a slider+ part
takes its turn joint's place, and its slide is listed just before the turn).

A ``slider+`` part (a prismatic joint to a link without geometry, the helper, whose only child
hangs on a continuous or revolute joint) is one part with two joints, the slide then the turn,
both with the helper's parent part as parent (docs/PROTOCOL.md, "The kinematic tree").
"""

from __future__ import annotations

import dataclasses
import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from datasets.canonical_frames import canonical_turn
from datasets.mesh_refs import MeshRefError, resolve_mesh_ref
from datasets.part_names import name_parts
from datasets.render.base import MeshArrays
from geometry.joints import joint_motion
from geometry.rigid import apply, from_urdf_origin, make_pose

MOVING_TYPES = ("revolute", "prismatic")


class PartNetError(ValueError):
    """A PartNet-Mobility directory that cannot be loaded; the message is one sentence."""


@dataclass(frozen=True, eq=False)
class Part:
    """One rigid part.

    Attributes:
        name: the part's name (semantic label, made unique).
        root_link: the URDF link whose frame the mesh is expressed in.
        links: every URDF link merged into the part.
        mesh: the part's visual mesh, metres, in ``root_link``'s frame.
    """

    name: str
    root_link: str
    links: tuple[str, ...]
    mesh: MeshArrays


@dataclass(frozen=True, eq=False)
class Joint:
    """One moving joint between two parts.

    Attributes:
        name: the URDF joint name.
        type: ``"revolute"`` or ``"prismatic"`` (``continuous`` is read as revolute in [-pi, pi]).
        parent, child: part indices.
        parent_from_joint: (4, 4) float64, the joint frame in the parent part's root-link frame.
        axis: (3,) float64 unit vector in the joint frame.
        lower, upper: limits, radians or metres.
        velocity: the URDF's velocity limit (rad/s or m/s), when it gives one.
        slides_turn: the slide of a ``slider+`` part: the next joint (the part's turn) has the
            same parent and child, and its ``parent_from_joint`` is the turn's frame with this
            slide at rest; the child's link sits at
            ``Trans((q_s - rest_s) d_s) @ turn.parent_from_joint @ motion(q_t)``, ``d_s`` the
            slide's axis in the parent's root-link frame.
    """

    name: str
    type: str
    parent: int
    child: int
    parent_from_joint: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    velocity: float | None = None
    slides_turn: bool = False

    @property
    def rest(self) -> float:
        """The rest state: zero, or the nearest limit when zero is outside the limits."""
        return float(np.clip(0.0, self.lower, self.upper))


@dataclass(frozen=True, eq=False)
class ArticulatedObject:
    """An articulated object read from a PartNet-Mobility directory.

    Attributes:
        category: lowercase category name.
        instance_id: the directory's model id (its name, or meta.json's ``anno_id``).
        source_dir: the directory.
        urdf_path: its ``mobility.urdf``.
        parts: the parts, in table order.
        joints: the moving joints, in URDF order (a slider+ part's slide moved to just before
            its turn).
        merged_joints: moving joints merged into their parent part, name -> the state they
            are held at.
        unknown_labels: semantics labels the part-name table (:mod:`datasets.part_names`)
            does not know for this category; those parts are named by their labels.
        canonical_from_root: (3, 3) the quarter turn about z from the root frame to the
            category's canonical frame (:mod:`datasets.canonical_frames`; the identity for the
            procedural families and robots).
    """

    category: str
    instance_id: str
    source_dir: Path
    urdf_path: Path
    parts: tuple[Part, ...]
    joints: tuple[Joint, ...]
    merged_joints: dict[str, float] = field(default_factory=dict)
    unknown_labels: tuple[str, ...] = ()
    canonical_from_root: np.ndarray = field(default_factory=lambda: np.eye(3))

    @property
    def part_names(self) -> list[str]:
        return [p.name for p in self.parts]

    @property
    def rest_qpos(self) -> np.ndarray:
        """(J,) float64, every joint at its rest state."""
        return np.array([j.rest for j in self.joints], dtype=np.float64)

    @property
    def limits(self) -> np.ndarray:
        """(J, 2) float64, lower and upper limit of every joint."""
        return np.array([[j.lower, j.upper] for j in self.joints], dtype=np.float64)


def _floats(text: str | None, default: tuple[float, ...]) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=np.float64)
    return np.array([float(v) for v in text.split()], dtype=np.float64)


def _origin(el: ET.Element | None) -> np.ndarray:
    if el is None:
        return make_pose()
    return from_urdf_origin(_floats(el.get("xyz"), (0, 0, 0)), _floats(el.get("rpy"), (0, 0, 0)))


def collada_unit(path: Path) -> float:
    """Metres per unit of a COLLADA (``.dae``) file: its ``<asset><unit meter=...>``, 1 without
    one. Gazebo and rviz scale a URDF's DAE meshes by it (trimesh does not); its ``<up_axis>``
    is ignored, as rviz ignores it."""
    try:
        for _, el in ET.iterparse(path):
            if el.tag.rsplit("}", 1)[-1] == "unit" and el.get("meter") is not None:
                return float(el.get("meter"))
            if el.tag.rsplit("}", 1)[-1] == "asset":
                break
    except (ET.ParseError, ValueError) as exc:
        raise PartNetError(f"cannot read mesh {path}: {exc}") from exc
    return 1.0


def _load_mesh_file(path: Path, scale: np.ndarray) -> MeshArrays:
    """A mesh file's vertices (metres, times the URDF's ``scale``) and faces."""
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise PartNetError(f"cannot read mesh {path}: {exc}") from exc
    if path.suffix.lower() == ".dae":
        scale = scale * collada_unit(path)
    vertices = np.asarray(mesh.vertices, dtype=np.float64) * scale
    return MeshArrays(vertices, np.asarray(mesh.faces, dtype=np.int32))


def _concat(meshes: list[MeshArrays]) -> MeshArrays:
    vertices, faces, offset = [], [], 0
    for m in meshes:
        vertices.append(m.vertices)
        faces.append(m.faces + offset)
        offset += len(m.vertices)
    if not vertices:
        return MeshArrays(np.zeros((0, 3)), np.zeros((0, 3), np.int32))
    return MeshArrays(np.concatenate(vertices), np.concatenate(faces).astype(np.int32))


def _read_semantics(path: Path) -> dict[str, str]:
    labels: dict[str, str] = {}
    if path.exists():
        for line in path.read_text().splitlines():
            fields = line.split()
            if len(fields) >= 3:
                labels[fields[0]] = fields[2]
    return labels


def _category_of(directory: Path) -> str | None:
    meta = directory / "meta.json"
    if not meta.exists():
        return None
    try:
        return str(json.loads(meta.read_text()).get("model_cat", "")).lower() or None
    except json.JSONDecodeError as exc:
        raise PartNetError(f"{meta} is not valid JSON: {exc.msg}") from exc


def _part_mesh(
    robot: ET.Element,
    urdf_path: Path,
    members: tuple[str, ...],
    root_from_link: dict[str, np.ndarray],
    package_path: tuple[str, ...],
) -> MeshArrays:
    """The visual meshes of a part's links, in the part's root-link frame."""
    meshes = []
    for link in members:
        link_el = robot.find(f"link[@name='{link}']")
        for visual in link_el.findall("visual"):
            mesh_el = visual.find("geometry/mesh")
            if mesh_el is None:
                continue
            scale = _floats(mesh_el.get("scale"), (1, 1, 1))
            try:
                mesh_path = resolve_mesh_ref(mesh_el.get("filename", ""), urdf_path, package_path)
            except MeshRefError as exc:
                raise PartNetError(str(exc)) from None
            m = _load_mesh_file(mesh_path, scale)
            pose = root_from_link[link] @ _origin(visual.find("origin"))
            meshes.append(MeshArrays(apply(pose, m.vertices), m.faces))
    mesh = _concat(meshes)
    if len(mesh.faces) == 0:
        raise PartNetError(f"{urdf_path}: the part rooted at link {members[0]} has no visual mesh")
    return mesh


def _is_slider_helper(
    link: str,
    parent_of: dict[str, tuple[str, ET.Element]],
    children: dict[str, list[tuple[str, ET.Element]]],
    merged: dict[str, float],
) -> bool:
    """True for a link that a prismatic joint moves and whose only child hangs on a continuous
    or revolute joint, neither of them merged (PartNet-Mobility's ``slider+`` parts)."""
    if link not in parent_of or len(children[link]) != 1:
        return False
    slide, turn = parent_of[link][1], children[link][0][1]
    return (
        slide.get("type") == "prismatic"
        and turn.get("type") in ("continuous", "revolute")
        and not {slide.get("name"), turn.get("name")} & set(merged)
    )


def _has_mesh(robot: ET.Element, link: str) -> bool:
    """True for a link with at least one visual mesh."""
    link_el = robot.find(f"link[@name='{link}']")
    return link_el is not None and link_el.find("visual/geometry/mesh") is not None


def load_partnet(directory: str | Path, category: str | None = None) -> ArticulatedObject:
    """Read one PartNet-Mobility model directory.

    Args:
        directory: holds ``mobility.urdf`` (meshes referenced relative to it), optionally
            ``semantics.txt`` (part names) and ``meta.json`` (``model_cat``).
        category: our category name; defaults to meta.json's ``model_cat`` in lowercase.

    Raises:
        PartNetError: with one sentence saying what is missing or malformed.
    """
    directory = Path(directory)
    urdf_path = directory / "mobility.urdf"
    if not urdf_path.is_file():
        raise PartNetError(f"{directory} has no mobility.urdf (not a PartNet-Mobility model)")
    category = (category or _category_of(directory) or "").lower()
    if not category:
        raise PartNetError(f"{directory}: no category given and meta.json names none")
    labels = _read_semantics(directory / "semantics.txt")
    return load_urdf(urdf_path, category, directory.name, labels)


def load_urdf(
    urdf_path: str | Path,
    category: str,
    instance_id: str | None = None,
    labels: dict[str, str] | None = None,
    merge_joints: tuple[str, ...] = (),
    package_path: tuple[str, ...] = (),
) -> ArticulatedObject:
    """Read any URDF into an :class:`ArticulatedObject`.

    Args:
        urdf_path: the URDF file.
        category: our category name.
        instance_id: defaults to the URDF's file stem.
        labels: link name -> part name (PartNet-Mobility's semantics.txt); default link names.
        merge_joints: moving joints to treat as fixed at their rest state (for example a
            robot's finger joints, merged into its hand).
        package_path: folders holding ROS packages, for ``package://`` mesh references
            (:mod:`datasets.mesh_refs` says where a package is looked for).

    Raises:
        PartNetError: with one sentence saying what is missing or malformed.
    """
    urdf_path = Path(urdf_path)
    directory = urdf_path.parent
    labels = labels or {}
    if not urdf_path.is_file():
        raise PartNetError(f"{urdf_path} does not exist")
    try:
        robot = ET.parse(urdf_path).getroot()
    except ET.ParseError as exc:
        raise PartNetError(f"{urdf_path} is not valid XML: {exc}") from exc
    unknown = set(merge_joints) - {el.get("name") for el in robot.findall("joint")}
    if unknown:
        raise PartNetError(f"{urdf_path} has no joint named {sorted(unknown)[0]!r} to merge")

    link_names = [el.get("name") for el in robot.findall("link")]
    joints_el = robot.findall("joint")
    parent_of: dict[str, tuple[str, ET.Element]] = {}
    for el in joints_el:
        child, parent = el.find("child").get("link"), el.find("parent").get("link")
        if child not in link_names or parent not in link_names:
            raise PartNetError(f"{urdf_path}: joint {el.get('name')} names an unknown link")
        parent_of[child] = (parent, el)
    roots = [n for n in link_names if n not in parent_of]
    if len(roots) != 1:
        raise PartNetError(f"{urdf_path}: expected one root link, found {len(roots)}")

    # Walk the tree from the root: every link gets its part root and its pose in that frame.
    children: dict[str, list[tuple[str, ET.Element]]] = {n: [] for n in link_names}
    for el in joints_el:
        children[el.find("parent").get("link")].append((el.find("child").get("link"), el))
    merged: dict[str, float] = {}
    part_root = {roots[0]: roots[0]}
    root_from_link = {roots[0]: make_pose()}
    order = [roots[0]]
    stack = [roots[0]]
    while stack:
        link = stack.pop(0)
        for child, el in children[link]:
            jtype = el.get("type")
            if jtype == "fixed" or el.get("name") in merge_joints:
                part_root[child] = part_root[link]
                motion = make_pose()
                if jtype != "fixed":
                    merged[el.get("name")] = _rest_of(el, urdf_path)
                    motion = joint_motion(
                        "revolute" if jtype == "continuous" else jtype,
                        _axis_of(el, urdf_path),
                        np.zeros(3),
                        merged[el.get("name")],
                    )
                root_from_link[child] = root_from_link[link] @ _origin(el.find("origin")) @ motion
            elif jtype in (*MOVING_TYPES, "continuous"):
                part_root[child] = child
                root_from_link[child] = make_pose()
            else:
                raise PartNetError(f"{urdf_path}: joint type {jtype!r} is not supported")
            order.append(child)
            stack.append(child)

    # Parts: the root's part, then each moving joint's child part in URDF joint order; a
    # slider+ helper is not a part (its child is, with the helper's two joints).
    moving = [el for el in joints_el if el.get("type") != "fixed" and el.get("name") not in merged]
    helpers = {
        link
        for link in link_names
        if _is_slider_helper(link, parent_of, children, merged) and not _has_mesh(robot, link)
    }
    part_roots = [roots[0]] + [
        el.find("child").get("link") for el in moving if el.find("child").get("link") not in helpers
    ]
    parts = []
    for proot in part_roots:
        members = tuple(n for n in order if part_root[n] == proot)
        parts.append(
            (proot, members, _part_mesh(robot, urdf_path, members, root_from_link, package_path))
        )
    # A part's label: the semantic label of the first merged link that has one (PartNet's
    # "base" link has none).
    part_labels = [
        next((labels[n] for n in members if n in labels), None) for _, members, _ in parts
    ]
    parts = [Part(proot, proot, members, mesh) for proot, members, mesh in parts]

    index = {p.root_link: i for i, p in enumerate(parts)}
    joints = []
    for el in moving:
        parent_link, child_link = el.find("parent").get("link"), el.find("child").get("link")
        if child_link in helpers:
            continue  # a slider+ part's slide: made with its turn, below
        parent_from_joint = root_from_link[parent_link] @ _origin(el.find("origin"))
        if parent_link in helpers:
            parent_link, slide_el = parent_of[parent_link]
            slide = _joint(
                slide_el,
                urdf_path,
                index[part_root[parent_link]],
                index[child_link],
                root_from_link[parent_link] @ _origin(slide_el.find("origin")),
            )
            joints.append(dataclasses.replace(slide, slides_turn=True))
            helper_at_rest = slide.parent_from_joint @ joint_motion(
                "prismatic", slide.axis, np.zeros(3), slide.rest
            )
            parent_from_joint = helper_at_rest @ _origin(el.find("origin"))
        parent = index[part_root[parent_link]]
        joints.append(_joint(el, urdf_path, parent, index[child_link], parent_from_joint))
    frames = _rest_frames(parts, joints)
    centroids = _rest_centroids(parts, frames)
    canonical_from_root = _canonical_from_root(category, frames, centroids, joints)
    names, unknown = _part_names(
        category, parts, part_labels, bool(labels), centroids @ canonical_from_root.T
    )
    parts = [dataclasses.replace(p, name=name) for p, name in zip(parts, names, strict=True)]
    return ArticulatedObject(
        category,
        instance_id or urdf_path.stem,
        directory,
        urdf_path,
        tuple(parts),
        tuple(joints),
        merged_joints=merged,
        unknown_labels=tuple(unknown),
        canonical_from_root=canonical_from_root,
    )


def _joint(
    el: ET.Element, urdf_path: Path, parent: int, child: int, parent_from_joint: np.ndarray
) -> Joint:
    """The :class:`Joint` of one moving URDF joint between two parts (indices)."""
    lower, upper = _limits_of(el, urdf_path)
    limit = el.find("limit")
    velocity = limit.get("velocity") if limit is not None else None
    return Joint(
        name=el.get("name"),
        type="revolute" if el.get("type") == "continuous" else el.get("type"),
        parent=parent,
        child=child,
        parent_from_joint=parent_from_joint,
        axis=_axis_of(el, urdf_path),
        lower=lower,
        upper=upper,
        velocity=float(velocity) if velocity is not None else None,
    )


def _part_names(
    category: str,
    parts: list[Part],
    labels: list[str | None],
    map_labels: bool,
    centroids: np.ndarray,
) -> tuple[list[str], list[str]]:
    """Each part's name and the labels the part-name table does not know.

    With ``map_labels`` (a PartNet-Mobility model) the table of :mod:`datasets.part_names`
    names the labelled parts (its orders read from ``centroids``, (K, 3), the parts' rest
    centroids in the canonical frame); a part it leaves
    unnamed is called by its label, else by its root link, and a name shared by several parts
    is numbered (``drawer_0`` ...)."""
    mapped: list[str | None] = [None] * len(parts)
    unknown: list[str] = []
    if map_labels:
        mapped, unknown = name_parts(category, labels, centroids)
    bases = [m or label or p.root_link for m, label, p in zip(mapped, labels, parts, strict=True)]
    seen: dict[str, int] = {}
    names = []
    for base, m in zip(bases, mapped, strict=True):
        numbered = m is None and bases.count(base) > 1
        names.append(f"{base}_{seen.get(base, 0)}" if numbered else base)
        seen[base] = seen.get(base, 0) + 1
    return names, unknown


def _rest_frames(parts: list[Part], joints: list[Joint]) -> dict[int, np.ndarray]:
    """Part index -> (4, 4) ``root_from_part`` (root-link frames) at the rest state."""
    root_from_part: dict[int, np.ndarray] = {0: make_pose()}
    while len(root_from_part) < len(parts):
        grown = False
        for j in joints:
            if j.slides_turn:
                continue  # the part's turn joint, next, is expressed at the slide's rest
            if j.parent in root_from_part and j.child not in root_from_part:
                motion = joint_motion(j.type, j.axis, np.zeros(3), j.rest)
                root_from_part[j.child] = root_from_part[j.parent] @ j.parent_from_joint @ motion
                grown = True
        if not grown:
            break
    return root_from_part


def _rest_centroids(parts: list[Part], frames: dict[int, np.ndarray]) -> np.ndarray:
    """(K, 3) float64: each part's mean mesh vertex in the root frame at the rest state."""
    return np.array(
        [
            apply(frames.get(i, make_pose()), p.mesh.vertices.mean(axis=0)[None])[0]
            for i, p in enumerate(parts)
        ]
    )


def _canonical_from_root(
    category: str, frames: dict[int, np.ndarray], centroids: np.ndarray, joints: list[Joint]
) -> np.ndarray:
    """(3, 3) the quarter turn about z from the root frame to the canonical frame
    (:mod:`datasets.canonical_frames`), from the rest frames and centroids of the parts."""
    joint_frames = [frames.get(j.parent, make_pose()) @ j.parent_from_joint for j in joints]
    return canonical_turn(
        category,
        centroids,
        np.array([f[:3, 3] for f in joint_frames]).reshape(-1, 3),
        np.array([f[:3, :3] @ j.axis for f, j in zip(joint_frames, joints, strict=True)]).reshape(
            -1, 3
        ),
        [j.type for j in joints],
    )


def _axis_of(el: ET.Element, urdf_path: Path) -> np.ndarray:
    axis = _floats(el.find("axis").get("xyz") if el.find("axis") is not None else None, (1, 0, 0))
    if np.linalg.norm(axis) < 1e-12:
        raise PartNetError(f"{urdf_path}: joint {el.get('name')} has a zero axis")
    return axis / np.linalg.norm(axis)


def _limits_of(el: ET.Element, urdf_path: Path) -> tuple[float, float]:
    if el.get("type") == "continuous":
        return -np.pi, np.pi
    limit = el.find("limit")
    if limit is None or limit.get("lower") is None or limit.get("upper") is None:
        raise PartNetError(f"{urdf_path}: joint {el.get('name')} has no limits")
    lower, upper = float(limit.get("lower")), float(limit.get("upper"))
    if not lower <= upper:
        raise PartNetError(f"{urdf_path}: joint {el.get('name')} has lower > upper")
    return lower, upper


def _rest_of(el: ET.Element, urdf_path: Path) -> float:
    lower, upper = _limits_of(el, urdf_path)
    return float(np.clip(0.0, lower, upper))
