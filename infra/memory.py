"""How this process's C allocator returns freed memory: kept for reuse instead of unmapped.

A generated frame makes dozens of image-sized numpy temporaries (a 480 x 640 float32 image is
1.2 MB). glibc's malloc serves blocks that large from fresh ``mmap`` pages and gives them back on
``free`` (its thresholds adapt, but the heap's top is trimmed again as soon as 2 thresholds' worth
is free), so the next frame pays a page fault for every 4 KiB page of every temporary again: on
the 2-core AMD EPYC VM, 2,800 faults and 8 ms of kernel time per sensor-noise frame of a ReArt
drawer (20 frames, 3 repetitions: 28.1 ms per frame with glibc's defaults, 16.5 ms with the
settings below and no fault at all; 2026-12-24). The settings change where a block comes from,
never what a computation gives: the stores and the tracks are byte-identical either way
(docs/CHANGES.md has the check).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

MMAP_THRESHOLD_BYTES = 32 << 20
"""Blocks up to this size come from the heap, not from their own mappings (glibc's maximum)."""

TRIM_THRESHOLD_BYTES = 256 << 20
"""Free memory at the heap's top is returned to the system only beyond this."""

MALLOC_ENV = {
    "MALLOC_MMAP_THRESHOLD_": str(MMAP_THRESHOLD_BYTES),
    "MALLOC_TRIM_THRESHOLD_": str(TRIM_THRESHOLD_BYTES),
}
"""The same settings as environment variables, read by glibc when a process starts (for
processes this one does not run Python in first: Ray's workers)."""

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3


def keep_freed_memory() -> bool:
    """Apply the thresholds above to this process (glibc's ``mallopt``); False where the C
    library is not glibc (macOS, musl), which keeps its own defaults."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    ok = mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES) == 1
    return mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES) == 1 and ok
