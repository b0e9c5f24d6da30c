"""How our robot's rows line up with the paper's RobotArm-Videos rows (its Table 4).

The paper files its robot as one category, ``robot_arm``, and reports 7 links; our robot (the
Panda: 8 links, the base ``panda_link0`` first, or whichever URDF made the store) may have more
parts. The paper's values are read as our last links: its part ``k`` sits under our part
``k + offset`` (:func:`part_offset`), and our first ``offset`` links are "–" in its row.
"""

from __future__ import annotations

import pandas as pd

ROBOT_CATEGORY = "robot_arm"
"""The paper's one category of RobotArm-Videos."""


def measured_part_names(summary: pd.DataFrame, dataset: str) -> list[str]:
    """Our part names of ``dataset`` in part order (the first name seen for each index)."""
    rows = summary[summary["dataset"] == dataset]
    if not len(rows) or "part" not in rows:
        return []
    rows = rows.dropna(subset=["part"]).sort_values("part", kind="stable")
    names = rows.drop_duplicates("part")["part_name"]
    return [str(n) if isinstance(n, str) else "" for n in names]


def reported_part_count(reported_rows: pd.DataFrame) -> int:
    """The most parts any method of ``reported_rows`` (reported_tables.csv rows) reports."""
    if not len(reported_rows):
        return 0
    return int(reported_rows.groupby("method")["part_index"].nunique().max())


def part_offset(n_reported: int, names: list[str]) -> int:
    """How many of our parts (``names``, in part order) come before the paper's first one."""
    return max(len(names) - n_reported, 0)


def as_paper_category(summary: pd.DataFrame, dataset: str) -> pd.DataFrame:
    """The summary rows of ``dataset`` filed under :data:`ROBOT_CATEGORY` (a copy), so that our
    robot's rows sit beside the paper's."""
    meas = summary[summary["dataset"] == dataset].copy()
    meas["category"] = ROBOT_CATEGORY
    return meas


def offset_note(n_reported: int, names: list[str]) -> str:
    """The sentence saying which of our links the paper's values are read as ("" when none of
    ours is left out)."""
    offset = part_offset(n_reported, names)
    if not offset:
        return ""
    unmatched = ", ".join(names[:offset])
    return (
        f"The paper reports {n_reported} links; our robot has {len(names)} parts. Its values "
        f"are read as our links {names[offset]} to {names[-1]}, and our first "
        f"{'link' if offset == 1 else f'{offset} links'} ({unmatched}, the base) "
        f'{"is" if offset == 1 else "are"} not in the paper: "–" in its row.'
    )
