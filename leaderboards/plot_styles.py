"""How each method is drawn: colour, line style, marker and legend label.

Methods whose per-frame errors are identical (the same configuration under two names, such as
``ppf-tracker`` and ``ppf-tracker/kf-dynamic``) would draw one curve exactly over the other: they
are drawn once, and the legend names them together ("a = b, identical errors"). Every other
method has its own colour and marker, so close curves stay apart; privileged methods (ground-truth
part labels) are dashed and marked with a dagger.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

DAGGER = "†"
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">")
ERROR_COLUMNS = ("rot_err_deg", "trans_err_m")
"""The errors whose equality makes two methods coincide."""
KEY_COLUMNS = ("category", "video", "frame", "part")


def _errors_of(rows: pd.DataFrame) -> np.ndarray:
    keys = [c for c in KEY_COLUMNS if c in rows.columns]
    ordered = rows.sort_values(keys, kind="stable") if keys else rows
    return ordered[list(ERROR_COLUMNS)].to_numpy(float)


def _keys_of(rows: pd.DataFrame) -> pd.DataFrame:
    keys = [c for c in KEY_COLUMNS if c in rows.columns]
    return rows[keys].sort_values(keys, kind="stable").reset_index(drop=True)


def coinciding_methods(per_frame: pd.DataFrame) -> dict[str, list[str]]:
    """Methods grouped by identical per-frame errors, in order of appearance.

    Two methods coincide when they scored the same (category, video, frame, part) rows with
    exactly equal rotation and translation errors (NaN equal to NaN).

    Returns:
        The first method of each group -> every method of the group (itself first).
    """
    groups: dict[str, list[str]] = {}
    seen: dict[str, tuple[pd.DataFrame, np.ndarray]] = {}
    for method, rows in per_frame.groupby("method", sort=False):
        keys, errors = _keys_of(rows), _errors_of(rows)
        for first, (first_keys, first_errors) in seen.items():
            if (
                errors.shape == first_errors.shape
                and keys.equals(first_keys)
                and np.array_equal(errors, first_errors, equal_nan=True)
            ):
                groups[first].append(method)
                break
        else:
            seen[method] = (keys, errors)
            groups[method] = [method]
    return groups


def method_styles(per_frame: pd.DataFrame) -> dict[str, dict]:
    """Colour, line style, marker and legend label of every drawn method, in order of appearance.

    Returns:
        The first method of each group of :func:`coinciding_methods` ->
        ``{"color", "linestyle", "marker", "label", "tick_label", "privileged", "members"}``;
        a privileged method is dashed and its name carries a dagger; a group's label names
        every member, "a = b (identical errors)", and its ``tick_label`` (an axis label beside
        a panel, where a long line would squeeze the panels to nothing) one member per line,
        "a" over "= b".
    """
    cmap = plt.get_cmap("tab10")
    privileged = per_frame.groupby("method", sort=False)["privileged"].first().map(bool)
    styles = {}
    for i, (first, members) in enumerate(coinciding_methods(per_frame).items()):
        names = [f"{m}{DAGGER}" if privileged[m] else m for m in members]
        label = " = ".join(names) + (" (identical errors)" if len(members) > 1 else "")
        priv = bool(privileged[first])
        styles[first] = {
            "color": cmap(i % 10),
            "linestyle": "--" if priv else "-",
            "marker": MARKERS[i % len(MARKERS)],
            "label": label,
            "tick_label": "\n= ".join(names),
            "privileged": priv,
            "members": members,
        }
    return styles


def line_handle(style: dict) -> plt.Line2D:
    """A legend handle of a method's line (colour, style, marker)."""
    return plt.Line2D(
        [], [], color=style["color"], linestyle=style["linestyle"], marker=style["marker"], ms=5
    )


def markevery(n_points: int, index: int, n_markers: int = 8) -> tuple[int, int]:
    """(first, step) of the markers of the ``index``-th method's curve of ``n_points``: about
    ``n_markers`` per curve, each method's shifted, so near curves do not hide each other's."""
    step = max(1, n_points // n_markers)
    return index % step, step
