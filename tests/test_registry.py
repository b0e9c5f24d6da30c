"""Adding a method: our registry, and a third-party tracker found through its entry point."""

from __future__ import annotations

import sys
import textwrap

import pandas as pd
import pytest

from trackers.methods import METHODS, UnknownMethodError, available, make_tracker, methods_in
from trackers.protocol import Tracker

PLUGIN = '''
from typing import ClassVar

from trackers.protocol import PartEstimates


class HoldStill:
    """A third-party tracker in one file: keeps the initial state."""

    name: ClassVar[str] = "hold-still"
    uses: ClassVar[frozenset[str]] = frozenset()

    def reset(self, init):
        self._est = PartEstimates(init.part_poses.copy(), init.part_extents.copy())

    def step(self, obs):
        return self._est
'''


@pytest.fixture
def plugin_on_path(tmp_path, monkeypatch):
    """An installed distribution with a ``ppfbench.trackers`` entry point, as pip would leave it."""
    (tmp_path / "hold_still_plugin.py").write_text(PLUGIN)
    dist = tmp_path / "hold_still_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: hold-still-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(
        textwrap.dedent(
            """
            [ppfbench.trackers]
            hold-still = hold_still_plugin:HoldStill
            """
        )
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))  # the tracker processes see it too
    yield
    sys.modules.pop("hold_still_plugin", None)


def test_builtin_methods_are_rows_of_the_table():
    names = available()
    assert {"static", "icp", "icp-oracle-seg"} <= set(names)
    tracker = make_tracker("icp-oracle-seg")
    assert isinstance(tracker, Tracker)
    assert tracker.uses == frozenset({"part_labels"})
    assert make_tracker("icp").uses == frozenset()
    assert len({spec.name for spec in METHODS}) == len(METHODS)
    assert all(spec.description for spec in METHODS)


def test_options_and_overrides_build_the_rows_configuration(tmp_path):
    assert make_tracker("ppf-tracker/kf-fixed").config.keyframes.mode == "fixed"
    assert make_tracker("ppf-tracker/no-kin").config.refine.use_kinematics is False
    assert make_tracker("ppf-tracker/kf-dynamic").config == make_tracker("ppf-tracker").config
    assert make_tracker("icp/point-to-plane").config.variant == "point_to_plane"
    assert make_tracker("ppf-tracker", checkpoints=str(tmp_path)).checkpoints == str(tmp_path)
    with pytest.raises(ValueError, match="has no option colour"):
        make_tracker("icp", colour="red")


def test_one_configuration_is_evaluated_under_one_name(tiny_store, tmp_path):
    from harness.runner import EvalConfig, EvaluationError, evaluate

    cfg = EvalConfig(store=str(tiny_store), methods=("ppf-tracker", "ppf-tracker/kf-dynamic"))
    with pytest.raises(EvaluationError, match="are one configuration"):
        evaluate(cfg, tmp_path / "r")
    assert "ppf-tracker/kf-dynamic" not in methods_in("reproduce", "ablation", "stride4")


def test_a_third_party_tracker_is_found_by_its_entry_point(plugin_on_path, tiny_store, tmp_path):
    assert "hold-still" in available()
    tracker = make_tracker("hold-still")
    assert type(tracker).__name__ == "HoldStill"
    from harness.runner import EvalConfig, evaluate

    summary = evaluate(
        EvalConfig(store=str(tiny_store), methods=("hold-still", "static")), tmp_path / "r"
    )
    a = summary[summary["method"] == "hold-still"]["rot_err_deg"].to_numpy()
    b = summary[summary["method"] == "static"]["rot_err_deg"].to_numpy()
    assert (a == b).all()  # the same initial state, held
    failures = pd.read_csv(tmp_path / "r" / "failures.csv")
    assert failures.empty, failures.to_string()


def test_unknown_method_lists_the_known_ones():
    with pytest.raises(
        UnknownMethodError, match="unknown method 'nope'; known: .*icp, icp-oracle-seg"
    ):
        make_tracker("nope")
