"""The same campaign on a real dask.distributed LocalCluster gives the local run's results.

The unit tests use an in-process cluster (threads); the two checks that start clusters of worker
processes and SIGKILL them (15 s of CPU together, and the one place the suite has hung) are
integration checks, run after the unit tests."""

from __future__ import annotations

import os

import pytest

from hullnav import campaign
from hullnav.campaign import config
from hullnav.campaign.store import COLUMNS, Store

distributed = pytest.importorskip("distributed")

SECONDS = 3 + COLUMNS.index("seconds")


def rows(d):
    with Store(d, create=False) as st:
        return [r[:SECONDS] + r[SECONDS + 1 :] for r in st.rows()]


def sel_cfg():
    return config.normalise(
        {
            "name": "dask",
            "seed": 4,
            "trials": 5,
            "methods": {
                "all": {"method": "all"},
                "rnd": {"method": "random", "k": 5, "criterion": "adop"},
                "bad": {"method": "random", "k": 99},
            },
            "grid": [
                {
                    "name": "g",
                    "points": [8, 12],
                    "methods": ["all", "rnd", "bad"],
                    "attitude_deg": [[0, 30], 10, 25],
                    "sweep": {"tz": [6.0, 9.0]},
                }
            ],
        }
    )


def test_dask_inprocess_cluster_matches_local(tmp_path):
    cfg = sel_cfg()
    campaign.run(cfg, tmp_path / "local", workers=1, progress="quiet")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        info = campaign.run(cfg, tmp_path / "dask", scheduler=cluster.scheduler_address, progress="quiet")
    assert info["executor"] == "dask" and info["workers"] == 2
    assert rows(tmp_path / "dask") == rows(tmp_path / "local")


@pytest.mark.integration  # a process cluster, a worker killed mid-task
def test_dask_dead_worker_retried(tmp_path):
    """A worker process dies mid-task (os._exit): the nanny restarts it, nothing is lost."""
    flag = tmp_path / "crashed"
    cfg = config.normalise(
        {
            "name": "crash",
            "seed": 1,
            "trials": 6,
            "trial": "campaign_trials:synthetic_trial",
            "methods": {"a": {"method": "x", "options": {"crash_file": str(flag), "crash_trial": 2}}},
            "grid": [{"points": [5, 6], "methods": ["a"]}],
        }
    )
    flag.touch()
    campaign.run(cfg, tmp_path / "local", workers=1, progress="quiet")
    flag.unlink()
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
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


def _stored_trials(d) -> int:
    import sqlite3

    try:
        with sqlite3.connect(f"file:{d / 'results.sqlite'}?mode=ro", uri=True, timeout=0.05) as db:
            return db.execute("SELECT COUNT(*) FROM results").fetchone()[0]
    except sqlite3.Error:  # not created yet, or busy
        return 0


def _wait_for_rows(d, n, timeout=60.0) -> int:
    import time

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        got = _stored_trials(d)
        if got >= n:
            return got
        time.sleep(0.01)
    raise AssertionError(f"{d}: fewer than {n} rows after {timeout} s")


@pytest.mark.integration  # a process cluster, a worker and then the driver SIGKILLed mid-campaign
def test_dask_worker_and_driver_killed_then_resume(tmp_path):
    """SIGKILL a Dask worker process mid-campaign: the campaign completes by itself (Dask reruns the
    lost tasks on the restarted worker).  Then SIGKILL the campaign's own process mid-run and resume:
    the store ends complete.  Both stores hold exactly the local run's rows: none lost, none twice."""
    import json
    import signal
    import subprocess
    import sys
    import threading

    raw = {
        "name": "kill",
        "seed": 2,
        "trials": 30,
        "trial": "campaign_trials:synthetic_trial",
        "methods": {"a": {"method": "x", "options": {"sleep": 0.03}}},
        "grid": [{"points": [5, 6], "methods": ["a"]}],
    }
    cfg = config.normalise(raw)
    total = 60
    campaign.run(cfg, tmp_path / "local", workers=1, progress="quiet")
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        # 1. a worker killed mid-campaign
        pid = next(iter(client.run(os.getpid).values()))
        killed_at = []

        def killer():
            killed_at.append(_wait_for_rows(tmp_path / "w", 8))
            os.kill(pid, signal.SIGKILL)

        t = threading.Thread(target=killer, daemon=True)
        t.start()
        info = campaign.run(cfg, tmp_path / "w", scheduler=client, progress="quiet", commit_seconds=0.0)
        t.join(10)
        assert killed_at and killed_at[0] < total, killed_at  # killed before the end
        assert info["trials_run"] == total
        assert rows(tmp_path / "w") == rows(tmp_path / "local")

        # 2. the campaign's own process killed mid-run, then resumed
        driver = (
            "import json, sys, campaign_trials\nfrom hullnav import campaign\nfrom hullnav.campaign import config\n"
            "campaign.run(config.normalise(json.loads(sys.argv[1])), sys.argv[2], scheduler=sys.argv[3], "
            "progress='quiet', commit_seconds=0.0)\n"
        )
        out = tmp_path / "d"
        p = subprocess.Popen([sys.executable, "-c", driver, json.dumps(raw), str(out), cluster.scheduler_address])
        try:
            at = _wait_for_rows(out, 8)
            p.send_signal(signal.SIGKILL)
        finally:
            p.kill()
            p.wait(30)
        assert at < total
        info = campaign.run(cfg, out, resume=True, scheduler=client, progress="quiet")
        assert info["already"] >= at and info["already"] + info["trials_run"] == total
    assert rows(out) == rows(tmp_path / "local")
    with Store(out, create=False) as st:
        keys = [r[:3] for r in st.rows()]
    assert len(keys) == len(set(keys)) == total
