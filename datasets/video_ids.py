"""The name of a video in a store: one definition for the generator and the importers."""

from __future__ import annotations


def video_id(category: str, instance_id: str, index: int) -> str:
    """``<category>-<instance_id>-<index, two digits>``, e.g. ``box-seq_a-00``."""
    return f"{category}-{instance_id}-{index:02d}"
