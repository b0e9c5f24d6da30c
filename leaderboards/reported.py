"""The numbers the PPF-Tracker paper reports (its Tables 1-4), packaged with the leaderboards.

``reported_tables.csv`` holds the paper's result tables (docs/PAPER.md): one row per table x
category x method x variant x part, long format. Units: rotation error in degrees, translation
error in metres, 3D IoU in percent, inference time in seconds per frame (NVIDIA RTX 4090, as the
paper states). Missing values are empty. See docs/PAPER.md for what each table holds.
"""

from __future__ import annotations

from importlib import resources

import pandas as pd

REPORTED_FILE = "reported_tables.csv"

REPORTED_COLUMNS = [
    "table", "dataset", "category", "method", "variant", "part_index", "rot_err_deg",
    "trans_err_m", "iou_3d_pct", "time_s_per_frame",
]  # fmt: skip

PAPER_GPU = "NVIDIA RTX 4090"
"""The hardware the paper's inference times were measured on."""

ASSUMED_PART_ORDER: dict[str, str] = {
    "laptop": "base, lid",
    "eyeglasses": "frame, left temple, right temple",
    "drawer": "body, then the drawers",
}
"""The part order assumed for the paper's rows (docs/PAPER.md); the paper names no parts."""

PART_ORDER_ASSUMPTION = (
    "The paper does not name the parts behind its per-part values; their order is an assumption "
    "(docs/PAPER.md): laptop: base, lid; eyeglasses: frame, left temple, right temple; drawer: "
    "body, then the drawers; every other category: the order of our measured parts."
)


def load_reported() -> pd.DataFrame:
    """The paper's numbers, one row per table x category x method x variant x part.

    Returns:
        Columns ``REPORTED_COLUMNS``; ``variant`` is ``""`` where the paper has none (tables 1, 3
        and 4), ``part_index`` is an int, the value columns are float (NaN where not reported):
        ``rot_err_deg`` (deg), ``trans_err_m`` (m), ``iou_3d_pct`` (%), ``time_s_per_frame`` (s).
    """
    source = resources.files("leaderboards").joinpath(REPORTED_FILE)
    with resources.as_file(source) as path:
        frame = pd.read_csv(path, dtype={"variant": str}, keep_default_na=False, na_values=[""])
    frame["variant"] = frame["variant"].fillna("").astype(str)
    frame["part_index"] = frame["part_index"].astype(int)
    for col in ("rot_err_deg", "trans_err_m", "iou_3d_pct", "time_s_per_frame"):
        frame[col] = frame[col].astype(float)
    return frame[REPORTED_COLUMNS]
