"""The robust frame in the flight core (cpp/include/hullnav/frame.hpp): examples/onboard.cpp runs
hullnav::robust_frame on measured points with six mismatches, and one call gives what
hullnav.pose_from_image gives in Python: the same inliers (the same sampler, the same seed), the
same selection, the same pose and covariance (to rounding: the program and the extension are compiled
with different optimisation levels)."""

from __future__ import annotations

import numpy as np
import pytest

import hullnav
from cpp_build import ROOT, build, have_compiler, prebuild, run

ONBOARD = ROOT / "examples" / "onboard.cpp"
prebuild(ONBOARD)


@pytest.mark.skipif(not have_compiler(), reason="no C++ compiler")
def test_robust_frame_matches_pose_from_image(tmp_path):
    out = run(build(ONBOARD, tmp_path))
    rows = {line.split()[0]: line.split()[1:] for line in out.splitlines()}
    assert "error" not in out, out
    pts = np.array(rows["points"], dtype=float).reshape(-1, 3)
    xy = np.array(rows["measured"], dtype=float).reshape(-1, 2)
    mask = np.array(rows["inliers"], dtype=int).astype(bool)
    cam = hullnav.Camera.paper()
    truth = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30, 10, 25], degrees=True)
    mism = np.zeros(len(pts), bool)
    mism[3::5] = True
    # the C++ frame's consensus: exactly the mismatches rejected
    np.testing.assert_array_equal(mask, ~mism)
    r = hullnav.pose_from_image(cam, pts, xy, "exchange")
    np.testing.assert_array_equal(r.consensus.mask, mask)  # the same sampler and seed: the same inliers
    f = rows["frame"]
    np.testing.assert_array_equal(np.array(f[2:], dtype=np.int64), r.selection.indices)
    # the program (-O2) and the extension (-O3) round differently: the consensus pose the selection is
    # linearised at agrees to ~1e-10, its DOP to ~2e-9 relative (measured), the final pose to ~1e-10
    assert float(f[0]) == pytest.approx(r.selection.pdop, rel=1e-7)
    assert float(f[1]) == pytest.approx(r.selection.adop, rel=1e-7)
    p = np.array(rows["pose"], dtype=float)
    np.testing.assert_allclose(p[:3], r.pose.position, rtol=0, atol=1e-8)
    np.testing.assert_allclose(p[3:].reshape(3, 3), r.pose.rotation, rtol=0, atol=1e-8)
    np.testing.assert_allclose(np.array(rows["sigma"], dtype=float), np.sqrt(np.diag(r.estimate.covariance)), rtol=1e-6)
    # and the pose is right: within 5 sigma of the truth in position
    err = np.abs(p[:3] - truth.position)
    assert np.all(err < 5 * np.array(rows["sigma"], dtype=float)[:3] * 0.3 + 1e-3)
