"""``hullnav dop``: output and the one-line, exit-2 error contract."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hullnav

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "points20.csv"


def test_json_matches_api(run_cli):
    code, out, err = run_cli("dop", EXAMPLE, "--json")
    assert code == 0 and err == ""
    res = json.loads(out)
    pts = np.loadtxt(EXAMPLE, delimiter=",", skiprows=1)
    d = hullnav.dop(hullnav.Camera.paper(), hullnav.Pose.from_euler([0.5, 1, 10], [30, 10, 25], degrees=True), pts)
    assert res["pdop"] == pytest.approx(d.pdop, rel=1e-12)
    assert res["adop"] == pytest.approx(d.adop, rel=1e-12)
    assert res["gdop"] == pytest.approx(d.gdop, rel=1e-12)
    assert res["n_points"] == 20 and res["n_visible"] == 20


def test_subset_pose_camera_options(run_cli):
    code, out, _ = run_cli(
        "dop",
        EXAMPLE,
        "--subset",
        "0,3,5,7,9",
        "--position",
        "0,0,8",
        "--attitude-deg",
        "5,-5,40",
        "--focal-mm",
        "8",
        "--pixel-um",
        "5",
        "--width",
        "2048",
        "--height",
        "2048",
        "--sigma-px",
        "0.5",
        "--json",
    )
    assert code == 0
    res = json.loads(out)
    pts = np.loadtxt(EXAMPLE, delimiter=",", skiprows=1)
    d = hullnav.dop(
        hullnav.Camera.from_sensor(8, 5, 2048, 2048),
        hullnav.Pose.from_euler([0, 0, 8], [5, -5, 40], degrees=True),
        pts,
        subset=[0, 3, 5, 7, 9],
    )
    assert res["pdop"] == pytest.approx(d.pdop, rel=1e-12) and res["n_used"] == 5
    assert res["position_sigma_m"] == pytest.approx(0.5 * d.pdop, rel=1e-12)


def test_human_output(run_cli):
    code, out, _ = run_cli("dop", EXAMPLE)
    assert code == 0 and "PDOP" in out and "ADOP" in out and "m/px" in out


def test_xyz_header_and_outside_points(run_cli, write_csv):
    p = write_csv("x,y,z\n0,0,0\n0.3,0,0\n0,0.3,0\n0.3,0.3,0.1\n-0.2,0.1,0\n50,0,0\n")
    code, out, _ = run_cli("dop", p, "--json")
    res = json.loads(out)
    assert code == 0 and res["n_points"] == 6 and res["n_visible"] == 5 and res["n_used"] == 5


@pytest.mark.parametrize(
    "content,msg",
    [
        ("", "empty"),
        ("a,b\n1,2\n", "header"),
        ("x,y\n1,2,3\n", "expected 2 values"),
        ("x,y\n1,foo\n", "not a number"),
        ("x,y\n1,nan\n0,0\n1,1\n0,1\n", "not finite"),
        ("x,y\n1,inf\n0,0\n1,1\n0,1\n", "not finite"),
        ("x,y\n", "no points"),
        ("x,y\n0,0\n0.1,0\n0,0.1\n", "at least 4"),
        ("x,y\n0,0\n0.1,0\n0.2,0\n0.3,0\n", "singular"),
        ("x,y,z\n0,0,-20\n0.1,0,0\n0,0.1,0\n0.1,0.1,0\n", "behind the camera"),
    ],
)
def test_user_errors_one_line_exit_2(run_cli, write_csv, content, msg):
    code, out, err = run_cli("dop", write_csv(content))
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1 and msg in err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "args,msg",
    [
        (["--position", "1,2"], "--position"),
        (["--attitude-deg", "a,b,c"], "--attitude-deg"),
        (["--sigma-px", "0"], "--sigma-px"),
        (["--focal-mm", "-3"], "--focal-mm"),
        (["--subset", "0,1,x"], "--subset"),
        (["--subset", "0,1,2,99"], "out of range"),
        (["--subset", "0,1,2,2"], "duplicate"),
        (["--bogus"], "unrecognized"),
    ],
)
def test_bad_options(run_cli, args, msg):
    code, out, err = run_cli("dop", EXAMPLE, *args)
    assert code == 2 and len(err.strip().splitlines()) == 1 and msg in err


def test_missing_file_and_directory(run_cli, tmp_path):
    code, _, err = run_cli("dop", tmp_path / "nope.csv")
    assert code == 2 and "no such file" in err and len(err.strip().splitlines()) == 1
    code, _, err = run_cli("dop", tmp_path)
    assert code == 2 and "directory" in err


def test_entry_point_subprocess(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "hullnav", "dop", str(EXAMPLE), "--json"], capture_output=True, text=True
    )
    assert res.returncode == 0, res.stderr
    assert "pdop" in json.loads(res.stdout)
    res = subprocess.run(
        [sys.executable, "-m", "hullnav", "dop", str(tmp_path / "x.csv")], capture_output=True, text=True
    )
    assert res.returncode == 2 and "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1
