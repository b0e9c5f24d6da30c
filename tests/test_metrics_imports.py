"""metrics imports nothing else of ours (docs/DESIGN.md: one direction of flow)."""

from __future__ import annotations

import subprocess
import sys

OURS = ("datasets", "baselines", "ppf_tracker", "leaderboards", "ppfbench")


def test_metrics_imports_none_of_our_other_packages():
    code = (
        "import sys, metrics, metrics.bench\n"
        f"ours = {OURS!r}\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ours)\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
