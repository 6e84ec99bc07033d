"""``hullnav select``: output matches the API, the plot, and the one-line, exit-2 error contract."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import hullnav

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "points20.csv"
CAM = hullnav.Camera.paper()
POSE = hullnav.Pose.from_euler([0.5, 1, 10], [30, 10, 25], degrees=True)


def pts():
    return np.loadtxt(EXAMPLE, delimiter=",", skiprows=1)


@pytest.mark.parametrize("method,k", [("hull", None), ("chan", None), ("chan", 5), ("hull", 5)])
def test_json_matches_api(run_cli, method, k):
    args = ["select", EXAMPLE, "--method", method, "--json"] + ([] if k is None else ["--k", k])
    code, out, err = run_cli(*args)
    assert code == 0 and err == ""
    res = json.loads(out)
    sel = hullnav.select(CAM, POSE, pts(), method, k)
    assert res["indices"] == sel.indices.tolist()
    assert res["k"] == sel.k and res["method"] == method
    for key in ("pdop", "adop", "gdop"):
        assert res[key] == pytest.approx(getattr(sel, key), rel=1e-12)
    assert res["seconds"] >= 0
    xy = hullnav.project(CAM, POSE, pts()).xy
    assert res["hull"] == hullnav.convex_hull(xy).tolist()
    if k is None:
        assert sorted(res["indices"]) == sorted(res["hull"])


def test_text_output_and_plot(run_cli, tmp_path):
    png = tmp_path / "sel.png"
    code, out, err = run_cli("select", EXAMPLE, "--plot", png, "--position", "0,0,8", "--attitude-deg", "5,-5,40")
    assert code == 0, err
    assert "PDOP" in out and "selected k =" in out
    assert png.stat().st_size > 5000 and png.read_bytes()[:4] == b"\x89PNG"


def test_pass_through_options(run_cli):
    code, out, err = run_cli(
        "select", EXAMPLE, "--method", "random", "--k", "6", "--seed", "3", "--json", "--criterion", "adop"
    )
    assert code == 0, err
    res = json.loads(out)
    assert res["k"] == 6 and res["criterion"] == "adop"
    assert res["indices"] == hullnav.select(CAM, POSE, pts(), "random", 6, criterion="adop", seed=3).indices.tolist()


def test_methods_listed_in_help(run_cli):
    code, out, _ = run_cli("select", "--help")
    assert code == 0
    for name in hullnav.methods():
        assert name in out


@pytest.mark.parametrize(
    "args,msg",
    [
        (["--method", "nope"], "unknown method"),
        (["--k", "2"], "at least 4"),
        (["--k", "0"], "--k"),
        (["--k", "500"], "exceeds"),
        (["--position", "0,0,-10"], "behind the camera"),
        (["--k", "x"], "expected an integer"),
    ],
)
def test_errors_are_one_line_exit_2(run_cli, args, msg):
    code, out, err = run_cli("select", EXAMPLE, *args)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and msg in err


def test_bad_files(run_cli, write_csv, tmp_path):
    code, _, err = run_cli("select", tmp_path / "missing.csv")
    assert code == 2 and "no such file" in err
    code, _, err = run_cli("select", write_csv("x,y,z\n0,0,0\n1,0,0\n"))
    assert code == 2 and err.count("\n") == 1
    code, _, err = run_cli("select", EXAMPLE, "--plot", tmp_path / "no" / "dir" / "x.png")
    assert code == 2 and err.count("\n") == 1
