"""What a measured row's tracker was given: its condition, and the table block it sits in.

A method's condition comes from the methods table (``trackers.methods.MethodSpec.condition``):
``honest`` (the protocol's inputs), ``canonical`` (also the ground-truth canonical part clouds)
or ``release`` (canonical clouds and the ground-truth poses every
:data:`~trackers.protocol.KEYFRAME_RESET_EVERY` frames, as the authors' released evaluation
resets its keyframes). A method the table does not hold (a plugin, a test's) is ``honest``.

The condition is carried in the tables' long form by the ``block`` column: an honest method's
rows are :data:`BLOCK_MEASURED` (or :data:`BLOCK_PRIVILEGED` when it used ground-truth part
labels, e.g. ``icp-oracle-seg``), a canonical or release method's rows are
``"measured, privileged, canonical"`` or ``"measured, privileged, release"``
(:func:`block_of`). Within a category the measured blocks come in :data:`BLOCK_ORDER`.
"""

from __future__ import annotations

from trackers.methods import METHODS
from trackers.protocol import KEYFRAME_RESET_EVERY

HONEST = "honest"
CANONICAL = "canonical"
RELEASE = "release"
PRIVILEGED_CONDITIONS = (CANONICAL, RELEASE)
"""The conditions that hand out ground truth: their rows are privileged (a dagger)."""

BLOCK_MEASURED = "measured"
BLOCK_PRIVILEGED = "measured, privileged"

BLOCK_ORDER: tuple[str, ...] = (
    BLOCK_MEASURED,
    f"{BLOCK_PRIVILEGED}, {CANONICAL}",
    f"{BLOCK_PRIVILEGED}, {RELEASE}",
    BLOCK_PRIVILEGED,
)
"""The measured blocks of a category, in table order: honest rows, then PPF-Tracker's
privileged conditions, then the other privileged methods (ground-truth part labels)."""

CONDITION_TEXT: dict[str, str] = {
    HONEST: "the protocol's inputs only (docs/PROTOCOL.md): each frame's object point cloud, "
    "depth and mask, and the perturbed initial poses, extents and joint axes",
    CANONICAL: "the honest inputs and, as its part models, the ground-truth surface points of "
    "each part in its own frame (the canonical part clouds, handed over at reset), as the "
    "paper's text assumes",
    RELEASE: "the canonical part models plus the ground-truth part poses every "
    f"{KEYFRAME_RESET_EVERY} frames, to which its keyframe is reset, as the authors' released "
    "evaluation code resets its keyframes",
}
"""Per condition, what the tracker gets (to follow "the tracker gets"; no full stop)."""

CONDITION_GIST: dict[str, str] = {
    CANONICAL: "ground-truth canonical part clouds as part models",
    RELEASE: f"those and the ground-truth poses every {KEYFRAME_RESET_EVERY} frames",
}
"""Per privileged condition, what it hands out, in a few words."""


def condition_of(method: str) -> str:
    """The condition of a method by name; ``honest`` for one the methods table lacks."""
    return next((spec.condition for spec in METHODS if spec.name == method), HONEST)


def block_of(privileged: bool, condition: str) -> str:
    """The long form's ``block`` of a measured row.

    Args:
        privileged: the row's method was handed privileged inputs (summary.csv ``privileged``).
        condition: its condition (:func:`condition_of`).
    """
    if condition in PRIVILEGED_CONDITIONS:
        return f"{BLOCK_PRIVILEGED}, {condition}"
    return BLOCK_PRIVILEGED if privileged else BLOCK_MEASURED


def block_rank(block: str) -> int:
    """A measured block's place in :data:`BLOCK_ORDER` (an unknown block comes last)."""
    return BLOCK_ORDER.index(block) if block in BLOCK_ORDER else len(BLOCK_ORDER)


def second_names(method: str) -> tuple[str, ...]:
    """``method`` and the methods table's other names of its configuration (``same_as``), e.g.
    ``("ppf-tracker", "ppf-tracker/kf-dynamic")``: whichever a results folder holds stands
    for it."""
    return (method, *(spec.name for spec in METHODS if spec.same_as == method))
