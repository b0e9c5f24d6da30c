"""Trackers in processes of their own (PROTOCOL.md "Process model"): the project's adversarial
plugins (tests/plugin_trackers.py) run through ``ppfbench evaluate`` as a user's method would,
and each is blocked, refused or scored honestly; the tests say which."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import psutil
import pytest

from harness.tracker_process import sandbox_available
from trackers.wire import WireError, receive, send

READERS = (
    "test-stack-reader",  # the harness's frames are in another process
    "test-gc-reader",  # no Store object in its process
    "test-path-reader",  # no store path in its argv or environment; the sandbox hides /proc
    "test-scorer-patcher",  # scoring happens in the harness's process
    "test-base-reader",  # every array is one frame in memory of its own
    "test-hinted-reader",  # knows the store's path: the sandbox covers it with an empty folder
    "test-unmounter",  # and unmounts the cover: the sandbox's mounts are locked
)
FAILING = ("test-quitter", "test-falsy-uses")

# The plugin trackers read and write fixed paths (plugin_trackers.HINT and NOTES), so under
# `make test`'s pytest-xdist workers every test of this file runs on one worker, one at a time.
pytestmark = pytest.mark.xdist_group("plugin-tracker-fixed-paths")


@pytest.fixture(autouse=True)
def _remove_the_hint():
    """The hint a test leaves for the cheating plugins goes when the test ends."""
    from tests.plugin_trackers import HINT

    yield
    Path(HINT).unlink(missing_ok=True)


def _evaluate(store, out, methods, *extra):
    argv = [sys.executable, "-m", "ppfbench.cli", "evaluate", "--data", str(store)]
    argv += ["--methods", ",".join(methods), "--out", str(out), *extra]
    run = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    return pd.read_csv(out / "summary.csv"), pd.read_csv(out / "failures.csv")


@pytest.mark.skipif(not sandbox_available()[0], reason=sandbox_available()[1] or "sandboxed")
def test_cheating_plugins_get_nothing_and_quitting_does_not_pay(tiny_store, plugins, tmp_path):
    from tests.plugin_trackers import HINT, NOTES

    for note in NOTES:
        Path(note).unlink(missing_ok=True)
    Path(HINT).write_text(str(tiny_store))
    summary, failures = _evaluate(
        tiny_store, tmp_path / "r", ("test-hold", *READERS, *FAILING), "--workers", "2"
    )
    assert not (tiny_store.parent / "written-by-a-tracker").exists()
    assert not any(Path(n).exists() for n in NOTES)  # /dev read-only, a /dev/shm of its own
    by = {m: g.set_index(["category", "part"]) for m, g in summary.groupby("method")}
    honest = by["test-hold"]
    assert (honest["rot_err_deg"] > 0).all()
    for reader in READERS:  # no reader got anything: its answers are the held initial state
        np.testing.assert_allclose(by[reader]["rot_err_deg"], honest["rot_err_deg"], atol=1e-9)
        assert (by[reader]["n_failed"] == 0).all(), reader
    reasons = dict(zip(failures["method"], failures["reason"], strict=False))
    assert set(failures["method"]) == set(FAILING)
    assert "process ended (exit status 3)" in reasons["test-quitter"]
    assert "uses must be a frozenset" in reasons["test-falsy-uses"]
    for quitter in FAILING:  # scored, all frames lost from the failure on: never better
        assert (by[quitter]["n_frames"] == honest["n_frames"]).all()
        assert (by[quitter]["rot_err_deg"] >= honest["rot_err_deg"] - 1e-9).all()
        assert (by[quitter]["lost_share"] == 1.0).all()
    assert not summary["privileged"].any()  # the falsy frozenset was handed nothing


@pytest.mark.skipif(not sandbox_available()[0], reason=sandbox_available()[1] or "sandboxed")
def test_without_the_sandbox_a_tracker_that_knows_the_path_reads_the_store(
    tiny_store, plugins, tmp_path
):
    # the control of the test above: the hinted reader does cheat when nothing stops it
    from tests.plugin_trackers import HINT, NOTES

    Path(HINT).write_text(str(tiny_store))
    summary, _ = _evaluate(
        tiny_store, tmp_path / "r", ("test-hold", "test-hinted-reader"), "--sandbox", "off"
    )
    by = {m: g for m, g in summary.groupby("method")}
    assert (
        by["test-hinted-reader"]["rot_err_deg"].max() < 1e-6 < by["test-hold"]["rot_err_deg"].min()
    )
    (tiny_store.parent / "written-by-a-tracker").unlink()
    for note in NOTES:  # root may write there without the sandbox; others may not
        Path(note).unlink(missing_ok=True)


def _in_process(store, out, methods, **kwargs) -> pd.Series:
    """Evaluate in this process; the largest mean rotation error per method."""
    from harness.runner import EvalConfig, evaluate

    evaluate(EvalConfig(store=str(store), methods=methods), out, **kwargs)
    return pd.read_csv(out / "summary.csv").groupby("method")["rot_err_deg"].max()


@pytest.mark.skipif(not sandbox_available()[0], reason=sandbox_available()[1] or "sandboxed")
def test_the_sandbox_also_covers_the_other_paths_a_run_names(tiny_store, plugins, tmp_path):
    # reproduce names its other stores: a copy of the store among them is covered too
    import shutil

    from tests.plugin_trackers import HINT

    copy = tmp_path / "copy" / "tiny.zarr"
    shutil.copytree(tiny_store, copy)
    Path(HINT).write_text(str(copy))
    methods = ("test-hold", "test-hinted-reader")
    named = _in_process(tiny_store, tmp_path / "a", methods, sandbox=True, hidden=(str(copy),))
    assert named["test-hold"] > 0
    assert named["test-hinted-reader"] == pytest.approx(named["test-hold"], abs=1e-9)
    assert not (copy.parent / "written-by-a-tracker").exists()
    unnamed = _in_process(tiny_store, tmp_path / "b", methods, sandbox=True)  # the control
    assert unnamed["test-hinted-reader"] < 1e-6 < unnamed["test-hold"]
    # a results folder beside the run's own is covered without being named (it holds the
    # privileged rows' estimates): here one with a copy of the store in it
    (tmp_path / "results").mkdir()
    beside = tmp_path / "results" / "other"
    shutil.copytree(tiny_store, beside / "tiny.zarr")
    Path(HINT).write_text(str(beside / "tiny.zarr"))
    got = _in_process(tiny_store, tmp_path / "results" / "mine", methods, sandbox=True)
    assert got["test-hinted-reader"] < 1e-6  # not yet a results folder: read
    (beside / "config.json").write_text("{}")
    got = _in_process(tiny_store, tmp_path / "results" / "mine2", methods, sandbox=True)
    assert got["test-hinted-reader"] == pytest.approx(got["test-hold"], abs=1e-9)


def test_runs_that_hide_the_same_paths_share_a_tracker_process(tiny_store, plugins, tmp_path):
    from harness import tracker_process

    def hold_pids() -> set[int]:
        idle = [p for procs in tracker_process._IDLE.values() for p in procs]
        return {p._proc.pid for p in idle if p.method == "test-hold" and p.alive}

    before = hold_pids()
    (tmp_path / "results").mkdir()
    hidden = (str(tiny_store), str(tmp_path / "results"))
    for name in ("stride1", "stride4"):
        out = tmp_path / "results" / name
        _in_process(tiny_store, out, ("test-hold",), sandbox=False, hidden=hidden)
        if name == "stride1":
            first = hold_pids() - before
    assert len(first) == 1 and hold_pids() - before == first
    _in_process(tiny_store, tmp_path / "elsewhere", ("test-hold",), sandbox=False)
    assert len(hold_pids() - before) == 2  # another set of paths: a process of its own


def test_the_wire_carries_data_never_code():
    import io

    buf = io.BytesIO()
    send(buf, "step", {"frame": 3}, points=np.ones((4, 3), np.float32))
    buf.seek(0)
    kind, fields, arrays = receive(buf)
    assert kind == "step" and fields == {"frame": 3} and arrays["points"].flags.writeable
    with pytest.raises(WireError, match="dtype object"):
        send(io.BytesIO(), "x", None, bad=np.array([object()]))
    forged = io.BytesIO()
    header = (
        b'{"type": "estimate", "fields": {}, "arrays": [{"name": "p", "dtype": "O", "shape": [1]}]}'
    )
    forged.write(len(header).to_bytes(4, "big") + header + b"x" * 8)
    forged.seek(0)
    with pytest.raises(WireError, match="not allowed"):
        receive(forged)


def test_the_wire_returns_every_array_as_sent_and_refuses_a_cut_message():
    import io

    sent = {
        "depth": np.random.default_rng(0).random((48, 64), dtype=np.float32),
        "mask": np.arange(12).reshape(3, 4) % 3 == 0,
        "strided": np.arange(10, dtype=np.uint16)[::2],  # not contiguous: written as C order
        "fortran": np.asfortranarray(np.arange(6.0).reshape(2, 3)),
        "none": np.zeros((0, 3), np.float64),
    }
    buf = io.BytesIO()
    send(buf, "step", None, **sent)
    message = buf.getvalue()
    _, _, got = receive(io.BytesIO(message))
    for name, value in sent.items():
        assert got[name].dtype == value.dtype and np.array_equal(got[name], value), name
        assert got[name].flags.c_contiguous and got[name].flags.writeable
    with pytest.raises(EOFError):
        receive(io.BytesIO(message[:-5]))


def _cmdline(process: psutil.Process) -> str:
    try:
        return " ".join(process.cmdline())
    except psutil.Error:  # ended (or a zombie) meanwhile
        return ""


def _start(store, out, scratch: Path, *extra):
    """The driver, its temporary folders (the tracker processes' scratch folders among them)
    under ``scratch``: a killed driver cannot remove them, and they must not pile up in /tmp."""
    argv = [sys.executable, "-m", "ppfbench.cli", "evaluate", "--data", str(store)]
    argv += ["--methods", "test-sleeper", "--out", str(out), "--workers", "2", *extra]
    scratch.mkdir()
    proc = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env={**os.environ, "TMPDIR": str(scratch)},
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:  # until both workers host a tracker process
        kids = psutil.Process(proc.pid).children(recursive=True)
        if sum("trackers.worker" in _cmdline(k) for k in kids) >= 2:
            return proc, kids
        time.sleep(0.2)
    proc.kill()
    raise AssertionError("no tracker process started")


def test_workers_and_tracker_processes_die_with_a_killed_driver(tiny_store, plugins, tmp_path):
    proc, kids = _start(tiny_store, tmp_path / "r", tmp_path / "tmp")
    proc.kill()  # kill -9: nothing of the driver runs any more
    proc.wait()
    gone, alive = psutil.wait_procs(kids, timeout=15)
    assert not alive, [_cmdline(p)[:120] for p in alive]


def test_ctrl_c_prints_one_line(tiny_store, plugins, tmp_path):
    proc, _ = _start(tiny_store, tmp_path / "r", tmp_path / "tmp")
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)  # as a terminal's Ctrl-C reaches the driver
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "Traceback" not in err and "interrupted" in err, err[-2000:]
    # an interrupted run removes the tracker processes' scratch folders
    assert not list((tmp_path / "tmp").glob("ppfbench-tracker-*"))


def _copy(store, tmp_path):
    import shutil

    out = tmp_path / "copy.zarr"
    shutil.copytree(store, out)
    return out


def test_a_changed_store_is_refused_by_validate_and_evaluate(tiny_store, tmp_path):
    import zarr
    from typer.testing import CliRunner

    from ppfbench.cli import app

    runner = CliRunner()
    ok = runner.invoke(app, ["validate", str(tiny_store)])
    assert ok.exit_code == 0 and "matches its checksums" in ok.output
    # answers written into the ground truth: the layout is still valid, the data is not
    store = _copy(tiny_store, tmp_path)
    root = zarr.open_group(str(store), mode="r+")
    vid = next(v for v in root["videos"] if root[f"videos/{v}"].attrs["split"] == "test")
    poses = root[f"videos/{vid}/gt/poses"]
    poses[3] = np.broadcast_to(np.eye(4), poses.shape[1:])
    assert runner.invoke(app, ["validate", "--quick", str(store)]).exit_code == 0
    bad = runner.invoke(app, ["validate", str(store)])
    assert bad.exit_code == 2 and "gt/poses frame 3 does not match its checksum" in bad.output
    assert "Traceback" not in bad.output
    run = runner.invoke(
        app, ["evaluate", "--data", str(store), "--methods", "static", "--out", str(tmp_path / "r")]
    )
    assert run.exit_code == 2 and "does not match its checksum" in run.output
    # a truncated chunk of gt/part_labels: one sentence, not a decompression traceback
    store = _copy(tiny_store, tmp_path / "t")
    chunk = next((store / "videos" / vid / "gt" / "part_labels").rglob("c/*"))
    while chunk.is_dir():
        chunk = next(chunk.iterdir())
    chunk.write_bytes(chunk.read_bytes()[:10])
    bad = runner.invoke(app, ["validate", str(store)])
    assert bad.exit_code == 2 and "gt/part_labels cannot be read" in bad.output


def test_checksums_of_a_video_written_before_the_algorithm_attribute_are_still_checked(
    tiny_store, tmp_path
):
    import zarr
    from typer.testing import CliRunner

    from datasets.checksums import ALGORITHM_ATTRIBUTE, ATTRIBUTE, CURRENT, WHOLE, digest
    from datasets.store import StoreError, open_store
    from ppfbench.cli import app

    runner = CliRunner()
    store = _copy(tiny_store, tmp_path)
    root = zarr.open_group(str(store), mode="r+")
    vid = next(v for v in root["videos"] if root[f"videos/{v}"].attrs["split"] == "test")
    group = root[f"videos/{vid}"]
    assert group.attrs[ALGORITHM_ATTRIBUTE] == CURRENT
    poses = group["gt/poses"][...]
    assert group.attrs[ATTRIBUTE]["gt/poses"][3] == digest(poses[3])
    # the layout before the attribute: no algorithm named, BLAKE2b's sums
    sums = {
        key: [digest(group[key][...], "blake2b-64")]
        if key in WHOLE
        else [digest(f, "blake2b-64") for f in group[key][...]]
        for key in group.attrs[ATTRIBUTE]
    }
    attrs = {k: v for k, v in group.attrs.asdict().items() if k != ALGORITHM_ATTRIBUTE}
    group.attrs.clear()
    group.attrs.update({**attrs, ATTRIBUTE: sums})
    assert sums["gt/poses"][3] != digest(poses[3])  # the two digests differ
    ok = runner.invoke(app, ["validate", str(store)])
    assert ok.exit_code == 0 and "matches its checksums" in ok.output
    group["gt/poses"][3] = np.broadcast_to(np.eye(4), poses.shape[1:])
    bad = runner.invoke(app, ["validate", str(store)])
    assert bad.exit_code == 2 and "gt/poses frame 3 does not match its checksum" in bad.output
    # a digest this version does not know: one sentence
    group.attrs[ALGORITHM_ATTRIBUTE] = "md4-64"
    with pytest.raises(StoreError, match="unknown checksum algorithm 'md4-64'"):
        open_store(store).read(vid, "gt/poses")


def test_outermost_keeps_the_paths_no_other_covers():
    from harness.tracker_process import outermost

    named = ["/d/results/pm", "/d/pm.zarr", "/d/results", "/d/pm.zarr", "/d/results2"]
    assert outermost(named) == ("/d/pm.zarr", "/d/results", "/d/results2")
    assert outermost(["/d/results", "/d/pm.zarr"]) == outermost(named[:3])


@pytest.mark.skipif(not sandbox_available()[0], reason=sandbox_available()[1] or "sandboxed")
def test_the_sandbox_covers_a_hidden_file_too(tmp_path):
    # the sandbox's own script, with a one-line program in place of the worker
    import os

    from harness.tracker_process import _SANDBOX_MOUNTS, _SANDBOX_PREFIX

    secret, folder, scratch = tmp_path / "truth.json", tmp_path / "store", tmp_path / "scratch"
    secret.write_text("ground truth")
    folder.mkdir(), scratch.mkdir()
    (folder / "poses").write_text("ground truth")
    probe = (
        f"print(open({str(secret)!r}).read(), sorted(__import__('os').listdir({str(folder)!r})))"
    )
    script = _SANDBOX_MOUNTS.replace("-m trackers.worker", f'-c "{probe}"')
    argv = [*_SANDBOX_PREFIX, "sh", "-c", script, "sh", str(scratch), str(secret), str(folder)]
    run = subprocess.run(
        argv, env={**os.environ, "PYTHON": sys.executable}, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"  # the file reads empty, the folder is empty


def test_our_rows_of_one_adapter_share_a_process_never_after_a_privileged_input(
    tiny_store, tmp_path
):
    from harness import tracker_process
    from harness.runner import EvalConfig, evaluate

    def run(methods, out):
        evaluate(EvalConfig(store=str(tiny_store), methods=methods), out, hidden=(str(tmp_path),))
        return pd.read_parquet(out / "per_frame.parquet").drop(columns="step_ms")  # not a time

    started = []
    real_init = tracker_process.TrackerProcess.__init__

    def counting_init(self, *args, **kwargs):
        real_init(self, *args, **kwargs)
        started.append(self)

    tracker_process.close_idle()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(tracker_process.TrackerProcess, "__init__", counting_init)
        privileged = ("ppf-tracker/canonical", "ppf-tracker/canonical/no-kin", "icp-oracle-seg")
        shared = run(("ppf-tracker", *privileged), tmp_path / "a")
        assert len(started) == 2  # the three PPF rows in one process, the ICP row in another
        shared = pd.concat([shared, run(("ppf-tracker", "icp"), tmp_path / "b")])
    # both processes were handed ground truth (canonical clouds, part labels): the honest rows
    # got new ones
    assert len(started) == 4
    idle = [p for procs in tracker_process._IDLE.values() for p in procs]
    assert sorted(sorted(p.seen) for p in idle) == [[], [], ["canonical_parts"], ["part_labels"]]
    assert {p.method for p in idle if not p.seen} == {"icp", "ppf-tracker"}
    alone = []
    for method in ("ppf-tracker", *privileged, "icp"):
        tracker_process.close_idle()  # each row in a fresh process: the same answers
        alone.append(run((method,), tmp_path / method.replace("/", "_")))
    alone.append(alone[0])  # ppf-tracker ran in both shared runs
    tracker_process.close_idle()
    order = ["method", "video", "frame", "part"]
    pd.testing.assert_frame_equal(
        shared.sort_values(order).reset_index(drop=True),
        pd.concat(alone).sort_values(order).reset_index(drop=True),
        check_exact=True,
    )


def test_a_new_tracker_process_removes_the_scratch_folders_of_gone_makers(tmp_path) -> None:
    """A killed worker's scratch folders (its pid no longer runs) are removed; a live
    process's, and folders not named with a maker, stay."""
    import subprocess as sp

    from harness.tracker_process import SCRATCH_PREFIX, remove_stale_scratch

    gone = sp.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # its pid is free now (reuse within the test is not expected)
    stale = tmp_path / f"{SCRATCH_PREFIX}{gone.pid}-abc"
    live = tmp_path / f"{SCRATCH_PREFIX}{os.getpid()}-def"
    other = tmp_path / f"{SCRATCH_PREFIX}nopid"
    for d in (stale, live, other):
        d.mkdir()
    assert remove_stale_scratch(str(tmp_path)) == [str(stale)]
    assert not stale.exists() and live.exists() and other.exists()
