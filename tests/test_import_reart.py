"""The ReArt / AKB-48 style importer on a small analytic scene: a box base and a hinged lid.

Two sequences of 4 frames, 160x120 pixels. Each part is a planar rectangle at a known pose;
depth is ray-cast analytically (millimetre PNGs), segmentations are the rectangles' projected
corners, link transformations follow the URDF joint (origin, then rotation about the axis).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy.spatial.transform import Rotation

from datasets.import_reart import ReartImportError, import_reart
from datasets.reart_observations import fill_polygon
from datasets.store import open_store
from geometry.joints import joint_motion
from geometry.rigid import apply, from_urdf_origin, invert, make_pose

W, H = 160, 120
FX = FY = 150.0
CX, CY = 79.5, 59.5  # OpenCV convention: pixel centres at integer coordinates
BASE_HALF = (0.1, 0.05)  # base rectangle, centred on the base link's origin, plane z = 0
HINGE = (0.0, -0.05, 0.0)  # the lid's hinge (top edge of the base), along the base's x axis
LID_SIZE = (0.2, 0.08)  # lid: x in [-0.1, 0.1], y in [-0.08, 0] of the hinge frame at q = 0
WALL_M = 1.2
MARGIN_M = 0.002  # rectangles rendered this much larger than their polygons (no tie pixels)

SEQUENCES = {
    # name: (URDF rpy of the joint origin, joint axis in the joint frame or None, angles deg)
    "seq_a": ((0.0, 0.0, 0.0), None, [10.0, 20.0, 35.0, 55.0]),
    "seq_b": ((0.0, 0.0, math.pi / 2), [0.0, -1.0, 0.0], [10.0, 5.0, 30.0, 45.0]),
}


def _camera_from_base(t: int, seq: str) -> np.ndarray:
    s = 1.0 if seq == "seq_a" else -1.0
    rot = Rotation.from_euler("xyz", [-25.0 + 3 * t, s * (5.0 * t - 5.0), 2.0 * t], degrees=True)
    return make_pose(rot.as_matrix(), [0.01 * t * s, 0.03, 0.6 + 0.02 * t])


def _lid_corners_hinge() -> np.ndarray:
    w, h = LID_SIZE
    x = w / 2
    return np.array([[-x, 0.0, 0.0], [x, 0.0, 0.0], [x, -h, 0.0], [-x, -h, 0.0]])


def _base_corners() -> np.ndarray:
    a, b = BASE_HALF
    return np.array([[-a, -b, 0.0], [a, -b, 0.0], [a, b, 0.0], [-a, b, 0.0]])


def _project(points: np.ndarray) -> list[list[float]]:
    return [[FX * x / z + CX, FY * y / z + CY] for x, y, z in points]


def _render(rects: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """Depth (H, W) metres of rectangles given as (camera_from_rect, corners in its z=0 plane)."""
    u, v = np.meshgrid(np.arange(W, dtype=float), np.arange(H, dtype=float))
    rays = np.stack([(u - CX) / FX, (v - CY) / FY, np.ones_like(u)], axis=-1)
    depth = np.full((H, W), WALL_M)
    for pose, corners in rects:
        n, c = pose[:3, 2], pose[:3, 3]
        with np.errstate(divide="ignore"):
            t = (n @ c) / (rays @ n)
        local = apply(invert(pose), rays.reshape(-1, 3) * t.reshape(-1, 1)).reshape(H, W, 3)
        lo, hi = corners.min(axis=0) - MARGIN_M, corners.max(axis=0) + MARGIN_M
        inside = (local[..., 0] >= lo[0]) & (local[..., 0] <= hi[0])
        inside &= (local[..., 1] >= lo[1]) & (local[..., 1] <= hi[1]) & (t > 0)
        depth = np.where(inside & (t < depth), t, depth)
    return depth


def _truth(seq: str) -> dict:
    rpy, axis, angles = SEQUENCES[seq]
    origin = from_urdf_origin(HINGE, rpy)
    axis_j = np.array(axis if axis is not None else [1.0, 0.0, 0.0])
    q = np.radians(angles)
    base = [_camera_from_base(t, seq) for t in range(len(q))]
    lid = [
        b @ origin @ joint_motion("revolute", axis_j, np.zeros(3), qt)
        for b, qt in zip(base, q, strict=True)
    ]
    lid_corners = _lid_corners_hinge() @ origin[:3, :3]  # R^T applied: corners in the lid frame
    return {"q": q, "base": base, "lid": lid, "lid_corners": lid_corners}


def _write_fixture(root: Path) -> None:
    root.mkdir()
    (root / "meshes").mkdir()  # not a sequence: skipped
    (root / "urdf_metas.json").write_text(
        json.dumps(
            {
                "urdf_metas": [
                    [],
                    {
                        "id": 7,
                        "joint_xyz": [list(HINGE)],
                        "joint_rpy": [list(SEQUENCES["seq_a"][0])],
                        "joint_types": ["revolute"],
                        "joint_parents": [0],
                        "joint_children": [1],
                        "link_names": ["base", "lid"],
                        "joint_limits": [[0.0, math.pi / 2]],
                        "joint_names": ["hinge"],
                    },
                ]
            }
        )
    )
    for seq in SEQUENCES:
        truth = _truth(seq)
        seq_dir = root / seq
        (seq_dir / "annotations").mkdir(parents=True)
        (seq_dir / "depth").mkdir()
        if seq == "seq_b":
            (seq_dir / "urdf_metas.json").write_text(
                json.dumps(
                    [
                        {
                            "joint_xyz": [list(HINGE)],
                            "joint_rpy": [list(SEQUENCES["seq_b"][0])],
                            "types": [0],
                            "parents": ["base"],
                            "children": ["lid"],
                            "axis": [SEQUENCES["seq_b"][1]],
                            "category": "Box",
                        }
                    ]
                )
            )
        for t in range(len(truth["q"])):
            base, lid = truth["base"][t], truth["lid"][t]
            depth = _render([(base, _base_corners()), (lid, truth["lid_corners"])])
            Image.fromarray(np.round(depth * 1000).astype(np.uint16)).save(
                seq_dir / "depth" / f"{t:06d}.png"
            )
            base_poly = _project(apply(base, _base_corners()))
            lid_poly = _project(apply(lid, truth["lid_corners"]))
            frame = {
                "color_path": f"color/{t:06d}.png",
                "depth_path": f"depth/{t:06d}.png",
                "width": W,
                "height": H,
            }
            base_link = {"link_name": "base", "transformation": base.tolist()}
            lid_link = {"name": "lid", "transformation": lid.tolist()}
            if seq == "seq_a":
                frame["intrinsics"] = [[FX, 0, CX], [0, FY, CY], [0, 0, 1]]
                base_link["segmentation"] = base_poly
                lid_link["segmentation"] = lid_poly
                frame["instances"] = [{"category": "Box", "urdf_id": 7, "links": []}]
                frame["instances"][0]["links"] = [base_link, lid_link]
            else:
                frame.update(fx=FX, fy=FY, cx=CX, cy=CY, timestamp=0.1 * t, fps=10)
                frame["camera_pose"] = make_pose(
                    Rotation.from_euler("z", 10 * t, degrees=True).as_matrix(), [t, 0, 1]
                ).tolist()
                base_link["segmentation"] = [base_poly]
                p = lid_poly  # COCO flat lists: the lid as two triangles
                lid_link["segmentation"] = [
                    [*p[0], *p[1], *p[2]],
                    [*p[0], *p[2], *p[3]],
                ]
                frame["instances"] = [{"links": [lid_link, base_link]}]
            (seq_dir / "annotations" / f"{t:06d}.json").write_text(json.dumps(frame))


@pytest.fixture
def reart_root(tmp_path) -> Path:
    root = tmp_path / "reart"
    _write_fixture(root)
    return root


def test_polygon_fill_counts_pixel_centres():
    square = np.array([[1.0, 1.0], [4.0, 1.0], [4.0, 4.0], [1.0, 4.0]])
    mask = fill_polygon(square, 8, 8)
    assert mask.sum() == 9 and mask[1:4, 1:4].all()
    triangle = np.array([[0.5, 0.5], [6.5, 0.5], [0.5, 6.5]])
    assert fill_polygon(triangle, 8, 8).sum() == 15  # centres with u, v >= 1 and u + v < 7


def test_import_recovers_poses_extents_and_joint_states(reart_root, tmp_path):
    out = tmp_path / "reart.zarr"
    summary = import_reart(reart_root, out, n_points=256, seed=3)
    assert summary["videos"] == ["box-seq_a-00", "box-seq_b-00"]
    assert summary["skipped"] == ["meshes"] and summary["frames"] == 8
    store = open_store(out)
    assert store.attrs["dataset"] == "reart_real" and store.attrs["complete"]
    assert store.attrs["config"]["root"] == str(reart_root)  # as given, not resolved
    split = store.attrs["splits"]["box"]
    assert sorted(split["train"] + split["test"]) == ["seq_a", "seq_b"] and len(split["test"]) == 1

    for vid, seq in zip(summary["videos"], SEQUENCES, strict=True):
        truth = _truth(seq)
        attrs = store.video(vid).to_attrs()
        obs, gt = store.observations(vid), store.ground_truth(vid)
        assert attrs["parts"] == ["base", "lid"] and attrs["renderer"] == "real (imported)"
        assert attrs["intrinsics"]["cx"] == CX + 0.5 and attrs["intrinsics"]["cy"] == CY + 0.5
        (joint,) = attrs["joints"]
        assert set(joint) == {
            "name", "type", "parent", "child", "axis_direction", "axis_point", "lower", "upper",
        }  # fmt: skip
        assert (joint["type"], joint["parent"], joint["child"]) == ("revolute", 0, 1)

        poses, extents = gt["poses"][:], gt["extents"][:]
        points, labels = obs["points"][:], gt["part_labels"][:]
        assert np.array_equal(obs["mask"][:], gt["part_id_image"][:] >= 0)
        for t in range(4):
            for k in range(2):
                local = apply(invert(poses[t, k]), points[t][labels[t] == k].astype(np.float64))
                assert len(local) > 20
                assert np.all(np.abs(local) <= extents[t, k] / 2 + 0.002)

        # Joint states relative to frame 0, and the limits moved by the URDF state of frame 0.
        q = truth["q"] - truth["q"][0]
        assert np.degrees(np.abs(gt["joint_states"][:, 0] - q)).max() < 0.5
        if seq == "seq_a":
            assert joint["lower"] == pytest.approx(-truth["q"][0], abs=1e-6)
            assert joint["upper"] == pytest.approx(math.pi / 2 - truth["q"][0], abs=1e-6)
        else:
            assert (joint["lower"], joint["upper"]) == pytest.approx((q.min(), q.max()), abs=1e-6)

        # Part axes are the canonical (base link, frame 0) axes; the hinge is the base's x axis.
        base0 = truth["base"][0]
        assert np.allclose(joint["axis_direction"], [1, 0, 0], atol=1e-6)
        centre = apply(invert(base0), poses[0, 0, :3, 3][None])[0]
        assert np.allclose((np.array(joint["axis_point"]) + centre)[1:], HINGE[1:], atol=1e-6)
        for t in range(4):
            rot_lid = truth["base"][t][:3, :3] @ Rotation.from_rotvec([q[t], 0, 0]).as_matrix()
            assert np.allclose(poses[t, 0, :3, :3], truth["base"][t][:3, :3], atol=1e-9)
            assert np.allclose(poses[t, 1, :3, :3], rot_lid, atol=1e-9)

        # Part origins: the rectangles' centres (checks the pixel-centre convention: half a
        # pixel is 2 mm here).
        for t in range(4):
            lid_centre = apply(truth["lid"][t], truth["lid_corners"]).mean(axis=0)
            assert np.linalg.norm(poses[t, 0, :3, 3] - truth["base"][t][:3, 3]) < 0.001
            assert np.linalg.norm(poses[t, 1, :3, 3] - lid_centre) < 0.001

        # Estimated boxes: the rectangles' canonical boxes, within about a pixel's footprint.
        a0 = truth["q"][0]
        want = [[0.2, 0.1, 0.0], [0.2, 0.08 * math.cos(a0), 0.08 * math.sin(a0)]]
        assert np.allclose(extents[0], want, atol=0.01)

        # the joints' file, named relative to the input directory (seq_b has its own)
        own = {"seq_a": "urdf_metas.json", "seq_b": "seq_b/urdf_metas.json"}[seq]
        assert attrs["source"]["urdf_metas"] == own
        if seq == "seq_a":
            assert np.allclose(obs["timestamps"][:], np.arange(4) / 30.0)
            assert np.allclose(gt["camera_poses"][:], np.eye(4))
        else:
            assert attrs["fps"] == 10 and np.allclose(obs["timestamps"][:], [0, 0.1, 0.2, 0.3])
            assert np.allclose(gt["camera_poses"][2, :3, 3], [2, 0, 1])


def test_prismatic_joint_fixed_link_and_intrinsics_file(tmp_path):
    """A drawer-like slide (prismatic) with a knob fixed to it; intrinsics from Open3D's file."""
    root, seq_dir = tmp_path / "slide", tmp_path / "slide" / "only"
    (seq_dir / "annotations").mkdir(parents=True)
    (seq_dir / "depth").mkdir()
    knob_origin = from_urdf_origin([0.02, -0.04, 0.0], [0.0, 0.0, 0.5])
    (root / "urdf_metas.json").write_text(
        json.dumps(
            {
                "joint_xyz": [list(HINGE), knob_origin[:3, 3].tolist()],
                "joint_rpy": [[0, 0, 0], [0, 0, 0.5]],
                "joint_types": ["prismatic", "fixed"],
                "joint_parents": ["base", "lid"],
                "joint_children": ["lid", "knob"],
                "joint_limits": [[-0.1, 0.1], None],
            }
        )
    )
    k = [FX, 0, 0, 0, FY, 0, CX, CY, 1]  # column-major
    (seq_dir / "camera_intrinsic.json").write_text(
        json.dumps({"width": W, "height": H, "intrinsic_matrix": k})
    )
    slide = np.array([0.0, 0.01, 0.03, 0.05])
    knob_corners = np.array(
        [[-0.01, -0.01, 0], [0.01, -0.01, 0], [0.01, 0.01, 0], [-0.01, 0.01, 0]]
    )
    for t, d in enumerate(slide):
        base = _camera_from_base(t, "seq_a")
        lid = (
            base
            @ from_urdf_origin(HINGE, [0, 0, 0])
            @ joint_motion("prismatic", [1, 0, 0], np.zeros(3), d)
        )
        knob = lid @ knob_origin
        depth = _render([(base, _base_corners()), (lid, _lid_corners_hinge())])
        Image.fromarray(np.round(depth * 1000).astype(np.uint16)).save(
            seq_dir / "depth" / f"{t}.png"
        )
        links = [
            (name, pose, _project(apply(pose, corners)))
            for name, pose, corners in (
                ("base", base, _base_corners()),
                ("lid", lid, _lid_corners_hinge()),
                ("knob", knob, knob_corners),
            )
        ]
        frame = {
            "depth_path": f"depth/{t}.png",
            "width": W,
            "height": H,
            "instances": [
                {
                    "links": [
                        {"link_name": n, "transformation": pose.tolist(), "segmentation": poly}
                        for n, pose, poly in links
                    ]
                }
            ],
        }
        (seq_dir / "annotations" / f"{t:03d}.json").write_text(json.dumps(frame))
    out = tmp_path / "slide.zarr"
    import_reart(root, out, n_points=128)
    store = open_store(out)
    (vid,) = store.video_ids
    attrs, gt = store.video(vid).to_attrs(), store.ground_truth(vid)
    assert attrs["category"] == "slide" and attrs["parts"] == ["base", "lid"]
    assert attrs["intrinsics"]["cx"] == CX + 0.5
    (joint,) = attrs["joints"]
    assert joint["type"] == "prismatic" and np.allclose(joint["axis_direction"], [1, 0, 0])
    assert np.abs(gt["joint_states"][:, 0] - slide).max() < 1e-6
    assert (joint["lower"], joint["upper"]) == pytest.approx((-0.1, 0.1))
    assert not (gt["part_id_image"][:] == 2).any()  # the knob's pixels belong to the lid
    assert np.allclose(gt["poses"][:, 1, :3, :3], gt["poses"][:, 0, :3, :3])


