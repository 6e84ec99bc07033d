"""The selection headers alone (-fno-exceptions -Werror, no Python): no heap allocation on the
single-threaded paths, optimal == brute force (single and multithreaded), bounds below the optimum,
a capacity error for a short workspace, and clean under AddressSanitizer/UBSan."""

from __future__ import annotations

import numpy as np
import pytest

import hullnav
from cpp_build import ROOT, have_compiler, program_fixture, run

pytestmark = pytest.mark.skipif(not have_compiler(), reason="no C++ compiler")
SRC = ROOT / "tests" / "cpp" / "test_select.cpp"
CAM = hullnav.Camera.paper()
POS, ANG = [0.5, 1.0, 10.0], np.radians([30.0, 10.0, 25.0])


def problems():
    out = []
    for t, (n, k, crit, planar) in enumerate(
        [(10, 5, 0, True), (12, 6, 1, False), (11, 6, 2, True), (12, 6, 3, False), (14, 5, 0, True)]
    ):
        rng = np.random.default_rng([t, 99])
        z = np.zeros(n) if planar else rng.uniform(-0.3, 0.3, n)
        out.append((np.c_[rng.uniform(-0.5, 0.5, (n, 2)), z], k, crit))
    return out


def text(probs):
    lines = [
        f"{CAM.fx!r} {CAM.fy!r} {CAM.cx!r} {CAM.cy!r} {CAM.width!r} {CAM.height!r}",
        " ".join(repr(float(v)) for v in (*POS, *ANG)),
        str(len(probs)),
    ]
    for pts, k, crit in probs:
        lines.append(f"{len(pts)} {k} {crit}")
        lines += [" ".join(repr(float(v)) for v in p) for p in pts]
    return "\n".join(lines) + "\n"


def check(exe):
    probs = problems()
    out = run(exe, input=text(probs))
    blocks = out.split("problem ")[1:]
    assert len(blocks) == len(probs)
    pose = hullnav.Pose.from_euler(POS, ANG, degrees=False)
    crits = ["pdop", "adop", "gdop", "logdet"]
    for (pts, k, crit), blk in zip(probs, blocks):
        lines = blk.strip().splitlines()
        head = lines[0].split()
        assert head[2] == "0", "the selection path allocated on the heap"
        assert head[4] == "7", "a short workspace must give Status::capacity"
        res = {}
        for ln in lines[1:]:
            f = ln.split()
            res[int(f[1])] = (int(f[2]), float(f[3]), float(f[4]), [int(v) for v in f[6:]])
        best = res[0][1]
        tol = 1e-9 * max(1.0, abs(best))
        assert res[0][0] == 0 and res[2][0] == 0
        assert abs(res[2][1] - best) <= tol  # optimal == brute force
        assert abs(res[6][1] - best) <= tol  # multithreaded brute force
        for q in (1, 3, 4):
            assert res[q][0] == 0 and res[q][1] >= best - tol
        assert res[3][2] <= best + tol  # relaxation bound
        assert res[5][0] == 8 and res[5][2] <= best + tol  # time-limited B&B: certified bound
        # the optimal subset's value agrees with the Python model
        py = hullnav.select(CAM, pose, pts, "brute-force", k, crits[crit])
        v = py.value if crit == 3 else py.value**2
        assert abs(v - best) <= 1e-9 * max(1.0, abs(best))


exe = program_fixture(SRC)


def test_select_headers_alone(exe):
    check(exe)
