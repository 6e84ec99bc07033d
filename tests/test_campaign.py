"""Campaign engine: configuration, seeding, store, determinism under split/resume, failures, export."""

from __future__ import annotations

import io
import json
import sqlite3
import sys

import numpy as np
import pytest

from hullnav import campaign
from hullnav.campaign import ConfigError, config
from hullnav.campaign.executors import Chunk, InProcess
from hullnav.campaign.progress import Progress
from hullnav.campaign.store import COLUMNS, Store
from hullnav.studies import paper

SYN = "campaign_trials:synthetic_trial"
SECONDS = 3 + COLUMNS.index("seconds")


def syn_cfg(**over):
    raw = {
        "name": "t",
        "seed": 5,
        "trials": 12,
        "trial": SYN,
        "methods": {"a": {"method": "x"}, "b": {"method": "y", "options": {"fail_every": 5}}},
        "grid": [{"name": "g", "points": [8, 16], "methods": ["a", "b"], "sweep": {"tx": [0.0, 1.0]}}],
    }
    raw.update(over)
    return config.normalise(raw)


def sel_cfg(trials=6):
    """A real selection campaign with the methods that exist on every build (all, random)."""
    return config.normalise(
        {
            "name": "sel",
            "seed": 11,
            "trials": trials,
            "methods": {
                "all": {"method": "all"},
                "rnd4": {"method": "random", "k": 4},
                "rnd4_pdop": {"method": "random", "k": 4, "criterion": "adop", "from": "all"},
                "too_many": {"method": "random", "k": 40},
            },
            "grid": [
                {
                    "name": "g",
                    "points": [10, 20],
                    "methods": ["all", "rnd4", "rnd4_pdop", "too_many"],
                    "position": [0.5, 1.0, [8.0, 12.0]],
                    "attitude_deg": [30, 10, 25],
                }
            ],
        }
    )


def rows(d, drop_seconds=True):
    with Store(d, create=False) as st:
        out = st.rows()
    if drop_seconds:
        out = [r[:SECONDS] + r[SECONDS + 1 :] for r in out]
    return out


# ---------------------------------------------------------------------------------------------
# configuration


@pytest.mark.parametrize(
    "raw, key",
    [
        ({"methods": {"a": {}}, "grid": [{"points": [5], "methods": ["a"]}]}, "trials"),
        ({"trials": 0, "methods": {"a": {}}, "grid": [{"points": [5], "methods": ["a"]}]}, "trials"),
        ({"trials": 2, "bogus": 1, "methods": {"a": {}}, "grid": [{"points": [5], "methods": ["a"]}]}, "bogus"),
        (
            {"trials": 2, "methods": {"a": {"criterion": "xdop"}}, "grid": [{"points": [5], "methods": ["a"]}]},
            "methods.a.criterion",
        ),
        ({"trials": 2, "methods": {"a": {"k": "many"}}, "grid": [{"points": [5], "methods": ["a"]}]}, "methods.a.k"),
        ({"trials": 2, "methods": {"a": {}}, "grid": [{"points": [5], "methods": ["b"]}]}, "methods[0]"),
        ({"trials": 2, "methods": {"a": {}}, "grid": [{"points": [3], "methods": ["a"]}]}, "points[0]"),
        (
            {
                "trials": 2,
                "methods": {"a": {"from": "b"}, "b": {"from": "a"}},
                "grid": [{"points": [5], "methods": ["a", "b"]}],
            },
            "circular",
        ),
        (
            {"trials": 2, "methods": {"a": {"from": "b"}, "b": {}}, "grid": [{"points": [5], "methods": ["a"]}]},
            "methods.a.from",
        ),
        (
            {
                "trials": 2,
                "methods": {"a": {}},
                "grid": [{"points": [5], "methods": ["a"], "position": [0, 0, [5, 4]]}],
            },
            "position[2]",
        ),
        (
            {"trials": 2, "methods": {"a": {}}, "grid": [{"points": [5], "methods": ["a"], "sweep": {"tq": [1]}}]},
            "sweep.tq",
        ),
        (
            {
                "trials": 2,
                "camera": {"focal_mm": -1},
                "methods": {"a": {}},
                "grid": [{"points": [5], "methods": ["a"]}],
            },
            "camera.focal_mm",
        ),
    ],
)
def test_config_errors_name_the_key(raw, key):
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        config.normalise(raw)


def test_config_error_is_a_hullnav_error():
    from hullnav import HullnavError

    assert issubclass(ConfigError, HullnavError) and issubclass(ConfigError, ValueError)


