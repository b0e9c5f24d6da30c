"""Canonical frames of real models: the procedural families are already canonical, and a model
turned about its up axis by any quarter turn is turned back, so that its part frames, extents,
joint axes and part names are the procedural object's."""

from __future__ import annotations

import numpy as np
import pytest

from datasets import procedural
from datasets.canonical_frames import FRONT_RULES, QUARTER_TURNS
from datasets.kinematics import SapienKinematics
from datasets.part_frames import compute_part_frames
from datasets.partnet_loader import load_partnet
from datasets.partnet_writer import write_partnet_dir
from datasets.procedural import reart
from tests.partnet_fixtures import REAL_LABELS, write_real_layout

FAMILIES = {"pm_videos": procedural, "reart_videos": reart}

TURNED = {
    **{c: (REAL_LABELS[c], procedural) for c in ("laptop", "eyeglasses", "drawer")},
    "dishwasher": (({"body": "dishwasher_body", "door": "door"}, "Dishwasher"), procedural),
    "box": (({"base": "base", "lid": "lid"}, "Box"), reart),
    "stapler": (({"base": "base", "arm": "arm"}, "Stapler"), reart),
    "cutter": (({"handle": "handle", "blade": "blade"}, "Cutter"), reart),
}
"""Per category with a front rule: the labels and meta.json category written, and the family."""


def test_every_category_with_a_front_rule_is_tested_turned():
    assert set(TURNED) == set(FRONT_RULES)


@pytest.mark.parametrize(
    ("dataset", "category"),
    [(d, c) for d, family in FAMILIES.items() for c in family.CATEGORIES],
)
def test_the_procedural_families_are_already_canonical(tmp_path, dataset, category):
    family = FAMILIES[dataset]
    for instance in (0, 1, family.N_INSTANCES - 1):
        spec = family.make_object(category, instance)
        obj = load_partnet(write_partnet_dir(spec, tmp_path / f"{instance:04d}"), category)
        assert np.array_equal(obj.canonical_from_root, np.eye(3)), (category, instance)


def _frames_by_name(obj):
    """Per part name: extents and box centre in the canonical frame at rest; per child part:
    its joint's axis in the parent part frame."""
    rest = SapienKinematics(obj).link_poses(obj.rest_qpos)
    frames = compute_part_frames(obj, rest)
    centres = (rest @ frames.link_from_part)[:, :3, 3]
    names = obj.part_names
    boxes = {n: np.r_[e, c] for n, e, c in zip(names, frames.extents, centres, strict=True)}
    axes = {names[j.child]: frames.axis_direction[i] for i, j in enumerate(obj.joints)}
    return boxes, axes


@pytest.mark.parametrize("category", sorted(TURNED))
@pytest.mark.parametrize("turns", [1, 2, 3])
def test_a_turned_model_is_turned_back(tmp_path, category, turns):
    (labels, model_cat), family = TURNED[category]
    spec = family.make_object(category, 2)
    turned = load_partnet(
        write_real_layout(spec, tmp_path / "real", labels, model_cat, quarter_turns=turns),
        category,
    )
    np.testing.assert_array_equal(turned.canonical_from_root, QUARTER_TURNS[(4 - turns) % 4])
    ours = load_partnet(write_partnet_dir(spec, tmp_path / "ours"), category)
    assert sorted(turned.part_names) == sorted(ours.part_names)
    got, want = _frames_by_name(turned), _frames_by_name(ours)
    for name, box in want[0].items():  # SAPIEN's float32 poses: micrometres
        np.testing.assert_allclose(got[0][name], box, atol=1e-5, err_msg=name)
    for name, axis in want[1].items():
        np.testing.assert_allclose(got[1][name], axis, atol=1e-5, err_msg=name)
