"""A human summary of a store (``ppfbench info``)."""

from __future__ import annotations

from collections import defaultdict

from datasets.store import Store, completed_videos

LEGEND = (
    "instances: instances with videos written in this store.\n"
    "in split: the category's instances that its fixed instance split assigns to train or test\n"
    "  (videos are made from the first of them; ppfbench train --source stream draws frames\n"
    "  from every train one)."
)
"""What the table's two instance columns count."""


def _human(n: float) -> str:
    for unit in ("B", "KB", "MB", "GB"):
        if n < 1024 or unit == "GB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    return f"{n:.1f} GB"


def state_line(store: Store, done: set[str]) -> str:
    """``complete: N videos``, or for an interrupted store how many planned videos are
    missing (the written ones are those with their completion mark)."""
    planned = store.video_ids
    written = len(done & set(planned))
    if store.attrs.get("complete"):
        return f"complete: {written} of {len(planned)} videos written"
    return (
        f"INCOMPLETE: {written} of {len(planned)} videos written, {len(planned) - written} "
        "missing (run the same generate command again to finish it)"
    )


def summarise(store: Store) -> str:
    """Several lines: dataset, state, then one line per category and split, then a legend.

    Only written videos are read, so an incomplete store (open it with ``check_videos=False``)
    is summarised too.
    """
    attrs = store.attrs
    done = completed_videos(store.path)
    planned = store.video_ids
    config = attrs["config"]
    made = (
        f"imported by {config['importer']}"
        if "importer" in config
        else f"profile {config.get('profile')}"
    )
    lines = [
        f"store     {store.path}",
        f"dataset   {attrs['dataset']} ({made}, "
        f"seed {attrs['seed']}, "
        f"schema {attrs['ppfbench_schema']}, ppfbench {attrs['package_version']})",
        f"state     {state_line(store, done)}",
        f"on disk   {_human(store.path.disk_usage())}",
    ]
    rows: dict = defaultdict(lambda: {"instances": set(), "videos": 0, "frames": 0})
    parts: dict[str, tuple[str, ...]] = {}
    for vid in planned:
        if vid not in done:
            continue
        meta = store.video(vid)
        key = (meta.category, meta.split)
        rows[key]["instances"].add(meta.instance_id)
        rows[key]["videos"] += 1
        rows[key]["frames"] += meta.n_frames
        parts[meta.category] = meta.parts
    lines.append("")
    lines.append(
        f"{'category':<12}{'split':<7}{'instances':>10}{'videos':>8}{'frames':>8}  "
        f"{'in split':>10}  parts"
    )
    for category, split in attrs["splits"].items():
        for name in ("train", "test"):
            row = rows.get((category, name), {"instances": set(), "videos": 0, "frames": 0})
            lines.append(
                f"{category:<12}{name:<7}{len(row['instances']):>10}{row['videos']:>8}"
                f"{row['frames']:>8}  {len(split[name]):>10}  {', '.join(parts.get(category, []))}"
            )
    total_frames = sum(r["frames"] for r in rows.values())
    lines.append(
        f"{'total':<19}{sum(len(r['instances']) for r in rows.values()):>10}"
        f"{sum(r['videos'] for r in rows.values()):>8}{total_frames:>8}"
    )
    lines.append("")
    lines.append(LEGEND)
    return "\n".join(lines)
