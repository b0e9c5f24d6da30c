"""A method that lives in another Python environment (a methods file names its interpreter): the
harness starts its tracker process there and speaks the same frame protocol with it."""

from __future__ import annotations

import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[1]

PLUGIN = '''
import importlib.util

from trackers.protocol import PartEstimates


class OtherEnvHold:
    """Keeps the initial state; refuses to run where the harness's own packages are."""

    uses = frozenset()

    def reset(self, init):
        for name in ("zarr", "torch", "datasets"):
            if importlib.util.find_spec(name) is not None:
                raise RuntimeError(f"{name} is importable: not a separate environment")
        self._est = PartEstimates(init.part_poses.copy(), init.part_extents.copy())

    def step(self, obs):
        return self._est
'''


@pytest.fixture
def other_env(tmp_path) -> Path:
    """A second venv with numpy, ppfbench's trackers and geometry packages (the repository's
    source folders, nothing installed) and one plugin; none of the harness's other packages."""
    env = tmp_path / "env2"
    venv.create(env, with_pip=False)
    site = next((env / "lib").glob("python*/site-packages"))
    ours = Path(sysconfig.get_paths()["purelib"])
    for name in ("numpy", "numpy.libs"):
        if (ours / name).exists():
            (site / name).symlink_to(ours / name)
    src = tmp_path / "ppfbench_src"  # only the two packages a tracker's process needs
    src.mkdir()
    for package in ("trackers", "geometry"):
        (src / package).symlink_to(REPO / package)
    (site / "ppfbench_src.pth").write_text(f"{src}\n")
    (site / "other_env_plugin.py").write_text(PLUGIN)
    dist = site / "other_env_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: other-env-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(
        "[ppfbench.trackers]\nother-env-hold = other_env_plugin:OtherEnvHold\n"
    )
    return env


def test_a_method_from_another_environment_is_evaluated_there(other_env, tiny_store, tmp_path):
    methods_file = tmp_path / "methods.toml"
    methods_file.write_text(
        f'[old-hold]\npython = "{other_env}/bin/python"\nmethod = "other-env-hold"\n'
        'description = "held initial state, from a second venv"\n'
    )
    out = tmp_path / "r"
    run = subprocess.run(
        [sys.executable, "-m", "ppfbench.cli", "evaluate", "--data", str(tiny_store)]
        + ["--methods", "old-hold,static", "--out", str(out), "--methods-file", str(methods_file)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    failures = pd.read_csv(out / "failures.csv")
    assert failures.empty, failures.to_string()
    summary = pd.read_csv(out / "summary.csv")
    by = {m: g.set_index(["category", "part"]) for m, g in summary.groupby("method")}
    np.testing.assert_allclose(
        by["old-hold"]["rot_err_deg"], by["static"]["rot_err_deg"], atol=1e-9
    )


def test_a_bad_methods_file_is_one_sentence(tiny_store, tmp_path):
    from typer.testing import CliRunner

    from ppfbench.cli import app

    bad = tmp_path / "methods.toml"
    bad.write_text('[x]\npython = "/nowhere/bin/python"\n')
    args = ["evaluate", "--data", str(tiny_store), "--methods", "x", "--out", str(tmp_path / "r")]
    res = CliRunner().invoke(app, [*args, "--methods-file", str(bad)])
    assert res.exit_code == 2 and "is not an executable interpreter" in res.output
