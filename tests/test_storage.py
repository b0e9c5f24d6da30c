"""Stores and results at an fsspec URL: the in-memory filesystem stands in for object storage
(no atomic rename there: a move is a copy, and completion marks decide what is whole)."""

from __future__ import annotations

import hashlib
import uuid
from pathlib import Path

import fsspec
import pandas as pd
import pytest
import zarr

from datasets.config import SplitPlan, profile_config
from datasets.generate import GenerationError, generate
from datasets.store import VIDEO_COMPLETE, StoreError, open_store
from harness.runner import EvalConfig, evaluate
from infra.lock import lock_path
from infra.storage import Location
from leaderboards.build import write_leaderboards
from leaderboards.recordings import inspect
from tests.test_generate import _tree_digest


def _url_digest(url: str, sub: str = "videos") -> dict[str, str]:
    fs, root = fsspec.core.url_to_fs(url)
    return {
        path[len(root) + 1 :]: hashlib.sha256(fs.cat_file(path)).hexdigest()
        for path in sorted(fs.find(f"{root}/{sub}"))
    }


@pytest.fixture
def memory_url():
    url = f"memory://ppfbench-test-{uuid.uuid4().hex}"
    yield url
    fs, path = fsspec.core.url_to_fs(url)
    if fs.exists(path):
        fs.rm(path, recursive=True)


def _cfg():
    return profile_config(
        "quick",
        categories=("laptop",),
        train=SplitPlan(1, 1, 3),
        test=SplitPlan(1, 1, 3),
        n_points=128,
    )


def test_a_store_at_a_url_has_the_same_bytes_as_on_disk(tmp_path, memory_url):
    generate(_cfg(), tmp_path / "local.zarr")
    url = f"{memory_url}/pm.zarr"
    assert generate(_cfg(), url)["written"] == 2
    store = open_store(url)
    assert not store.path.is_local
    assert _url_digest(url) == _tree_digest(tmp_path / "local.zarr")
    assert (store.path / "objects" / "laptop" / "0000" / "mobility.urdf").is_file()
    assert generate(_cfg(), url) == {"planned": 2, "written": 0, "skipped": 2}  # resumes


def test_a_half_copied_video_is_not_taken_for_a_whole_one(tmp_path, memory_url):
    url = f"{memory_url}/pm.zarr"
    generate(_cfg(), url)
    reference = _url_digest(url)
    victim = open_store(url).video_ids[0]
    loc = Location.of(url)
    # as if the copy from partial/ had stopped before the completion mark was written
    group = zarr.open_group(store=(loc / "videos" / victim).zarr_store(), mode="r+")
    del group.attrs[VIDEO_COMPLETE]
    zarr.open_group(store=loc.zarr_store(), mode="r+").attrs["complete"] = False
    with pytest.raises(StoreError, match="incomplete"):
        open_store(url)
    assert generate(_cfg(), url)["written"] == 1
    assert _url_digest(url) == reference


def test_results_at_a_url_feed_leaderboards_and_recordings(tmp_path, memory_url):
    store_url, results_url = f"{memory_url}/pm.zarr", f"{memory_url}/results"
    generate(_cfg(), store_url)
    remote = evaluate(EvalConfig(store=store_url, methods=("static", "icp")), results_url)
    local = evaluate(EvalConfig(store=store_url, methods=("static", "icp")), tmp_path / "res")
    cols = ["method", "part", "rot_err_deg", "trans_err_m", "iou_3d_pct"]
    pd.testing.assert_frame_equal(remote[cols], local[cols])
    assert Location.of(f"{results_url}/per_frame.parquet").is_file()
    written = write_leaderboards([results_url], tmp_path / "boards")
    assert any(p.name == "table1.md" for p in written)
    recordings = inspect(results_url, tmp_path / "rrd", worst=1)
    assert len(recordings) == 1 and recordings[0].stat().st_size > 0


def test_a_lock_at_a_url_refuses_a_second_driver(memory_url):
    url = f"{memory_url}/pm.zarr"
    lock = lock_path(url)
    lock.write_bytes_atomic(b'{"host": "elsewhere", "pid": 1, "since": "now"}')
    with pytest.raises(GenerationError, match="locked by another ppfbench generation .* elsewhere"):
        generate(_cfg(), url)
    assert not Location.of(url).exists()
    lock.remove()
    generate(_cfg(), url)
    assert not lock.exists()
    open_store(url)


def test_overlap_says_how_two_folders_nest(tmp_path):
    from infra.storage import overlap

    a, b = Location.of(tmp_path / "a"), Location.of(tmp_path / "a" / "b")
    assert overlap(a, a) == "is"
    assert overlap(a, b) == "holds"
    assert overlap(b, a) == "lies inside"
    assert overlap(a, Location.of(tmp_path / "ab")) is None  # a name that merely begins alike
    (tmp_path / "a").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "a")
    assert overlap(Location.of(tmp_path / "link"), a) == "is"
    assert overlap(Location.of("memory://x/a"), a) is None  # another filesystem


@pytest.mark.parametrize(
    "text", ['{"host": "h", "pid": "abc"}', '{"pid": null}', "[1]", "\xff\xfe not text"]
)
def test_a_lock_file_of_another_shape_is_a_refusal_not_a_crash(tmp_path, text):
    from infra.lock import LockedError, exclusive

    out = tmp_path / "s.zarr"
    Path(lock_path(out).path).write_bytes(text.encode("latin-1"))
    with pytest.raises(LockedError, match=r"s.zarr is locked .* remove .*s.zarr.lock"):
        with exclusive(out, "generation"):
            pass
