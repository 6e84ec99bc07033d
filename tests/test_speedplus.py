"""hullnav speedplus: the SPEED+-style benchmark (scores, coverage, the campaign, the command)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hullnav.campaign.config import ConfigError, normalise
from hullnav.studies import speedplus as sp


def test_kelvins_score_thresholds():
    R = np.eye(3)
    t = np.array([0.0, 0.0, 10.0])
    # below both thresholds: zero
    s = sp.kelvins_score(t + [0.02, 0, 0], sp.expm_so3(np.array([0, 0, math.radians(0.16)])), t, R)
    assert s["score"] == 0.0 and s["e_t"] == pytest.approx(0.002) and s["e_q"] == pytest.approx(math.radians(0.16))
    # above: the raw errors
    s = sp.kelvins_score(t + [0.03, 0.04, 0], sp.expm_so3(np.array([0, math.radians(1.0), 0])), t, R)
    assert s["score_position"] == pytest.approx(0.005)
    assert s["score_orientation"] == pytest.approx(math.radians(1.0))
    assert s["score"] == pytest.approx(0.005 + math.radians(1.0))


def test_rotations_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(200):
        R = sp.random_rotation(rng)
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-12) and np.linalg.det(R) == pytest.approx(1.0)
        v = sp.rotvec(R)
        assert np.linalg.norm(v) <= math.pi + 1e-9
        assert np.allclose(sp.expm_so3(v), R, atol=1e-7)
    # near pi and near 0
    for a in (math.pi - 1e-6, math.pi - 1e-3, 1e-9, 0.0):
        v = a * np.array([1.0, 2.0, -2.0]) / 3.0
        assert np.allclose(sp.expm_so3(sp.rotvec(sp.expm_so3(v))), sp.expm_so3(v), atol=1e-6)


def test_uniform_attitudes():
    # the quaternion draw is uniform on SO(3): the rotation angle has density (1 - cos a) / pi
    rng = np.random.default_rng(0)
    ang = np.array([np.linalg.norm(sp.rotvec(sp.random_rotation(rng))) for _ in range(4000)])
    # E[a] = pi/2 + 2/pi for the uniform distribution on SO(3)
    assert np.mean(ang) == pytest.approx(math.pi / 2 + 2 / math.pi, abs=0.03)


def test_nees_and_bands():
    rng = np.random.default_rng(1)
    A = rng.standard_normal((6, 6))
    P = A @ A.T + 6 * np.eye(6)
    L = np.linalg.cholesky(P)
    v = np.array([sp.nees(L @ rng.standard_normal(6), P) for _ in range(4000)])
    assert np.mean(v) == pytest.approx(6.0, rel=0.05)
    lo, hi = sp.CHI2_6_BAND
    assert np.mean((v >= lo) & (v <= hi)) == pytest.approx(0.95, abs=0.015)
    assert math.isnan(sp.nees(np.ones(6), -np.eye(6)))
    blo, bhi = sp.chi2_mean_band(6, 100)
    assert blo < 6 < bhi and bhi - blo < 1.5


def _raw(cfg: dict) -> dict:
    """A normalised configuration back as a file would give it."""
    raw = {k: v for k, v in cfg.items() if k != "schema"}
    raw["methods"] = {lab: {k: v for k, v in m.items() if v is not None} for lab, m in cfg["methods"].items()}
    raw["grid"] = [{k: v for k, v in g.items() if k not in ("sweep", "target")} for g in cfg["grid"]]
    return raw


def test_config_scene_only_for_speedplus():
    cfg = sp.campaign_config(6)
    assert cfg["study"] == "speedplus" and cfg["scene"]["target"] == "tango"
    raw = _raw(cfg)
    assert normalise(raw) == cfg
    bad = dict(raw, study="generic")
    with pytest.raises(ConfigError, match="scene: only the speedplus study"):
        normalise(bad)
    for key, val, msg in [
        ("earth_share", 1.5, "scene.earth_share: must be in"),
        ("k", 2, "scene.k: must be >= 4"),
        ("generic", 1, "scene.generic: expected true or false"),
        ("noise_sigma", float("nan"), "scene.noise_sigma: must be finite"),
    ]:
        with pytest.raises(ConfigError, match=msg):
            normalise(dict(raw, scene=dict(raw["scene"], **{key: val})))
    with pytest.raises(ConfigError, match="scene.colour: unknown key"):
        normalise(dict(raw, scene=dict(raw["scene"], colour=1)))
    with pytest.raises(ConfigError, match="missing"):
        normalise(dict(raw, scene={"target": "tango"}))


def test_config_rejects_bad_methods_and_bands():
    from hullnav.core.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="no method"):
        sp.campaign_config(6, [])
    with pytest.raises(InvalidInputError, match="given twice"):
        sp.campaign_config(6, ["hull", "hull"])
    with pytest.raises(InvalidInputError, match="unknown setting"):
        sp.campaign_config(6, scene={"colour": 1})
    raw = _raw(sp.campaign_config(6))
    raw["grid"] = [dict(raw["grid"][0], position=[0.0, 0.0, 10.0])]
    with pytest.raises(ConfigError, match=r"position\[2\] must be a range"):
        normalise(raw)


def test_speedplus_command_end_to_end(tmp_path):
    """A few frames through the whole command: summary.json with every method's score and NEES per
    band, the figures, and a resume that computes nothing and gives the same numbers."""
    pytest.importorskip("moderngl", reason="the render extra (moderngl) is not installed")
    from hullnav.cli import main

    out = tmp_path / "sp"
    args = ["speedplus", "--frames", "3", "--workers", "1", "--quiet", "--examples", "1", "--out", str(out)]
    assert main(args) == 0
    res = json.loads((out / "summary.json").read_text())
    assert res["methods"] == ["all", "hull", "exchange", "optimal", "random"]
    assert len(res["bands"]) == 3 and res["frames_per_band"] == 1
    for m in res["methods"]:
        s = res["summary"][m]
        assert s["frames"] == 3 and s["ok"] + s["failures"] == 3
        for key in ("score", "score_position", "score_orientation", "nees_mean", "nees_share"):
            assert key in s
        assert set(res["per_band"][m]) == set(res["bands"])
    assert {"speedplus_score.png", "speedplus_coverage.png"} <= set(res["figures"])
    for f in res["figures"]:
        assert (out / f).stat().st_size > 1000
    assert res["kelvins_thresholds"]["orientation_deg"] == pytest.approx(0.169)
    import hullnav.report.speedplus as rep  # the resume's figures would be the same: not redrawn

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rep, "figures", lambda res_, out, **kw: list(res["figures"]))
        assert main([*args, "--resume"]) == 0
    again = json.loads((out / "summary.json").read_text())
    assert again["timing"]["campaign"]["trials_run"] == 0
    assert again["summary"] == res["summary"] and again["per_band"] == res["per_band"]


def test_speedplus_command_refuses_bad_input(tmp_path, capsys):
    from hullnav.cli import main

    for args, msg in [
        (["--target", "nosuch"], "--target: unknown target"),
        (["--k", "3"], "--k"),
        (["--k", "2147483647"], "--k"),
        (["--frames", "2147483647"], "--frames"),
        (["--seed", "-1"], "--seed"),
        (["--methods", ","], "--methods: no method given"),
        (["--methods", "bogus"], "bogus"),
    ]:
        try:
            rc = main(["speedplus", "--frames", "3", "--out", str(tmp_path / "x"), *args])
        except SystemExit as exc:  # a parse-time refusal
            rc = exc.code
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and len(err) == 1 and msg in err[0], (args, err)
        assert not (tmp_path / "x" / "results.sqlite").exists()
