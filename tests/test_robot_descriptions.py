"""Robot descriptions as ROS packages lay them out: ``package://`` meshes found in the URDF's own
package and on a search path, meshes in STL, OBJ, DAE (with its unit) and GLB."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from datasets.mesh_refs import MeshRefError, resolve_mesh_ref
from datasets.partnet_loader import PartNetError, load_urdf
from datasets.store import open_store
from ppfbench.cli import app
from tests.urdf_fixtures import TOY_ARM_SIZES, write_ros_workspace


@pytest.fixture
def workspace(tmp_path):
    return write_ros_workspace(tmp_path)


def test_package_meshes_load_from_the_own_package_and_the_search_path(workspace):
    urdf, src = workspace
    robot = load_urdf(urdf, "toy_arm", package_path=(str(src),))
    assert robot.part_names == ["base_link", "link1", "link2", "link3"]
    assert robot.parts[3].links == ("link3", "hand")  # the fixed hand joins its link
    sizes = {p.name: np.ptp(p.mesh.vertices, axis=0) for p in robot.parts}
    np.testing.assert_allclose(sizes["base_link"], TOY_ARM_SIZES["base"], atol=1e-6)  # STL
    np.testing.assert_allclose(sizes["link1"], TOY_ARM_SIZES["link1"], atol=1e-6)  # DAE in mm
    np.testing.assert_allclose(sizes["link2"], TOY_ARM_SIZES["link2"], atol=1e-6)  # OBJ
    # the GLB link and the hand turned by 45 degrees: the hand's diagonal sets the width
    hand = TOY_ARM_SIZES["hand"]
    assert sizes["link3"][0] == pytest.approx((hand[0] + hand[1]) / np.sqrt(2), abs=1e-4)


def test_a_package_that_cannot_be_found_is_one_sentence_naming_the_option(workspace, tmp_path):
    urdf, _ = workspace
    with pytest.raises(PartNetError, match="package 'toy_gripper'.*--package-path"):
        load_urdf(urdf, "toy_arm")
    with pytest.raises(PartNetError, match="package 'toy_gripper'"):
        load_urdf(urdf, "toy_arm", package_path=(str(tmp_path / "elsewhere"),))


def test_mesh_references_of_every_kind(workspace, tmp_path):
    urdf, src = workspace
    base = src / "toy_arm_description" / "meshes" / "visual" / "base.stl"
    for ref in (
        "package://toy_arm_description/meshes/visual/base.stl",
        "../meshes/visual/base.stl",
        base.as_uri(),
    ):
        assert resolve_mesh_ref(ref, urdf).resolve() == base.resolve()
    with pytest.raises(MeshRefError, match="is missing"):
        resolve_mesh_ref("package://toy_arm_description/meshes/none.stl", urdf)
    (tmp_path / "part.step").write_text("ISO-10303-21;")
    with pytest.raises(MeshRefError, match="format '.step'"):
        resolve_mesh_ref((tmp_path / "part.step").as_uri(), urdf)


def test_generate_robotarm_videos_from_a_ros_package(workspace, tmp_path):
    urdf, src = workspace
    runner = CliRunner()
    out = tmp_path / "toy.zarr"
    args = ["generate", "robotarm-videos", "--out", str(out), "--urdf", str(urdf)]
    refused = runner.invoke(app, args)
    assert refused.exit_code == 2 and "--package-path" in refused.output
    assert not out.exists()
    made = runner.invoke(app, [*args, "--package-path", str(src), "--workers", "1"])
    assert made.exit_code == 0, made.output
    store = open_store(out)
    video = store.videos(split="test")[0]
    assert video.instance_id == "toy_arm"
    assert video.parts == ("base_link", "link1", "link2", "link3")
    labels = store.ground_truth(video.video_id)["part_labels"][:]
    assert set(np.unique(labels)) >= {0, 1, 2, 3}  # every link is seen
    wrong = runner.invoke(
        app,
        ["generate", "robotarm-videos", "--out", str(tmp_path / "p"), "--package-path", str(src)],
    )
    assert wrong.exit_code == 2 and "--package-path goes with --urdf" in wrong.output
    wrong = runner.invoke(
        app,
        ["generate", "robotarm-videos", "--out", str(tmp_path / "p"), "--category", "x"]
        + ["--merge-joints", "finger"],
    )
    assert wrong.exit_code == 2 and "--merge-joints and --category go with --urdf" in wrong.output
    assert not (tmp_path / "p").exists()
