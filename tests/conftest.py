"""Shared fixtures: small objects and stores made once per session."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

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
