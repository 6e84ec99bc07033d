"""``hullnav validate``: the DOP prediction against a real estimator, determinism, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hullnav.validate import Scenario, run_experiment, run_trial, validate


def test_prediction_matches_measured_error():
    r = run_experiment(Scenario(), ["hull", "all"], 800, 0, 0)
    for m in ("hull", "all"):
        s = r[m]
        assert s.failures == 0 and s.outliers == 0
        assert s.position_ratio == pytest.approx(1.0, abs=0.1)
        assert s.attitude_ratio == pytest.approx(1.0, abs=0.1)
        np.testing.assert_allclose(s.axis_std, s.axis_predicted, rtol=0.15)
    assert r["hull"].mean_k < r["all"].mean_k == 20


def test_trials_are_independent_of_order():
    a = run_trial(Scenario(), ["hull"], 7, 3, 11)
    run_trial(Scenario(), ["hull"], 8, 3, 11)
    b = run_trial(Scenario(), ["hull"], 7, 3, 11)
    np.testing.assert_array_equal(a["hull"]["err"], b["hull"]["err"])
    c = run_trial(Scenario(), ["hull"], 7, 3, 12)
    assert not np.array_equal(a["hull"]["err"], c["hull"]["err"])


def test_validate_is_deterministic_apart_from_timing():
    kw = dict(methods=("hull", "all"), trials=30, sweep_trials=10, sigmas=(0.5, 2), ranges=(5, 20), depths=(0, 0.5))
    a, b = validate(Scenario(), **kw), validate(Scenario(), **kw)
    a.pop("timing"), b.pop("timing")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_cli(run_cli, tmp_path):
    code, out, err = run_cli("validate", "--trials", "20", "--sweep-trials", "5", "--methods", "hull,all",
                             "--out", tmp_path, "--quiet")
    assert code == 0, err
    res = json.loads((tmp_path / "summary.json").read_text())
    assert set(res["main"]) == {"truth", "cold"} and "hull" in res["main"]["truth"]
    for f in res["figures"]:
        assert (tmp_path / f).stat().st_size > 1000
    code, _, err = run_cli("validate", "--methods", "nope", "--out", tmp_path)
    assert code == 2 and "nope" in err and len(err.strip().splitlines()) == 1
