"""One direction of flow (docs/DESIGN.md): a package imports only the packages below it."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import pytest

BELOW: dict[str, set[str]] = {
    "geometry": set(),
    "infra": set(),
    "metrics": {"geometry"},
    "datasets": {"geometry", "infra"},
    "trackers": {"geometry"},
    "ppf_tracker": {"geometry", "infra", "datasets"},
    "baselines": {"geometry", "trackers", "ppf_tracker", "infra", "datasets"},
    "harness": {"geometry", "infra", "metrics", "datasets", "trackers"},
    "leaderboards": {"geometry", "infra", "metrics", "datasets", "trackers", "harness"},
}
OURS = set(BELOW) | {"ppfbench"}


@pytest.mark.parametrize("package", sorted(BELOW))
def test_a_package_imports_only_the_packages_below_it(package):
    module = __import__(package)
    names = [package] + [
        m.name for m in pkgutil.walk_packages(module.__path__, prefix=f"{package}.")
    ]
    code = (
        "import importlib, sys\n"
        f"for name in {names!r}: importlib.import_module(name)\n"
        f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({sorted(OURS)!r})))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True
    ).stdout
    imported = set(eval(out)) - {package}  # noqa: S307 (our own printed list)
    assert imported <= BELOW[package], sorted(imported - BELOW[package])
