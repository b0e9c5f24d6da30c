"""summary.csv's joint cells: one joint type gives its mean and unit; instances whose joints at
one part differ in type give no mean (their units differ); old results without joint2 columns."""

from __future__ import annotations

import numpy as np
import pandas as pd

from harness.summary import _joint_cells


def _rows(types, errors, types2=None, errors2=None) -> pd.DataFrame:
    rows = pd.DataFrame({"joint_type": types, "joint_err": errors})
    if types2 is not None:
        rows["joint2_type"], rows["joint2_err"] = types2, errors2
    return rows


def test_one_type_gives_its_mean_and_unit():
    cells = _joint_cells(_rows(["revolute"] * 3, [1.0, 2.0, 6.0]), "")
    assert cells == {"joint_err": 3.0, "joint_unit": "deg"}
    cells = _joint_cells(_rows(["prismatic", "prismatic", "revolute"], [0.1, 0.2, 30.0]), "")
    assert np.isnan(cells["joint_err"]) and cells["joint_unit"] == "mixed"


def test_a_root_part_and_old_results_have_no_joint2():
    root = _joint_cells(_rows(["", ""], [np.nan, np.nan]), "")
    assert np.isnan(root["joint_err"]) and root["joint_unit"] == ""
    old = _joint_cells(_rows(["revolute"], [1.0]), "2")  # no joint2 columns
    assert np.isnan(old["joint2_err"]) and old["joint2_unit"] == ""
    # rows resumed across the change: joint2_type NaN on the old rows
    mixed_age = _rows(["prismatic"] * 2, [0.1, 0.1], [np.nan, "revolute"], [np.nan, 4.0])
    assert _joint_cells(mixed_age, "2") == {"joint2_err": 4.0, "joint2_unit": "deg"}
