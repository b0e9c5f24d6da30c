"""PPF-Tracker's point assignment: the mask head's logits with the geometric prior, and the
"no part" class for support and clutter in the crop."""

from __future__ import annotations

import numpy as np

from ppf_tracker.segmentation import assign_points

SIGMA, D_MAX = 0.01, 0.05


def _points() -> tuple[np.ndarray, np.ndarray]:
    """Four points, two parts: (mask logits (4, 2), model distances (4, 2) metres).

    0: on part 0's surface, the mask unsure of every part (clutter-like logits);
    1: far from both parts, the mask unsure of every part (clutter);
    2: far from both parts, the mask sure of part 1 (a part that moved past its model);
    3: between the parts, 1 cm from part 0 and 3 cm from part 1, the mask leaning to part 1.
    """
    logits = np.array([[-4.0, -5.0], [-4.0, -5.0], [-6.0, 3.0], [-1.0, 1.0]])
    distance = np.array([[0.0, 0.2], [0.3, 0.2], [0.4, 0.3], [0.01, 0.03]])
    return logits, distance


def test_without_outliers_every_point_goes_to_a_part() -> None:
    logits, distance = _points()
    labels = assign_points(logits, distance, SIGMA, D_MAX)
    np.testing.assert_array_equal(labels, [0, 0, 1, 0])


def test_with_outliers_only_the_far_unsure_point_is_no_part() -> None:
    logits, distance = _points()
    labels = assign_points(logits, distance, SIGMA, D_MAX, outliers=True)
    np.testing.assert_array_equal(labels, [0, 2, 1, 0])


def test_the_no_part_class_changes_nothing_where_the_mask_claims_a_part() -> None:
    rng = np.random.default_rng(0)
    logits = rng.normal(size=(500, 3)) * 3
    logits[np.arange(500), rng.integers(0, 3, 500)] = 0.5  # some part over even odds
    distance = rng.uniform(0, 0.2, (500, 3))
    np.testing.assert_array_equal(
        assign_points(logits, distance, SIGMA, D_MAX, outliers=True),
        assign_points(logits, distance, SIGMA, D_MAX),
    )


def test_no_points_give_no_labels() -> None:
    labels = assign_points(np.zeros((0, 2)), np.zeros((0, 2)), SIGMA, D_MAX, outliers=True)
    assert labels.shape == (0,)
