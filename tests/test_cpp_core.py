"""The on-board claim: the model headers compile alone (-fno-exceptions -Werror, no Python), make no
heap allocation on the computation path, agree with the Python extension, and run clean under
AddressSanitizer and UndefinedBehaviorSanitizer."""

from __future__ import annotations

import numpy as np
import pytest

import hullnav
from cpp_build import ROOT, have_compiler, program_fixture, run

pytestmark = pytest.mark.skipif(not have_compiler(), reason="no C++ compiler")
SRC = ROOT / "tests" / "cpp" / "test_model.cpp"


def scenario_text(cam, pos, ang, pts):
    lines = [
        f"{cam.fx!r} {cam.fy!r} {cam.cx!r} {cam.cy!r} {cam.width!r} {cam.height!r}",
        " ".join(repr(float(v)) for v in (*pos, *ang)),
        str(len(pts)),
    ]
    lines += [" ".join(repr(float(v)) for v in p) for p in pts]
    return "\n".join(lines) + "\n"


def parse(out: str):
    res = {"points": []}
    for line in out.splitlines():
        key, *vals = line.split()
        if key == "point":
            res["points"].append([float(v) for v in vals])
        else:
            res[key] = [float(v) for v in vals]
    return res


exe = program_fixture(SRC)


def _check(exe_path):
    rng = np.random.default_rng([7, 2])
    cam = hullnav.Camera.paper()
    pos = [0.5, 1.0, 10.0]
    ang = np.radians([30.0, 10.0, 25.0])
    pts = np.c_[rng.uniform(-0.5, 0.5, (30, 2)), np.zeros(30)]
    res = parse(run(exe_path, input=scenario_text(cam, pos, ang, pts)))
    assert res["status"] == [0, 0, 0]
    assert res["allocations"] == [0], "the computation path allocated on the heap"
    pose = hullnav.Pose.from_euler(pos, ang, degrees=False)
    d = hullnav.dop(cam, pose, pts)
    np.testing.assert_allclose(res["dop"], [d.pdop, d.adop, d.gdop], rtol=1e-12)
    P = np.array(res["points"])
    proj = hullnav.project(cam, pose, pts)
    np.testing.assert_array_equal(P[:, 0], proj.status)
    np.testing.assert_allclose(P[:, 1:3], proj.xy, rtol=1e-13)
    np.testing.assert_allclose(P[:, 3:].reshape(-1, 2, 6), hullnav.jacobian(cam, pose, pts), rtol=1e-12, atol=1e-12)
    assert res["estimate"][0] == 0
    np.testing.assert_allclose(res["estimate"][1:4], pos, atol=1e-8)
    assert res["estimate"][4] < 1e-6
    # per-point covariances (issue #23): the program's cov_i (test_model.cpp) against the extension
    i = np.arange(len(pts))
    a, dd = 0.5 + 0.1 * (i % 7), 0.3 + 0.2 * (i % 5)
    b = 0.2 * np.sqrt(a * dd) * np.where(i % 2, -1.0, 1.0)
    dc = hullnav.dop(cam, pose, pts, point_cov=np.stack([np.c_[a, b], np.c_[b, dd]], axis=1))
    np.testing.assert_allclose(res["dopcov"], [0, dc.pdop, dc.adop, dc.gdop], rtol=1e-12)
    np.testing.assert_allclose(res["dopiso"][1:4], res["dopiso"][4:], rtol=1e-12)  # 0.49 I vs weights 1/0.49
    assert res["dopiso"][0] == 0 and res["estcov"][0] == 0 and res["covrefused"] == [1, 1, 1]
    np.testing.assert_allclose(res["estcov"][1:4], pos, atol=1e-8)
    assert res["collinear"] == [4]  # Status::singular
    assert res["three"] == [3]  # Status::too_few_points


def test_headers_alone_match_python(exe):
    _check(exe)
