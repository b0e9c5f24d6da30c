"""The stages of PPF-Tracker's frame, for ``make bench``'s per-stage profile (timed by
:class:`infra.stage_clock.StageClock`, which changes no result)."""

from __future__ import annotations

STAGES = (
    "prediction",
    "support",
    "inputs",
    "encoder",
    "segmentation",
    "pairs",
    "pair_head",
    "voting",
    "observed",
    "icp_align",
    "refinement",
    "relocalise",
    "keyframe_energy",
    "model_fusion",
)
"""The stages of one tracked frame, in the order they run:

prediction (the child parts moved on by their last motion), support (support-plane
removal), inputs (subsampling and normals), encoder (the point network),
segmentation (part assignment from the mask and the model distances), pairs (pair sampling),
pair_head (the pair head's distributions), voting (rotation and translation votes, extents),
observed (each part's points for the refinement), icp_align (open3d ICP from the previous pose),
refinement (the kinematic refinement, both starts), relocalise (the joint search of the child
parts against the depth image), keyframe_energy (the dynamic rule's energy)
and model_fusion (growing a part model at a new keyframe)."""
