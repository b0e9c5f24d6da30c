"""A description of the machine that produced a figure, printed beside every timing."""

from __future__ import annotations

import os
import platform


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def _memory_gib() -> float | None:
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal"):
                    return round(int(line.split()[1]) / 1024**2, 1)
    except OSError:
        pass
    return None


def describe_machine() -> dict:
    """CPU model, usable cores, memory, OS and Python version, as a JSON-ready dict."""
    return {
        "cpu": _cpu_model(),
        "cores": len(os.sched_getaffinity(0))
        if hasattr(os, "sched_getaffinity")
        else os.cpu_count(),
        "memory_gib": _memory_gib(),
        "os": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
        "gpu": "none used",
    }


def machine_line(desc: dict | None = None) -> str:
    """The description in one line, e.g. for a table's footnote."""
    d = desc or describe_machine()
    return f"{d['cpu']}, {d['cores']} cores, {d['memory_gib']} GiB, {d['os']}, Python {d['python']}"
