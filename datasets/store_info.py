"""A human summary of a store (``ppfbench info``)."""

from __future__ import annotations

from collections import defaultdict

from datasets.store import Store, completed_videos


def _human(n: float) -> str:
    for unit in ("B", "KB", "MB", "GB"):
        if n < 1024 or unit == "GB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    return f"{n:.1f} GB"


def summarise(store: Store) -> str:
    """Several lines: dataset, state, then one line per category and split."""
    attrs = store.attrs
    done = completed_videos(store.path)
    planned = store.video_ids
    lines = [
        f"store     {store.path}",
        f"dataset   {attrs['dataset']} (profile {attrs['config'].get('profile')}, "
        f"seed {attrs['seed']}, "
        f"schema {attrs['ppfbench_schema']}, ppfbench {attrs['package_version']})",
        f"state     {'complete' if attrs.get('complete') else 'INCOMPLETE'}: "
        f"{len(done & set(planned))} of {len(planned)} videos written",
        f"on disk   {_human(store.path.disk_usage())}",
    ]
    rows: dict = defaultdict(lambda: {"instances": set(), "videos": 0, "frames": 0})
    parts: dict[str, list[str]] = {}
    for vid in planned:
        if vid not in done:
            continue
        info = store.videos_by_id([vid])[0]
        key = (info.attrs["category"], info.attrs["split"])
        rows[key]["instances"].add(info.attrs["instance_id"])
        rows[key]["videos"] += 1
        rows[key]["frames"] += info.n_frames
        parts[info.attrs["category"]] = info.parts
    lines.append("")
    lines.append(
        f"{'category':<12}{'split':<7}{'instances':>10}{'videos':>8}{'frames':>8}  "
        f"{'split size':>10}  parts"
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
    return "\n".join(lines)