def test_toml_errors(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("trials = [\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        config.load(p)
    with pytest.raises(ConfigError, match="no such file"):
        config.load(tmp_path / "none.toml")


def test_example_config_is_valid():
    from pathlib import Path

    cfg = config.load(Path(__file__).parents[1] / "examples" / "campaign.toml")
    assert cfg["trials"] == 50 and len(config.expand(cfg)) == 12


def test_experiment_ids_depend_on_parameters_only():
    a = config.expand(syn_cfg())
    raw_grid = {"name": "g", "points": [16, 8, 32], "methods": ["b", "a"], "sweep": {"tx": [1.0, 0.0]}}
    b = config.expand(syn_cfg(grid=[{"name": "other", "points": [4], "methods": ["a"]}, raw_grid]))
    ids_b = {e.key: e.id for e in b}
    for e in a:  # reordering grids, point counts, sweeps or methods keeps every id
        assert ids_b[e.key] == e.id
    assert len({e.id for e in b}) == len(b)
    # the id is the documented hash of the key
    e = a[0]
    assert e.id == config.experiment_id(config.experiment_key(e.n, e.position, e.attitude_deg, e.target))
    # a grid's own target makes other experiments
    c = config.expand(syn_cfg(grid=[{"points": [8], "methods": ["a"], "target": {"center_m": [0.5, 0.5]}}]))
    assert c[0].target == {"size_m": [1.0, 1.0], "center_m": [0.5, 0.5]} and c[0].id not in {x.id for x in a}


def test_target_depth_and_grid_trials():
    from hullnav.campaign.trial import draw_points

    a = config.expand(syn_cfg())
    # depth 0 (or absent) is the planar target: same keys, same ids, same points
    z = config.expand(syn_cfg(target={"depth_m": 0.0}))
    assert [e.id for e in z] == [e.id for e in a] and all("depth_m" not in e.target for e in z)
    d = config.expand(syn_cfg(grid=[{"points": [8], "methods": ["a"], "target": {"depth_m": 0.5}}]))
    assert d[0].target["depth_m"] == 0.5 and d[0].id not in {e.id for e in a}
    flat = draw_points(a[0].target, 8, np.random.default_rng(3))
    deep = draw_points(d[0].target, 8, np.random.default_rng(3))
    assert np.array_equal(flat[:, :2], deep[:, :2]) and not flat[:, 2].any()
    assert np.all(np.abs(deep[:, 2]) <= 0.25) and np.ptp(deep[:, 2]) > 0
    with pytest.raises(ConfigError, match="target.depth_m"):
        syn_cfg(target={"depth_m": -1})
    # a grid's own trial count: its experiments (and only those) get it, with their own ids
    g = syn_cfg(
        grid=[
            {"name": "g", "points": [8], "methods": ["a"]},
            {"name": "h", "points": [8], "methods": ["b"], "trials": 3},
        ]
    )
    ex = {e.memberships[0][0]: e for e in config.expand(g)}
    assert ex["g"].trials == 12 and ex["h"].trials == 3 and ex["g"].id != ex["h"].id
    assert config.n_tasks(g) == 15 and "trials" not in g["grid"][0]
    with pytest.raises(ConfigError, match=r"grid\[0\].*trials"):
        syn_cfg(grid=[{"points": [8], "methods": ["a"], "trials": 0}])


def test_grid_trials_run_and_resume(tmp_path):
    g = syn_cfg(
        grid=[
            {"name": "g", "points": [8], "methods": ["a"]},
            {"name": "h", "points": [8], "methods": ["b"], "trials": 3},
        ]
    )
    info = campaign.run(g, tmp_path, workers=1, progress="quiet")
    assert info["trials_total"] == info["trials_run"] == 15
    assert len(rows(tmp_path)) == 15
    assert campaign.run(g, tmp_path, resume=True, workers=1, progress="quiet")["trials_run"] == 0


def test_trial_rng_is_numpys_pattern():
    g = campaign.trial_rng(3, 12345, 7)
    assert np.array_equal(g.random(4), np.random.default_rng([3, 12345, 7]).random(4))


def test_shared_cells_union_methods_and_dependency_order():
    cfg = config.normalise(
        {
            "trials": 1,
            "trial": SYN,
            "methods": {"b4": {"from": "h"}, "h": {}, "x": {}},
            "grid": [
                {"name": "one", "points": [6], "methods": ["b4", "h"]},
                {"name": "two", "points": [6, 7], "methods": ["x"]},
            ],
        }
    )
    exps = {e.n: e for e in config.expand(cfg)}
    assert exps[6].methods == ("h", "b4", "x")  # dependency first, then config order
    assert exps[7].methods == ("x",)
    assert {m[0] for m in exps[6].memberships} == {"one", "two"}


# ---------------------------------------------------------------------------------------------
# running, resuming, determinism


def test_inprocess_and_pool_identical(tmp_path):
    cfg = sel_cfg()
    campaign.run(cfg, tmp_path / "a", workers=1, progress="quiet")
    campaign.run(cfg, tmp_path / "b", workers=2, progress="quiet")
    ra, rb = rows(tmp_path / "a"), rows(tmp_path / "b")
    assert ra == rb
    n_exp = len(config.expand(cfg))
    assert len(ra) == n_exp * cfg["trials"] * 4
    # failures are recorded with their text, not lost
    bad = [r for r in ra if r[2] == "too_many"]
    assert bad and all(r[3] == "error" and "k = 40" in r[4] for r in bad)
    ok = [r for r in ra if r[2] == "rnd4_pdop"]
    assert all(r[3] == "ok" and len(json.loads(r[2 + COLUMNS.index("indices")])) == 4 for r in ok)


def test_split_resume_identical(tmp_path):
    """Stop a run after a few chunks (as Ctrl-C would), resume it: identical to one run."""
    cfg = sel_cfg(trials=8)
    campaign.run(cfg, tmp_path / "ref", workers=1, progress="quiet")

    class Stop(Exception):
        pass

    orig = InProcess.run

    def interrupted(self, cfg_, chunks, on_done):
        for i, c in enumerate(chunks):
            if i == 3:
                raise Stop
            on_done(c, __import__("hullnav.campaign.trial", fromlist=["x"]).run_chunk(cfg_, c.exp, c.trials))

    InProcess.run = interrupted
    try:
        with pytest.raises(Stop):
            campaign.run(cfg, tmp_path / "split", workers=1, progress="quiet")
    finally:
        InProcess.run = orig
    partial = rows(tmp_path / "split")
    assert 0 < len(partial) < len(rows(tmp_path / "ref"))
    with pytest.raises(ConfigError, match="--resume"):
        campaign.run(cfg, tmp_path / "split", workers=1, progress="quiet")
    info = campaign.run(cfg, tmp_path / "split", workers=2, progress="quiet", resume=True)
    assert info["already"] > 0 and info["trials_run"] + info["already"] == info["trials_total"]
    assert rows(tmp_path / "split") == rows(tmp_path / "ref")
    # resuming a complete campaign runs nothing
    assert campaign.run(cfg, tmp_path / "split", resume=True, progress="quiet")["trials_run"] == 0
    with Store(tmp_path / "split", create=False) as st:
        assert [r["status"] for r in st.runs()] == ["interrupted", "complete", "complete"]


def test_resume_with_other_config_refused(tmp_path):
    campaign.run(syn_cfg(), tmp_path, workers=1, progress="quiet")
    with pytest.raises(ConfigError, match=r"differs in: .*trials"):
        campaign.run(syn_cfg(trials=13), tmp_path, workers=1, progress="quiet", resume=True)


def test_chunking_does_not_change_numbers(tmp_path):
    cfg = syn_cfg()
    campaign.run(cfg, tmp_path / "a", workers=1, progress="quiet")
    from hullnav.campaign import runner

    chunks = runner.plan(cfg, {}, workers=1, max_chunk=1)
    st = Store(tmp_path / "b" / "results.sqlite")
    st.init_config(cfg, config.expand(cfg), resume=False, version="x")
    InProcess().run(cfg, list(reversed(chunks)), lambda c, r: st.write(r))
    st.close()
    assert rows(tmp_path / "a", False) == rows(tmp_path / "b", False)


def test_unique_key_and_atomic_batches(tmp_path):
    cfg = syn_cfg()
    campaign.run(cfg, tmp_path, workers=1, progress="quiet")
    db = sqlite3.connect(tmp_path / "results.sqlite")
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    r = db.execute("SELECT * FROM results LIMIT 1").fetchone()
    with pytest.raises(sqlite3.IntegrityError):
        db.execute(f"INSERT INTO results VALUES ({','.join('?' * len(r))})", r)
    (n,) = db.execute("SELECT COUNT(*) FROM (SELECT DISTINCT experiment_id, trial, method FROM results)").fetchone()
    assert n == db.execute("SELECT COUNT(*) FROM results").fetchone()[0]
    stored = json.loads(db.execute("SELECT value FROM meta WHERE key='config'").fetchone()[0])
    assert stored == cfg
    db.close()
    st = Store(tmp_path)
    bad = [(1, 1, "a", "ok", *[None] * (len(COLUMNS) - 1)), r]  # second row duplicates: whole batch rolls back
    before = st.count()
    with pytest.raises(sqlite3.IntegrityError):
        with st.transaction():
            st.db.executemany(f"INSERT INTO results VALUES ({','.join('?' * len(r))})", bad)
    assert st.count() == before
    st.close()


def test_trial_function_exception_recorded(tmp_path):
    cfg = syn_cfg(trial="campaign_trials:broken_trial")  # raises TypeError (a registered trial function)
    info = campaign.run(cfg, tmp_path, workers=1, progress="quiet")
    r = rows(tmp_path)
    assert info["error_rows"] == len(r) > 0 and all(x[3] == "error" and "TypeError" in x[4] for x in r)


def test_dead_worker_is_retried(tmp_path):
    """A worker process that dies (os._exit) loses nothing: the trial is rerun."""
    flag = tmp_path / "crashed"
    cfg = syn_cfg(
        methods={"a": {"method": "x", "options": {"crash_file": str(flag), "crash_trial": 3}}, "b": {"method": "y"}}
    )
    flag.touch()
    campaign.run(cfg, tmp_path / "ref", workers=1, progress="quiet")
    flag.unlink()
    campaign.run(cfg, tmp_path / "pool", workers=2, progress="quiet")
    assert flag.exists()  # a worker did die
    assert rows(tmp_path / "pool", False) == rows(tmp_path / "ref", False)


# ---------------------------------------------------------------------------------------------
# export, progress, paper study config


def test_export_csv_parquet(tmp_path, monkeypatch):
    campaign.run(syn_cfg(), tmp_path, workers=1, progress="quiet")
    st = Store(tmp_path, create=False)
    n = st.export_csv(tmp_path / "r.csv")
    text = (tmp_path / "r.csv").read_text().splitlines()
    assert len(text) == n + 1 and text[0].startswith("experiment_id,n,trial,method,status")
    pq = pytest.importorskip("pyarrow.parquet")
    assert st.export_parquet(tmp_path / "r.parquet") == n
    t = pq.read_table(tmp_path / "r.parquet")
    assert t.num_rows == n and "pdop" in t.column_names
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    with pytest.raises(ConfigError, match="pyarrow"):
        st.export_parquet(tmp_path / "x.parquet")
    st.close()


def test_progress_modes():
    s = io.StringIO()
    p = Progress(10, mode="lines", stream=s, interval=0)
    p.update(5)
    p.update(5)
    p.close()
    out = s.getvalue()
    assert "10 trials to run" in out and "5/10" in out and "ETA" in out
    s = io.StringIO()
    p = Progress(10, mode="quiet", stream=s)
    p.update(10)
    p.close()
    assert s.getvalue() == ""

    class Tty(io.StringIO):
        def isatty(self):
            return True

    s = Tty()
    p = Progress(4, stream=s, interval=0)
    p.update(2)
    p.close()
    assert p.mode == "bar" and "\r[" in s.getvalue() and "/s ETA" in s.getvalue()


def test_paper_config_needs_methods():
    with pytest.raises(ConfigError, match="'hull'"):
        paper.study_config(methods={"all", "random"})
    cfg = paper.study_config(methods={"all", "hull", "brute-force"})
    assert cfg["methods"]["optimal_pdop"]["method"] == "brute-force" and "bruteforce_pdop" not in cfg["methods"]
    full = paper.study_config(methods={"all", "hull", "chan", "optimal", "brute-force", "exchange"})
    q = paper.study_config(quick=True, methods={"all", "hull", "optimal", "brute-force", "exchange"})
    assert full["trials"] == 300 and q["trials"] == 30
    assert full["methods"]["optimal_pdop"]["method"] == "optimal" and full["methods"]["optimal_pdop"]["k"] is None
    assert full["methods"]["best4_hull_pdop"]["from"] == "hull"
    # quick experiments at the shared point counts are the same experiments as the full study's
    fk = {e.key for e in config.expand(full)}
    assert {e.key for e in config.expand(q) if e.n in (10, 20)} <= fk
    assert paper.study_config(methods={"all", "hull", "optimal"}, trials=7, seed=3)["trials"] == 7


def test_chunk_key_unique():
    c = Chunk({"id": 255, "methods": ["a"]}, [0, 1, 2])
    assert c.key == "hullnav-ff-0-2-3-0"
