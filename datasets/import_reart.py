"""Import annotated real RGB-D sequences (ReArt / AKB-48 annotation style) into a ppfbench store.

The real annotations come without the meshes the PROTOCOL.md part frames are defined by, so the
part boxes here are **estimates**: each part's box is the tight axis-aligned box, in the
canonical frame, of every observed point of the part in every frame (each frame's points moved
into the canonical frame by that frame's link transformation). A part seen from one side only
gets a box of what was seen; depth outliers inside a link's polygon (mixed pixels at edges)
inflate its box. The rest state is the first frame's joint state: the canonical frame is the
root link's frame in frame 0, and every joint state is relative to frame 0 (so it is 0 there).

Input layout (what is read; every other key and file is ignored)::

    ROOT/
      urdf_metas.json                  joints, shared by every sequence without its own
      camera_intrinsic.json            optional intrinsics fallback (Open3D layout, see below)
      <sequence>/                      one video per sub-directory holding annotations/
        urdf_metas.json                optional; replaces ROOT's for this sequence
        camera_intrinsic.json          optional; replaces ROOT's for this sequence
        annotations/<frame>.json       one per frame, in file-name order
        <depth PNGs>                   wherever the frames' depth_path say

Sub-directories of ROOT without ``annotations/`` are skipped (listed in the returned summary).

A frame's JSON (``annotations/000000.json``)::

    {
      "depth_path": "depth/000000.png",  # relative to the sequence directory, else to ROOT;
                                         # a 16-bit single-channel PNG, 0 = no depth
      "depth_scale": 0.001,              # optional: metres per depth unit (default millimetres)
      "color_path": "color/000000.png",  # optional, not read (the store holds no colour)
      "width": 640, "height": 480,       # must be the depth PNG's size
      "intrinsics": [[fx, 0, cx], [0, fy, cy], [0, 0, 1]],
      "timestamp": 0.033,                # optional seconds; in every frame or in none
      "fps": 30,                         # optional; 30 when no frame gives it
      "camera_pose": 4x4,                # optional world_from_camera (metres); every frame or
                                         # none (then identity); "world_from_camera" also read
      "instances": [{                    # exactly one: a sequence shows one object
        "category": "box",               # optional (also "category_name")
        "urdf_id": 3,                    # optional: picks the urdf_metas entry with this "id"
        "links": [{
          "link_name": "base_link",      # or "name"
          "transformation": 4x4,         # camera_from_link, metres, rigid
          "segmentation": [[x, y], ...]  # the link's visible region, see below
        }, ...]
      }]
    }

Intrinsics, first found of: ``intrinsics`` as a 3x3 list, a flat row-major list of 9, or an
object with ``fx``, ``fy``, ``cx``, ``cy``; top-level ``fx``, ``fy``, ``cx``, ``cy``; the
sequence's then ROOT's ``camera_intrinsic.json`` (Open3D: ``width``, ``height`` and
``intrinsic_matrix``, 9 numbers column-major). They must not change within a sequence; a non-zero
skew is refused. Pixel coordinates (intrinsics and polygons) follow OpenCV: the centre of pixel
(column u, row v) is at (u, v). ppfbench puts it at (u + 0.5, v + 0.5) (geometry/camera.py), so
the stored ``cx``, ``cy`` are the given ones plus 0.5.

Segmentation: one polygon ``[[x, y], ...]``, several ``[[[x, y], ...], ...]``, or COCO's flat
``[[x1, y1, x2, y2, ...], ...]`` (x = column, y = row, pixels). A link's region is the union of its
polygons, each filled even-odd; a pixel belongs to a polygon when its centre is inside. Where two
links' polygons overlap, the link listed later in ``links`` wins. The instance mask is the union
of all links' regions.

``urdf_metas.json``: ``{"urdf_metas": [entry, ...]}`` (ReArt), a list of entries, or one entry.
Empty entries are skipped. The entry used: the one whose ``id`` equals the instance's
``urdf_id``, else the only one. An entry (each list has one item per joint, ``j``)::

    joint_xyz      [[x, y, z], ...]   joint origin in the parent link's frame, metres (URDF)
    joint_rpy      [[r, p, y], ...]   joint origin rotation, radians, URDF fixed-axis rpy
    joint_types    ["revolute" | "continuous" | "prismatic" | "fixed" | 0 | 1, ...]
                                       (also "types"; codes: 0 revolute, 1 prismatic)
    joint_parents  [link, ...]        (also "parents") link names, or 0-based indices into
    joint_children [link, ...]        (also "children") "link_names", else into the links of
                                       the sequence's first frame
    joint_axis     [[x, y, z], ...]   optional (also "axis"): the axis in the joint frame;
                                       default the joint frame's x axis (URDF's default)
    joint_limits   [[lo, hi] | null, ...]  optional (also "limits"), radians / metres, in the
                                       URDF's joint coordinates
    joint_names    [name, ...]        optional (also "names"); default "joint_<j>"
    link_names     [name, ...]        optional, for integer parents / children
    category       name               optional, used when the frames name none

With no joints the object must have one link. Links joined by a fixed joint form one part (the
fixed joint must indeed hold them rigid). Part order: the root link's part, then the child part
of every moving joint in joint order; a part is named after its root link.

Joint state and axis: URDF semantics, child link frame = joint frame moved by the joint
(rotation by q about the axis, or translation q along it). The axis stored (in the parent part's
frame, as datasets/part_frames.py computes it) must agree within 10 degrees with the motion the
link transformations show, when they show enough of it; otherwise the input is refused (give
``joint_axis``). The joint state is read from the part poses as the scoring reads it
(metrics.joint_errors), relative to frame 0. ``lower`` / ``upper``: the given limits minus the
URDF state of frame 0 (read from the joint origin), widened to hold every observed state; without
limits, the observed range.

Everything is validated before anything is written, and the store is written to a temporary
directory beside ``out`` and renamed into place, so an input that fails (even while the depth is
decoded) leaves ``out`` as it was.

The importer's parts, one job each: :mod:`datasets.reart_json` (checked JSON values),
:mod:`datasets.reart_frames` (a frame's annotation), :mod:`datasets.reart_urdf` (the joints and
the part grouping), :mod:`datasets.reart_sequence` (a sequence directory),
:mod:`datasets.reart_observations` (depth, part ids, back-projected and sampled points),
:mod:`datasets.reart_kinematics` (joint checks, part frames, poses, joint states),
:mod:`datasets.reart_video` (one sequence as one store video), :mod:`datasets.reart_errors`
(the error) and this module (the store).
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from datasets.reart_errors import ReartImportError, fail
from datasets.reart_kinematics import check_joint
from datasets.reart_sequence import ANNOTATIONS, parse_sequence, sequence_dirs
from datasets.reart_video import build_video
from datasets.splits import TEST_FRACTION, split_instances
from datasets.store import create_store, is_ppfbench_store, write_video
from datasets.video_ids import video_id
from infra.provenance import package_version
from infra.storage import Location, output_problem

DATASET = "reart_real"

ImportError_ = ReartImportError


def import_reart(
    root: Path,
    out: Path,
    n_points: int = 3072,
    seed: int = 0,
    test_fraction: float = TEST_FRACTION,
    overwrite: bool = False,
) -> dict:
    """Import every sequence under ``root`` as one video of a new store at ``out``.

    Args:
        root: the input directory (layout in the module docstring).
        out: the store to write (a local directory).
        n_points: points sampled per frame.
        seed: seeds the point sampling (per sequence, by category and sequence name).
        test_fraction: share of each category's sequences in the test split.
        overwrite: replace an existing ``out``.

    Returns:
        A summary: ``store``, ``videos`` (ids in order), ``frames``, ``skipped`` (sub-directories
        without annotations), ``depth_beyond_range_px`` (depth beyond the store's 6.5535 m,
        stored as 0) and ``joint_checks`` (per video, what the axis check measured).

    Raises:
        ReartImportError: input that cannot be imported (``out`` is then left as it was).
    """
    root, out = Path(root), Path(out)
    if isinstance(n_points, bool) or not isinstance(n_points, int) or n_points < 1:
        fail(f"n_points must be a positive integer, not {n_points!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        fail(f"seed must be a whole number of at least 0, not {seed!r}")
    if not 0.0 <= test_fraction <= 1.0:
        fail(f"test_fraction must lie in [0, 1], not {test_fraction!r}")
    if not root.is_dir():
        fail(f"{root} is not a directory")
    problem = output_problem(
        Location.of(out),
        [("the input", Location.of(root))],
        overwrite,
        "ppfbench store",
        is_ppfbench_store,
    )
    if problem:
        fail(problem)
    if out.exists() and not overwrite:
        if out.is_dir() and any(out.iterdir()) and not is_ppfbench_store(out):
            fail(f"{out} exists and is not a ppfbench store; choose another output folder")
        fail(f"{out} exists; pass --overwrite to replace it")
    if not out.parent.is_dir():
        fail(f"cannot write {out}: {out.parent} is not a directory")

    seq_dirs, skipped = sequence_dirs(root)
    if not seq_dirs:
        fail(f"{root} has no sequence directory (a sub-directory holding {ANNOTATIONS}/)")
    cache: dict = {}
    sequences = [parse_sequence(d, root, cache) for d in seq_dirs]
    checks = {
        video_id(s.category, s.name, 0): [check_joint(s, jt) for jt in s.joints] for s in sequences
    }

    by_category: dict[str, list[str]] = {}
    for s in sequences:
        by_category.setdefault(s.category, []).append(s.name)
    splits = {c: split_instances(c, names, test_fraction) for c, names in by_category.items()}
    split_of = {(c, n): name for c, sp in splits.items() for name in sp for n in sp[name]}
    planned = [video_id(s.category, s.name, 0) for s in sequences]
    if len(set(planned)) != len(planned):
        fail(f"{root}: two sequences give the same video id")

    root_attrs = {
        "dataset": DATASET,
        "config": {
            "importer": "reart",
            "root": str(root),  # as given: the store holds no path this machine made
            "n_points": n_points,
            "seed": seed,
            "test_fraction": test_fraction,
        },
        "seed": seed,
        "package_version": package_version(),
        "splits": splits,
        "videos_planned": planned,
    }
    beyond = 0
    with _staged_store(out, root_attrs) as tmp:
        for s, vid in zip(sequences, planned, strict=True):
            video = build_video(s, n_points, seed, split_of[(s.category, s.name)], vid)
            beyond += video.depth_beyond_range_px
            write_video(tmp, vid, video.attrs, video.obs, video.gt)
    return {
        "store": str(out),
        "videos": planned,
        "frames": sum(len(s.frames) for s in sequences),
        "skipped": skipped,
        "depth_beyond_range_px": beyond,
        "joint_checks": checks,
    }


@contextmanager
def _staged_store(out: Path, root_attrs: dict) -> Iterator[Path]:
    """A new store in a temporary directory beside ``out``, to write the videos into; marked
    complete and renamed to ``out`` (replacing it) when the block ends without an error, removed
    whatever happens."""
    tmp = out.parent / f".{out.name}.importing-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        store = create_store(tmp, root_attrs)
        yield tmp
        store.attrs["complete"] = True
        if out.is_dir():
            shutil.rmtree(out)
        elif out.exists():
            out.unlink()
        os.replace(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


__all__ = ["ImportError_", "ReartImportError", "import_reart"]
