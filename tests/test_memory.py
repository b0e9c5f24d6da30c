"""infra.memory: freed image-sized blocks are kept for reuse, so repeating a frame's work costs
no new page faults."""

from __future__ import annotations

import subprocess
import sys

import pytest

_CYCLES = r"""
import resource, sys
import numpy as np
from infra.memory import keep_freed_memory
if sys.argv[1] == "keep":
    assert keep_freed_memory()
def frame():  # temporaries of several image sizes, as the sensor-noise model makes them
    for shape in ((480, 640), (482, 642), (480, 640, 3)):
        a = np.ones(shape, np.float32)
        b = a * 2 + 1
        del a, b
frame()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    frame()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def _faults(mode: str) -> int:
    out = subprocess.run(
        [sys.executable, "-c", _CYCLES, mode], check=True, capture_output=True, text=True
    )
    return int(out.stdout.strip())


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_kept_memory_makes_repeated_frames_fault_free():
    pages = 20 * 2 * (480 * 640 * 4 * 5) // 4096  # 20 frames of two arrays of 5 image planes
    kept = _faults("keep")
    assert kept < pages // 100
    # glibc's defaults give (most of) the pages back and fault them in again
    assert _faults("default") > pages // 2