def _edit_json(path: Path, edit) -> None:
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))


def _drop_lid(data):
    data["instances"][0]["links"] = [
        link for link in data["instances"][0]["links"] if link.get("link_name") != "lid"
        and link.get("name") != "lid"
    ]  # fmt: skip


@pytest.mark.parametrize(
    ("case", "named", "words"),
    [
        ("no_urdf_metas", "seq_a", "urdf_metas.json"),
        ("no_links", "seq_b/annotations/000002.json", "'links'"),
        ("no_depth_file", "seq_a/annotations/000001.json", "depth_path"),
        ("missing_link", "seq_b/annotations/000003.json", "'lid'"),
        ("wrong_axis", "seq_b/urdf_metas.json", "joint_axis"),
    ],
)
def test_bad_input_is_refused_and_nothing_is_written(reart_root, tmp_path, case, named, words):
    if case == "no_urdf_metas":
        (reart_root / "urdf_metas.json").unlink()
    elif case == "no_links":
        _edit_json(reart_root / named, lambda d: d["instances"][0].pop("links"))
    elif case == "no_depth_file":
        _edit_json(reart_root / named, lambda d: d.update(depth_path="depth/missing.png"))
    elif case == "missing_link":
        _edit_json(reart_root / named, _drop_lid)
    elif case == "wrong_axis":  # the axis becomes the base's -y; the lid turns about x
        _edit_json(reart_root / named, lambda d: d[0].update(joint_rpy=[[0, 0, 0]]))
    out = tmp_path / "out.zarr"
    with pytest.raises(ReartImportError) as info:
        import_reart(reart_root, out)
    message = str(info.value)
    assert str(reart_root / named) in message and words in message
    assert message.count(". ") == 0  # one sentence
    assert not out.exists() and not list(tmp_path.glob(".out.zarr*"))


