"""The paper's study (`hullnav reproduce`): figures, report, summary keys; summary identical under
split / resume / process pool / Dask (timings aside)."""

from __future__ import annotations

import json

import pytest

import hullnav
from hullnav import campaign
from hullnav.campaign.executors import InProcess
from hullnav.campaign.results import Results
from hullnav.campaign.store import Store
from hullnav.cli import main
from hullnav.report.paper import paper_report
from hullnav.studies import paper
from hullnav.studies.paper_stats import fig7_hist, paper_summary

pytestmark = pytest.mark.skipif(
    not {"hull", "optimal"} <= set(hullnav.methods()), reason="needs the hull and optimal selection methods"
)

TINY = {
    "vs_n": [10, 12],
    "timing_n": [10, 12],
    "brute_max_n": 12,
    "optimal_vs_n_max": 12,
    "sweep": {"tx": [1.0, 2.0], "tz": [5.0], "phi": [10.0], "psi": [0.0, 10.0]},
}


def tiny_cfg(seed=2019):
    return paper.study_config(quick=True, trials=3, seed=seed, sizes=TINY)


def summary(d):
    """The study's statistics (what summary.json holds, figures aside: test_reproduce_summary_keys_and_files
    checks those), timings removed."""
    with Store(d, create=False) as st:
        res = Results(st)
        s = paper_summary(res)
        s["fig7_hist"] = fig7_hist(res)
    s.pop("timing")
    return json.dumps(s, sort_keys=True)


def test_reproduce_summary_keys_and_files(tmp_path):
    cfg = tiny_cfg()
    campaign.run(cfg, tmp_path, workers=1, progress="quiet")
    with Store(tmp_path, create=False) as st:
        paper_report(Results(st), tmp_path)
    for i in range(5, 12):
        assert (tmp_path / f"fig{i}.png").stat().st_size > 1000
    text = (tmp_path / "report.md").read_text()
    assert "≈ 80 %" in text and "centred on the target origin" in text and "6 s" in text
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    for key in ("zeta_p", "zeta_a"):
        assert set(on_disk[key]) == {"10", "20", "25"}
        for v in on_disk[key].values():
            assert {"mean", "frac_below_1.1", "frac_above_1.2"} <= set(v) and v["mean"] >= 1.0 - 1e-9
    assert set(on_disk["hull_vertices"]) >= {"10", "12"}
    for key in ("pdop", "adop"):
        assert set(on_disk[key]) == {"all", "hull", "best4_all", "best4_hull"}
        assert set(on_disk[key]["all"]) == {"10", "12"}
        for n in ("10", "12"):  # all points beat the hull, which beats the best 4 (or ties)
            assert on_disk[key]["all"][n] <= on_disk[key]["hull"][n] <= on_disk[key]["best4_all"][n] * (1 + 1e-9)
    assert set(on_disk["timing"]) >= {"optimal", "hull"}
    assert all(v > 0 for v in on_disk["timing"]["hull"].values())
    assert on_disk["sanity"]["min_zeta"] >= 1.0 - 1e-9


def test_summary_identical_split_resume_pool_dask(tmp_path):
    cfg = tiny_cfg()
    campaign.run(cfg, tmp_path / "one", workers=1, progress="quiet")

    class Stop(Exception):
        pass

    from hullnav.campaign.trial import run_chunk

    orig = InProcess.run

    def interrupted(self, cfg_, chunks, on_done):
        for i, c in enumerate(chunks):
            if i == len(chunks) // 2:
                raise Stop
            on_done(c, run_chunk(cfg_, c.exp, c.trials))

    InProcess.run = interrupted
    try:
        with pytest.raises(Stop):
            campaign.run(cfg, tmp_path / "split", workers=1, progress="quiet", commit_rows=1)
    finally:
        InProcess.run = orig
    campaign.run(cfg, tmp_path / "split", workers=2, progress="quiet", resume=True)
    ref = summary(tmp_path / "one")
    assert summary(tmp_path / "split") == ref
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cl:
        campaign.run(cfg, tmp_path / "dask", scheduler=cl.scheduler_address, progress="quiet")
    assert summary(tmp_path / "dask") == ref
    assert summary(tmp_path / "one") != summary_of_seed(tmp_path / "other", 7)


def summary_of_seed(d, seed):
    campaign.run(tiny_cfg(seed), d, workers=1, progress="quiet")
    return summary(d)


def test_reproduce_cli_refuses_changed_options(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(paper, "_sizes", lambda quick: {**TINY, "trials": 2})
    out = str(tmp_path / "r")
    assert main(["reproduce", "--quick", "--out", out, "--workers", "1", "--quiet"]) == 0
    assert (tmp_path / "r" / "fig11.png").exists() and (tmp_path / "r" / "config.json").exists()
    # the figures once are enough (half this test's CPU time each): the resumes below redraw none
    import hullnav.report.paper as paper_rep

    drawn = []
    monkeypatch.setattr(paper_rep, "figures", lambda s, out: drawn.append(out))
    assert main(["reproduce", "--quick", "--out", out, "--workers", "1", "--quiet", "--resume", "--seed", "5"]) == 2
    assert "differs in: seed" in capsys.readouterr().err
    assert main(["reproduce", "--quick", "--out", out, "--workers", "1", "--quiet", "--resume"]) == 0
    assert len(drawn) == 1  # the accepted resume wrote its report (figures stubbed), the refused one none
