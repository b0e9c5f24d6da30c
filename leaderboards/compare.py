"""Two results folders of the same videos side by side: did a change move a method's means?

``ppfbench compare BEFORE AFTER`` answers the question every tuning step asks (a new setting, a
new checkpoint, another revision of a method): per method present in both folders, the mean over
category-parts before and after and the difference with its 95% interval, the videos resampled
in pairs (:mod:`leaderboards.uncertainty`), and the share of videos with a part lost. Both folders
must have been made on one store (the same store attributes), so that a video id names the same
video in both, and score the same frames of the same videos (the same split, frame stride and
categories: :data:`PAIRED`). Several pairs of folders (one pair per store: validation videos
drawn with several seeds) are pooled: their videos are resampled together, each named by its
pair.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence

import pandas as pd

from harness.runner import EvalConfig
from leaderboards.build import Results
from leaderboards.formatting import format_difference, format_number
from leaderboards.uncertainty import DRAWS, mean_intervals

COMPARE_COLUMNS = [
    "dataset", "category", "method", "videos", "rot_before", "rot_after", "rot_diff",
    "rot_diff_low", "rot_diff_high", "trans_before", "trans_after", "trans_diff", "trans_diff_low",
    "trans_diff_high", "lost_before", "lost_after",
]  # fmt: skip
"""Rotation in degrees, translation in centimetres, lost as the share of videos; ``category``
is ``all`` unless the rows are per category."""


_CHOOSING = ("split", "frame_stride", "categories")


class CompareError(ValueError):
    """Two results folders that cannot be compared (one sentence for the user)."""


PAIRED = {
    name: list(value) if isinstance(value, tuple) else value
    for name, value in (
        (f.name, f.default) for f in dataclasses.fields(EvalConfig) if f.name in _CHOOSING
    )
}
"""The settings of run.json's ``config`` that choose the videos and frames scored, with the
default of each (:class:`harness.runner.EvalConfig`'s) for a record written before it existed:
two folders compared must agree on all of them."""


def _store_key(run: dict) -> str:
    return json.dumps(run.get("store_attrs") or {}, sort_keys=True, default=str)


def _paired_setting(run: dict, name: str):
    value = (run.get("config") or {}).get(name, PAIRED[name])
    return list(value) if name == "categories" else value


def _shown_setting(name: str, value) -> str:
    if name == "categories":
        return ", ".join(value) or "all"
    return str(value)


def _check_pair(before: Results, after: Results) -> None:
    """Refuse a pair of folders whose videos or frames are not the same ones.

    Raises:
        CompareError: a folder without run.json or per_frame.parquet, two stores, or another
            split, frame stride or choice of categories.
    """
    for r in (before, after):
        missing = [name for name in ("run.json", "per_frame.parquet") if name in r.absent]
        if missing:
            raise CompareError(
                f"{r.folder} has no {' and no '.join(missing)}, which a comparison needs."
            )
    if _store_key(before.run) != _store_key(after.run):
        raise CompareError(
            f"{before.folder} and {after.folder} were made on different stores (their run.json "
            "store attributes differ), so their videos are not the same videos."
        )
    for name in PAIRED:
        was, now = _paired_setting(before.run, name), _paired_setting(after.run, name)
        if was != now:
            raise CompareError(
                f"{before.folder} and {after.folder} differ in {name.replace('_', ' ')} "
                f"({_shown_setting(name, was)} and {_shown_setting(name, now)}): a paired "
                "comparison needs the same videos and frames."
            )
    for r in (before, after):
        if not len(r.per_frame):
            raise CompareError(f"{r.folder} has no per-frame rows (every video failed?).")


def _check_once(folders: Sequence[Results], side: str) -> None:
    seen = set()
    for r in folders:
        if str(r.folder) in seen:
            raise CompareError(f"{r.folder} is given twice {side}: each folder is pooled once.")
        seen.add(str(r.folder))


def _lost_share(rows: pd.DataFrame) -> float:
    return float(rows.groupby("video")["lost"].any().mean()) if len(rows) else float("nan")


def _pooled(folders: Sequence[Results]) -> pd.DataFrame:
    """The folders' per-frame rows, each video named by its folder's place in the list (the
    same id in two stores is two videos)."""
    if len(folders) == 1:
        return folders[0].per_frame
    return pd.concat(
        [f.per_frame.assign(video=f"{i}:" + f.per_frame["video"].astype(str)) for i, f in
         enumerate(folders)],
        ignore_index=True,
    )  # fmt: skip


def _groups(a: pd.DataFrame, b: pd.DataFrame, by_category: bool):
    """(dataset, category, before rows, after rows): each dataset's (category ``all``), then,
    with ``by_category``, each of its categories in name order."""
    for dataset in dict.fromkeys(a["dataset"]):
        da, db = a[a["dataset"] == dataset], b[b["dataset"] == dataset]
        yield dataset, "all", da, db
        for category in sorted(set(da["category"])) if by_category else ():
            yield dataset, category, da[da["category"] == category], db[db["category"] == category]


def compare_results(
    before: Results | Sequence[Results],
    after: Results | Sequence[Results],
    methods: tuple[str, ...] = (),
    by_category: bool = False,
) -> pd.DataFrame:
    """Each method's means in two results folders of one store, and their paired difference.

    Args:
        before, after: the folders (``leaderboards.build.read_results``), or as many of each,
            the i-th before and the i-th after of one store; their videos are pooled.
        methods: the methods compared (default: every method with rows in both).
        by_category: a row per category too (each category's videos resampled alone), after
            its dataset's.

    Returns:
        One row per (dataset, method), and with ``by_category`` per (dataset, category,
        method) after it, columns :data:`COMPARE_COLUMNS`; ``videos`` counts the videos with
        rows in both (only those are compared).

    Raises:
        CompareError: unequal lists, a folder given twice on one side, a pair that does not
            score the same videos and frames (:func:`_check_pair`), or no method in both.
    """
    befores = [before] if isinstance(before, Results) else list(before)
    afters = [after] if isinstance(after, Results) else list(after)
    _check_once(befores, "before")
    _check_once(afters, "after")
    if len(befores) != len(afters) or not befores:
        raise CompareError(
            f"{len(befores)} folder(s) before and {len(afters)} after: give one after for each "
            "before, of the same store"
        )
    for b, a in zip(befores, afters, strict=True):
        _check_pair(b, a)
    was_frames, now_frames = _pooled(befores), _pooled(afters)
    common = [m for m in dict.fromkeys(was_frames["method"]) if m in set(now_frames["method"])]
    if not common:
        raise CompareError(
            f"no method is in both {', '.join(str(b.folder) for b in befores)} and "
            f"{', '.join(str(a.folder) for a in afters)}."
        )
    wanted = list(methods) or common
    missing = [m for m in wanted if m not in common]
    if missing:
        raise CompareError(
            f"not in both folders: {', '.join(missing)}; in both: {', '.join(common) or 'none'}."
        )
    rows = []
    for method in wanted:
        a = was_frames[was_frames["method"] == method]
        b = now_frames[now_frames["method"] == method]
        videos = sorted(set(a["video"]) & set(b["video"]))
        a, b = a[a["video"].isin(videos)], b[b["video"].isin(videos)]
        for dataset, category, da, db in _groups(a, b, by_category):
            both = pd.concat([da.assign(method="before"), db.assign(method="after")])
            res = mean_intervals(both, reference="before").set_index("method")
            was, out = res.loc["before"], res.loc["after"]
            rows.append(
                {
                    "dataset": dataset,
                    "category": category,
                    "method": method,
                    "videos": int(da["video"].nunique()),
                    "rot_before": was["rot_err_deg"],
                    "rot_after": out["rot_err_deg"],
                    "rot_diff": out["rot_err_deg_diff"],
                    "rot_diff_low": out["rot_err_deg_diff_low"],
                    "rot_diff_high": out["rot_err_deg_diff_high"],
                    "trans_before": was["trans_err_m"],
                    "trans_after": out["trans_err_m"],
                    "trans_diff": out["trans_err_m_diff"],
                    "trans_diff_low": out["trans_err_m_diff_low"],
                    "trans_diff_high": out["trans_err_m_diff_high"],
                    "lost_before": _lost_share(da),
                    "lost_after": _lost_share(db),
                }
            )
    return pd.DataFrame(rows, columns=COMPARE_COLUMNS)


def compare_markdown(table: pd.DataFrame, before: str, after: str) -> str:
    """:func:`compare_results` as a Markdown table, with what its columns mean (a category
    column where the rows are per category)."""
    per_category = bool((table["category"] != "all").any())
    lines = [
        f"before: {before}",
        f"after: {after}",
        "",
        "Means over category-parts of the videos in both; Δ: after less before, with its 95% "
        f"interval over {DRAWS} bootstrap draws of those videos, paired (an interval that "
        "holds 0: these videos cannot tell the two apart); lost: the share of videos with a "
        "part lost.",
        "",
        "| dataset |" + (" category |" if per_category else "") + " method | videos "
        "| rotation (deg) | Δ rotation | translation (cm) | Δ translation | lost |",
        "|---|" + ("---|" if per_category else "") + "---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in table.itertuples():
        where = f"{r.dataset} | {r.category}" if per_category else r.dataset
        lines.append(
            f"| {where} | {r.method} | {r.videos} | "
            f"{format_number(r.rot_before, 2)} -> {format_number(r.rot_after, 2)} | "
            f"{format_difference(r.rot_diff, r.rot_diff_low, r.rot_diff_high, 2)} | "
            f"{format_number(r.trans_before, 2)} -> {format_number(r.trans_after, 2)} | "
            f"{format_difference(r.trans_diff, r.trans_diff_low, r.trans_diff_high, 2)} | "
            f"{format_number(r.lost_before, 2)} -> {format_number(r.lost_after, 2)} |"
        )
    return "\n".join(lines) + "\n"