def test_a_negative_seed_is_refused_before_anything_is_written(reart_root, tmp_path):
    with pytest.raises(ReartImportError, match="seed must be a whole number of at least 0"):
        import_reart(reart_root, tmp_path / "out.zarr", n_points=64, seed=-1)
    assert [p.name for p in tmp_path.iterdir()] == ["reart"]  # the input alone


def test_overwrite_never_replaces_the_input_or_other_files(reart_root, tmp_path):
    before = sorted(p.relative_to(reart_root) for p in reart_root.rglob("*"))
    with pytest.raises(ReartImportError, match="is the input"):
        import_reart(reart_root, reart_root, n_points=64, overwrite=True)
    with pytest.raises(ReartImportError, match="lies inside the input"):
        import_reart(reart_root, reart_root / "out.zarr", n_points=64, overwrite=True)
    assert sorted(p.relative_to(reart_root) for p in reart_root.rglob("*")) == before
    notes = tmp_path / "notes"
    notes.mkdir()
    (notes / "mine.txt").write_text("not a store")
    with pytest.raises(ReartImportError, match="replaces only a ppfbench store"):
        import_reart(reart_root, notes, n_points=64, overwrite=True)
    assert [p.name for p in notes.iterdir()] == ["mine.txt"]


def test_existing_store_needs_overwrite(reart_root, tmp_path):
    out = tmp_path / "out.zarr"
    out.mkdir()
    with pytest.raises(ReartImportError, match="overwrite"):
        import_reart(reart_root, out, n_points=64)
    import_reart(reart_root, out, n_points=64, overwrite=True)
    assert open_store(out).video_ids == ["box-seq_a-00", "box-seq_b-00"]


def test_the_command_reports_videos_frames_and_joint_checks_in_words(reart_root, tmp_path):
    from typer.testing import CliRunner

    from ppfbench.cli import app

    out = tmp_path / "out.zarr"
    result = CliRunner().invoke(
        app, ["import", "reart", "--root", str(reart_root), "--out", str(out), "--n-points", "64"]
    )
    assert result.exit_code == 0, result.output
    lines = result.output.strip().splitlines()
    assert lines[0].startswith(f"{out}: 2 videos, ") and "{" not in result.output
    assert all(" joint " in line for line in lines[1:]) and len(lines) > 1
    info = CliRunner().invoke(app, ["info", str(out)])
    assert info.exit_code == 0 and "(imported by reart, seed 0," in info.output, info.output
