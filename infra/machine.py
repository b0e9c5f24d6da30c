"""A description of the machine that produced a figure, printed beside every timing."""

from __future__ import annotations

import os
import platform
from collections.abc import Mapping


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


def machine_line(desc: Mapping | None = None) -> str:
    """A machine description (:func:`describe_machine`'s dict, default this machine's) in one
    line, e.g. "AMD EPYC, 2 cores, 23.5 GiB, Linux ..., Python 3.11.7, GPU: none used"; missing
    fields are left out."""
    d = describe_machine() if desc is None else desc
    parts = [str(d["cpu"])] if d.get("cpu") else []
    if d.get("cores") is not None:
        parts.append(f"{d['cores']} cores")
    if d.get("memory_gib") is not None:
        parts.append(f"{d['memory_gib']} GiB")
    if d.get("os"):
        parts.append(str(d["os"]))
    if d.get("python"):
        parts.append(f"Python {d['python']}")
    if d.get("gpu"):
        parts.append(f"GPU: {d['gpu']}")
    return ", ".join(parts)
