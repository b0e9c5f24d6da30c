"""The README's "Add your method" section, run as written: its files, then its commands in a
temporary virtual environment on top of the project's (the project's own stays untouched)."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pandas as pd
import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _section() -> str:
    text = README.read_text()
    start = text.index("## Add your method")
    ends = [text.find(h, start + 1) for h in ("\n## ", "\n### ")]
    return text[start : min(e for e in ends if e > 0)]


def _blocks(section: str) -> list[tuple[str, str]]:
    return re.findall(r"```(\w+)\n(.*?)```", section, flags=re.S)


@pytest.fixture
def plugin_env(tmp_path):
    """A venv whose site-packages hold a .pth that adds the project environment's own (pip and
    setuptools included, so no network is needed)."""
    env = tmp_path / "env"
    venv.create(env, with_pip=False)
    site = next((env / "lib").glob("python*/site-packages"))
    (site / "ppfbench_project.pth").write_text(
        f"import site; site.addsitedir({sysconfig.get_paths()['purelib']!r})\n"
    )
    for name, module in (("ppfbench", "ppfbench.cli"), ("pip", "pip")):
        launcher = env / "bin" / name
        launcher.write_text(f'#!/bin/sh\nexec "{env}/bin/python" -m {module} "$@"\n')
        launcher.chmod(0o755)
    return env


def test_the_add_your_method_section_runs_as_written(plugin_env, tiny_store, tmp_path):
    work = tmp_path / "repo"
    work.mkdir()
    blocks = _blocks(_section())
    files = [(lang, body) for lang, body in blocks if lang in ("python", "toml")]
    assert [lang for lang, _ in files] == ["python", "toml"]
    for _, body in files:
        first, rest = body.split("\n", 1)
        target = work / first.removeprefix("# ").strip()
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(rest)
    # the reproduced results the section's leaderboard joins: two of our methods
    reproduced = work / "data/quick/results/pm_videos"
    reproduced.parent.mkdir(parents=True)
    subprocess.run(
        [
            sys.executable,
            "-m",
            "ppfbench.cli",
            "evaluate",
            "--data",
            str(tiny_store),
            "--methods",
            "static,icp",
            "--out",
            str(reproduced),
            "--workers",
            "1",
        ],
        check=True,
        capture_output=True,
    )
    (work / "data/quick/pm_videos.zarr").symlink_to(tiny_store)
    [commands] = [body for lang, body in blocks if lang == "bash"]
    outputs = []
    for line in commands.strip().splitlines():
        argv = shlex.split(line.replace(".venv/bin/", f"{plugin_env}/bin/"))
        if argv[0].endswith("/pip"):  # offline: the build backend comes from the project's env
            argv += ["--no-build-isolation", "--no-index", "--no-deps", "-q"]
        if argv[0].endswith("/ppfbench") and argv[1] == "evaluate":
            argv += ["--workers", "1"]
        run = subprocess.run(argv, cwd=work, capture_output=True, text=True)
        assert run.returncode == 0, (line, run.stdout[-2000:], run.stderr[-2000:])
        outputs.append(run.stdout)
    assert "centroid-follower" in outputs[2]  # ppfbench methods lists it, with its docstring
    assert "Moves every part" in outputs[2]
    summary = pd.read_csv(work / "data/quick/results/pm_videos_mine/summary.csv")
    assert set(summary["method"]) == {"centroid-follower"}
    table = (work / "reports/mine/table1.md").read_text()
    assert all(m in table for m in ("centroid-follower", "icp", "static"))
