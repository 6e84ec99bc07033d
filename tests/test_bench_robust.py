"""The robust-frame benchmark (benchmarks/bench_robust.py) runs and reports every peer sanely."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "bench_robust.py"

pytest.importorskip("poselib")
pytest.importorskip("cv2")

PEERS = ("hullnav", "pose_from_image", "poselib", "poselib_m", "opencv")


def _run(tmp_path, *args):
    out = tmp_path / "out.json"
    res = subprocess.run(
        [sys.executable, str(SCRIPT), *args, "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    return res, json.loads(out.read_text())


def test_quick_tiny_runs_and_reports_every_peer(tmp_path):
    res, data = _run(tmp_path, "--quick", "--cases", "2", "--cells", "n=11,30")
    cells = data["cells"]
    assert {c["id"] for c in cells} == {
        "box n=11 out=30% σ=1 pm300 pinhole",
        "planar n=30 out=30% σ=1 pm300 pinhole",
        "box n=30 out=30% σ=1 uniform dist",
    }
    assert data["setup"]["confidence"] == 0.999
    assert set(data["setup"]["peers"]) == set(PEERS)
    for c in cells:
        assert c["cases"] == 2
        assert math.isclose(c["threshold_px"], 3.0 * c["cell"]["sigma"])
        assert set(c["peers"]) == set(PEERS)
        for p, r in c["peers"].items():
            assert 0 < r["ms_median"] <= r["ms_p90"] < 60_000, (p, r)
            for key in ("success", "success_3sigma", "recall"):
                assert 0.0 <= r[key] <= 1.0, (p, key, r)
            assert r["precision"] is None or 0.0 <= r["precision"] <= 1.0
            # hullnav may refuse (a HullnavError, counted as a failure), never fail otherwise
            assert not [k for k in r["errors"] if k.startswith("unexpected")], (p, r["errors"])
            if r["poses"]:
                assert r["pos_err_pct_median"] >= 0 and 0 <= r["rot_err_deg_median"] <= 180
    # 30 % of +-300 px outliers on a 30-point target: PoseLib and OpenCV find the pose in these cases.
    box30 = next(c for c in cells if c["cell"]["n"] == 30 and c["cell"]["target"] == "box")
    assert box30["peers"]["poselib"]["success"] == 1.0
    # The targets, checked on the rows up to 50 % outliers.
    summ = data["summary"]
    assert summ["rows"] == 3 and summ["time_ratio_poselib_m"]["min"] > 0
    assert {"time_not_met", "success_not_met", "success_3sigma_not_met"} <= set(summ)
    # The markdown tables: one row per cell in each, with the ratio columns.
    assert "hullnav/PoseLib" in res.stdout and "hullnav/OpenCV" in res.stdout
    assert res.stdout.count("| box n=11 out=30% σ=1 pm300 pinhole |") == 2


def test_cases_are_deterministic_and_independent_of_the_other_cells():
    sys.path.insert(0, str(SCRIPT.parent))
    try:
        import bench_robust as b
    finally:
        sys.path.pop(0)
    from hullnav.scene import speedplus_camera

    cam = speedplus_camera(distortion=False)
    cell = b.Cell("planar", 30, 50, 2.0, "uniform", "pinhole")
    c1, c2 = b.make_case(cam, cell, 0, 3), b.make_case(cam, cell, 0, 3)
    assert (c1.pts == c2.pts).all() and (c1.xy == c2.xy).all() and (c1.inlier == c2.inlier).all()
    assert c1.pts.shape == (30, 3) and (c1.pts[:, 2] == 0).all()
    assert int((~c1.inlier).sum()) == 15
    assert 6 <= c1.range_m <= 12.0 + 1e-9
    # The truth scores as a success, a 2 % position error as a failure.
    truth = (c1.pose.rotation, c1.pose.position)
    s = b.score(c1, c1.inlier, truth)
    assert s["ok"] and s["ok3s"] and s["recall"] == 1.0 and s["precision"] == 1.0
    bad = b.score(c1, c1.inlier, (c1.pose.rotation, c1.pose.position * 1.02))
    assert not bad["ok"] and not bad["ok3s"]
    assert b.score(c1, None, None)["recall"] == 0.0


def test_bad_cells_filter_is_refused(tmp_path):
    res = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--cells", "bogus=1"], capture_output=True, text=True, timeout=60
    )
    assert res.returncode != 0 and "--cells" in res.stderr and "Traceback" not in res.stderr
    res = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--cells", "n=7"], capture_output=True, text=True, timeout=60
    )
    assert res.returncode == 2 and "no cell" in res.stderr
