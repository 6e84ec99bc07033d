"""``hullnav validate``: the DOP prediction against a real estimator, on the campaign engine
(determinism under in-process / pool / interrupted-and-resumed runs), the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hullnav import campaign
from hullnav.campaign import ConfigError
from hullnav.campaign.executors import InProcess
from hullnav.campaign.trial import run_chunk
from hullnav.studies.validate import Scenario, campaign_config, summarise, validate

SMALL = dict(methods=("hull", "all"), trials=24, sweep_trials=8, sigmas=(0.5, 2), ranges=(5, 20), depths=(0, 0.5))


def _strip(res):
    res = dict(res)
    res.pop("timing")
    return json.dumps(res, sort_keys=True)


def test_prediction_matches_measured_error(tmp_path):
    r = validate(
        Scenario(), ["hull", "all"], trials=800, sigmas=(), ranges=(), depths=(), inits=("truth",), out=tmp_path
    )["main"]["truth"]
    for m in ("hull", "all"):
        s = r[m]
        assert s["failures"] == 0 and s["outliers"] == 0 and s["trials"] == 800
        assert s["position_ratio"] == pytest.approx(1.0, abs=0.1)
        assert s["attitude_ratio"] == pytest.approx(1.0, abs=0.1)
        np.testing.assert_allclose(s["axis_std"], s["axis_predicted"], rtol=0.15)
    assert r["hull"]["mean_k"] < r["all"]["mean_k"] == 20


def test_config_labels_and_shared_cells():
    cfg = campaign_config(
        Scenario(), ("hull", "exchange:gdop"), 10, 0, sigmas=(0.5, 2), ranges=(5, 10), depths=(0, 1), sweep_trials=4
    )
    assert cfg["trial"] == "hullnav.studies.validate:validation_trial"
    m = cfg["methods"]
    assert m["exchange_gdop"]["criterion"] == "gdop" and m["exchange_gdop"]["options"]["spec"] == "exchange:gdop"
    assert m["hull-cold"]["options"]["init"] == "cold" and m["hull-s2"]["options"]["sigma_px"] == 2.0
    exps = campaign.expand(cfg)
    # main (10 trials); the sweeps' base cell (noise, range 10 m, depth 0) is one experiment; range 5 m; depth 1 m
    assert sorted(e.trials for e in exps) == [4, 4, 4, 10]
    base = next(e for e in exps if len(e.memberships) == 3)
    assert {g for g, *_ in base.memberships} == {"noise", "range", "depth-0"}
    assert next(e for e in exps if e.memberships[0][0] == "depth-1").target["depth_m"] == 1.0


def test_trial_function_rows():
    cfg = campaign_config(Scenario(), ("hull", "all"), 5, 3, sigmas=(), ranges=(), depths=())
    exp = campaign.expand(cfg)[0].as_dict()
    a = run_chunk(cfg, exp, [2, 3])
    b = run_chunk(cfg, exp, [3])  # a trial alone gives the same rows (seconds aside)
    sec = 3 + campaign.store.COLUMNS.index("seconds")
    drop = lambda rs: [r[:sec] + r[sec + 1 :] for r in rs]  # noqa: E731
    assert drop([r for r in a if r[1] == 3]) == drop(b)
    extra = json.loads(b[0][-1])
    assert len(extra["err"]) == len(extra["pred_var"]) == 6 and all(v > 0 for v in extra["pred_var"])
    # one row per label: both starts of both methods
    assert {r[2] for r in b} == {"hull", "all", "hull-cold", "all-cold"}


def test_same_summary_in_process_pool_and_resumed(tmp_path, monkeypatch):
    one = validate(Scenario(), **SMALL, out=tmp_path / "one", workers=1)

    class Stop(Exception):
        pass

    def interrupted(self, cfg, chunks, on_done):
        for i, c in enumerate(chunks):
            if i == 4:
                raise Stop
            on_done(c, run_chunk(cfg, c.exp, c.trials))

    monkeypatch.setattr(InProcess, "run", interrupted)
    with pytest.raises(Stop):
        validate(Scenario(), **SMALL, out=tmp_path / "split", workers=1)
    monkeypatch.undo()
    with campaign.Store(tmp_path / "split", create=False) as st:
        assert 0 < st.count() < 4 * (24 + 8 * 4) * 4
    with pytest.raises(ConfigError, match="--resume"):
        validate(Scenario(), **SMALL, out=tmp_path / "split", workers=1)
    resumed = validate(Scenario(), **SMALL, out=tmp_path / "split", workers=2, resume=True)
    assert resumed["timing"]["campaign"]["already"] > 0
    pool = validate(Scenario(), **SMALL, out=tmp_path / "pool", workers=2)
    assert _strip(one) == _strip(resumed) == _strip(pool)
    assert _strip(summarise(tmp_path / "pool")) == _strip(pool)  # the store alone gives the summary
    assert set(one["noise_sweep"]) == {"0.5", "2"} and set(one["range_sweep"]) == {"5", "20"}
    assert set(one["depth_sweep"]) == {"0", "0.5"} and set(one["main"]) == {"truth", "cold"}
    # the noise sweep's base sigma and the depth sweep's depth 0 are the same trials
    assert one["noise_sweep"]["0.5"]["hull"]["position_ratio"] == one["depth_sweep"]["0"]["hull"]["position_ratio"]


def test_cli(run_cli, tmp_path):
    args = ("validate", "--trials", "8", "--sweep-trials", "3", "--methods", "hull,all", "--workers", "1")
    code, out, err = run_cli(*args, "--out", tmp_path, "--quiet")
    assert code == 0, err
    res = json.loads((tmp_path / "summary.json").read_text())
    assert set(res["main"]) == {"truth", "cold"} and "hull" in res["main"]["truth"]
    assert (tmp_path / "results.sqlite").exists()
    for f in res["figures"]:
        assert (tmp_path / f).stat().st_size > 1000
    code, _, err = run_cli(*args, "--out", tmp_path, "--quiet")  # a campaign is there: --resume needed
    assert code == 2 and "--resume" in err and len(err.strip().splitlines()) == 1
    import hullnav.report.validation as rep  # the resume's figures would be the same: not redrawn

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rep, "figures", lambda res_, out: list(res["figures"]))
        code, _, err = run_cli(*args, "--out", tmp_path, "--quiet", "--resume")
    assert code == 0, err
    again = json.loads((tmp_path / "summary.json").read_text())
    assert again["timing"]["campaign"]["trials_run"] == 0
    res.pop("timing"), again.pop("timing")
    assert res == again
    code, _, err = run_cli("validate", "--methods", "nope", "--out", tmp_path / "x")
    assert code == 2 and "nope" in err and len(err.strip().splitlines()) == 1
