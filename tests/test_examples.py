"""The examples run: the on-board C++ example (on-board flags, headers alone) agrees with Python."""

from __future__ import annotations

import numpy as np
import pytest

import hullnav
from cpp_build import ROOT, build, have_compiler, prebuild, run

ONBOARD = ROOT / "examples" / "onboard.cpp"
prebuild(ONBOARD)


@pytest.mark.skipif(not have_compiler(), reason="no C++ compiler")
def test_onboard_example_matches_python(tmp_path):
    out = run(build(ONBOARD, tmp_path))
    rows = {line.split()[0]: line.split()[1:] for line in out.splitlines()}
    pts = np.array(rows["points"], dtype=float).reshape(-1, 3)
    cam = hullnav.Camera.paper()
    pose = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30, 10, 25], degrees=True)
    for method in ("hull", "exchange", "optimal"):
        r = rows[method]
        pdop, adop = float(r[0]), float(r[1])
        idx = np.array(r[2:], dtype=np.int64)
        s = hullnav.select(cam, pose, pts, method=method, time_limit=0.05 if method == "optimal" else None)
        assert pdop == pytest.approx(s.pdop, rel=1e-12)  # the same engine on both sides
        assert adop == pytest.approx(s.adop, rel=1e-12)
        np.testing.assert_array_equal(idx, s.indices)


def test_quickstart_runs():
    import subprocess
    import sys

    res = subprocess.run([sys.executable, str(ROOT / "examples" / "quickstart.py")], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert "optimal" in res.stdout and "pose from" in res.stdout


def test_readme_worked_example_prints_what_the_readme_shows():
    """The README's worked example output is what examples/quickstart.py prints (times masked)."""
    import re
    import subprocess
    import sys

    readme = (ROOT / "README.md").read_text()
    i = readme.index("## Worked example")
    block = readme[readme.index("```console\n", i) + len("```console\n") :]
    block = block[: block.index("```")]
    res = subprocess.run([sys.executable, str(ROOT / "examples" / "quickstart.py")], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    mask = lambda t: re.sub(r"\(\d+ µs\)", "(… µs)", t).strip().splitlines()  # noqa: E731
    assert mask(res.stdout) == mask(block)
