"""Without matplotlib (the ``[plot]`` extra) a command that draws figures says so in one line, exit 2,
before anything runs or is written; the commands that draw nothing still work (issue #21, item 7)."""

from __future__ import annotations

import subprocess
import sys

import pytest

BLOCK = """
import sys
class NoMatplotlib:
    def find_spec(self, name, path=None, target=None):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None
sys.meta_path.insert(0, NoMatplotlib())
import importlib.util
_orig = importlib.util.find_spec
importlib.util.find_spec = lambda name, *a: None if name.split(".")[0] == "matplotlib" else _orig(name, *a)
from hullnav.cli import main
sys.exit(main(sys.argv[1:]))
"""


POINTS = (
    "x,y,z\n"
    + "\n".join(
        f"{x},{y},0"
        for x, y in [
            (-0.5, -0.5),
            (0.5, -0.5),
            (0.5, 0.5),
            (-0.5, 0.5),
            (0.1, 0.2),
            (-0.2, 0.1),
            (0.3, -0.3),
            (0.0, 0.4),
        ]
    )
    + "\n"
)


def run(*args, tmp_path):
    (tmp_path / "pts.csv").write_text(POINTS)
    return subprocess.run(
        [sys.executable, "-c", BLOCK, *args], capture_output=True, text=True, cwd=tmp_path, timeout=120
    )


@pytest.mark.parametrize(
    "args",
    [
        ["reproduce", "--quick", "--out", "OUT"],
        ["validate", "--out", "OUT"],
        ["select", "pts.csv", "--plot", "OUT/x.png"],
        ["demo", "--out", "OUT"],
    ],
)
def test_plotting_commands_refuse_in_one_line(tmp_path, args):
    r = run(*args, tmp_path=tmp_path)
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "hullnav[plot]" in lines[0] and "Traceback" not in r.stderr
    assert not (tmp_path / "OUT").exists()


def test_commands_without_figures_still_run(tmp_path):
    r = run("dop", "pts.csv", tmp_path=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "PDOP" in r.stdout or "pdop" in r.stdout.lower()
