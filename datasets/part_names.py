"""PartNet-Mobility's semantics labels -> each category's part names (docs/PROTOCOL.md table).

A real PartNet-Mobility model names its parts in ``semantics.txt`` with the dataset's labels
(a laptop's ``base_body`` and ``screen``); our categories, their checkpoints and tables use the
procedural families' names (``base``, ``lid``). Several parts may share a label (the drawers of a
chest, the two temples of a pair of glasses, the two blades of scissors): they get the names of
their rule in the rule's order, read in the model's root frame at the rest state.

A label that is already one of the category's part names keeps it (the procedural objects write
those), so the table changes nothing for them. A label the table does not know is kept as the
part's name (numbered when several parts share it) and reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LabelRule:
    """The parts of one category that carry one of ``labels``.

    Attributes:
        labels: semantics labels (PartNet-Mobility's spellings).
        names: our part names, handed out in ``order``.
        order: ``table`` (part order: the root part first, then the URDF's joint order),
            ``top_down`` (highest rest-state centroid first, along z) or ``left_right`` (lowest x
            first: the wearer's left temple lies at -x in PROTOCOL.md's eyeglasses frame).
    """

    labels: tuple[str, ...]
    names: tuple[str, ...]
    order: str = "table"


PART_NAME_TABLE: dict[str, tuple[LabelRule, ...]] = {
    "laptop": (
        LabelRule(("base_body",), ("base",)),
        LabelRule(("screen",), ("lid",)),
    ),
    "dishwasher": (
        LabelRule(("base_body", "dishwasher_body"), ("body",)),
        LabelRule(("door",), ("door",)),
    ),
    "eyeglasses": (
        LabelRule(("glasses_body", "base_body"), ("frame",)),
        LabelRule(("leg", "temple"), ("left_temple", "right_temple"), "left_right"),
    ),
    "scissors": (LabelRule(("blade",), ("blade_a", "blade_b")),),
    "drawer": (
        LabelRule(("base_body", "furniture_body"), ("body",)),
        LabelRule(("drawer",), ("drawer_0", "drawer_1", "drawer_2"), "top_down"),
    ),
}
"""Per category, its labelled parts; a category missing here keeps the labels as names."""


def category_part_names(category: str) -> tuple[str, ...]:
    """Every part name the table gives a category (empty for a category it does not list)."""
    return tuple(n for rule in PART_NAME_TABLE.get(category, ()) for n in rule.names)


def _ordered(rule: LabelRule, indices: list[int], centroids: np.ndarray) -> list[int]:
    if rule.order == "top_down":
        return sorted(indices, key=lambda i: -centroids[i, 2])
    if rule.order == "left_right":
        return sorted(indices, key=lambda i: centroids[i, 0])
    return indices


def name_parts(
    category: str, labels: list[str | None], centroids: np.ndarray
) -> tuple[list[str | None], list[str]]:
    """Our part names for a model's parts.

    Args:
        category: our category name.
        labels: per part (table order), its semantics label, or None without one.
        centroids: (K, 3) float64, each part's mesh centroid in the model's root frame at the
            rest state, metres.

    Returns:
        (names, unknown): per part our name, or None where the table gives none (the caller
        keeps the label); and the labels the table does not know, sorted.
    """
    names: list[str | None] = [None] * len(labels)
    own = set(category_part_names(category))
    for i, label in enumerate(labels):
        if label in own:
            names[i] = label
    for rule in PART_NAME_TABLE.get(category, ()):
        carriers = [i for i, label in enumerate(labels) if label in rule.labels]
        for i, name in zip(_ordered(rule, carriers, centroids), rule.names, strict=False):
            names[i] = name
    known = own | {label for rule in PART_NAME_TABLE.get(category, ()) for label in rule.labels}
    unknown = sorted({label for label in labels if label is not None and label not in known})
    if category not in PART_NAME_TABLE:
        unknown = []  # a category the table does not cover keeps its labels, by design
    return names, unknown
