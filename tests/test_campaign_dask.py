"""The same campaign on a real dask.distributed LocalCluster gives the local run's results."""

from __future__ import annotations

import pytest

from hullnav import campaign
from hullnav.campaign import config
from hullnav.campaign.store import COLUMNS, Store

distributed = pytest.importorskip("distributed")

SECONDS = 3 + COLUMNS.index("seconds")


def rows(d):
    with Store(d, create=False) as st:
        return [r[:SECONDS] + r[SECONDS + 1:] for r in st.rows()]


def sel_cfg():
    return config.normalise({
        "name": "dask", "seed": 4, "trials": 5,
        "methods": {"all": {"method": "all"}, "rnd": {"method": "random", "k": 5, "criterion": "adop"},
                    "bad": {"method": "random", "k": 99}},
        "grid": [{"name": "g", "points": [8, 12], "methods": ["all", "rnd", "bad"],
                  "attitude_deg": [[0, 30], 10, 25], "sweep": {"tz": [6.0, 9.0]}}]})


def test_dask_inprocess_cluster_matches_local(tmp_path):
    cfg = sel_cfg()
    campaign.run(cfg, tmp_path / "local", workers=1, progress="quiet")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        info = campaign.run(cfg, tmp_path / "dask", scheduler=cluster.scheduler_address, progress="quiet")
    assert info["executor"] == "dask" and info["workers"] == 2
    assert rows(tmp_path / "dask") == rows(tmp_path / "local")


def test_dask_dead_worker_retried(tmp_path):
    """A worker process dies mid-task (os._exit): the nanny restarts it, nothing is lost."""
    flag = tmp_path / "crashed"
    cfg = config.normalise({
        "name": "crash", "seed": 1, "trials": 6, "trial": "campaign_trials:synthetic_trial",
        "methods": {"a": {"method": "x", "options": {"crash_file": str(flag), "crash_trial": 2}}},
        "grid": [{"points": [5, 6], "methods": ["a"]}]})
    flag.touch()
    campaign.run(cfg, tmp_path / "local", workers=1, progress="quiet")
    flag.unlink()
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            campaign.run(cfg, tmp_path / "dask", scheduler=client, progress="quiet")
    assert flag.exists()
    with Store(tmp_path / "dask", create=False) as a, Store(tmp_path / "local", create=False) as b:
        assert a.rows() == b.rows()


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    from hullnav.campaign import ConfigError

    with pytest.raises(ConfigError, match="Dask scheduler"):
        campaign.run(sel_cfg(), tmp_path, scheduler="tcp://127.0.0.1:1", progress="quiet", connect_timeout=1)
    assert not (tmp_path / "results.sqlite").exists()
