"""Shared fixtures: small objects and stores made once per session."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

warnings.filterwarnings("ignore", message="Failed to find system libvulkan")


@pytest.fixture(scope="session")
def tiny_store(tmp_path_factory) -> Path:
    """A complete PM-Videos store: laptop and drawer, one train and one test video, 6 frames."""
    from datasets.config import SplitPlan, profile_config
    from datasets.generate import generate

    cfg = profile_config(
        "quick",
        categories=("laptop", "drawer"),
        train=SplitPlan(1, 1, 6),
        test=SplitPlan(1, 1, 6),
        n_points=512,
    )
    out = tmp_path_factory.mktemp("stores") / "tiny.zarr"
    generate(cfg, out)
    return out


@pytest.fixture(scope="session")
def plugins(tmp_path_factory) -> Path:
    """The trackers of ``tests/plugin_trackers.py`` installed as entry points, as pip would leave
    a plugin: seen by this process and by the harness's tracker processes (PYTHONPATH)."""
    import sys

    from tests.plugin_trackers import ENTRY_POINTS

    site = tmp_path_factory.mktemp("plugins")
    dist = site / "ppfbench_test_plugins-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: ppfbench-test-plugins\nVersion: 0.1\n"
    )
    lines = [f"{name} = tests.plugin_trackers:{cls}" for name, cls in ENTRY_POINTS.items()]
    (dist / "entry_points.txt").write_text("[ppfbench.trackers]\n" + "\n".join(lines) + "\n")
    sys.path.insert(0, str(site))
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(site), str(REPO), old) if p)
    yield site
    sys.path.remove(str(site))
    if old is None:
        os.environ.pop("PYTHONPATH", None)
    else:
        os.environ["PYTHONPATH"] = old
