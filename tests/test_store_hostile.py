"""Hostile results stores (issue #22): damaged, foreign and newer stores are refused before a resume
or a report — one line (CLI: stderr, exit 2; API: a ``StoreError``), nothing written —; missing
rows are refilled by ``--resume`` to exactly an uninterrupted run; a ``kill -9`` of a run leaves no
worker process behind.

Table-driven: every damage goes through four doors, the API and the CLI of a resume
(``campaign.run(..., resume=True)``, ``hullnav reproduce --quick --trials 2 --resume``) and of a
report (``generic_report``, ``hullnav campaign report``), and the paper study's statistics
(``paper_summary``).  The store is the paper study's (``reproduce --quick --trials 2``, 354 rows),
built once per module.
"""

from __future__ import annotations

import os
import random
import shutil
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from hullnav import campaign
from hullnav.campaign import config
from hullnav.campaign.executors import Chunk
from hullnav.campaign.results import Results
from hullnav.campaign.runner import checked_rows
from hullnav.campaign.schema import COLUMNS
from hullnav.campaign.store import (
    Store,
    StoreCorruptError,
    StoreError,
    StoreSchemaError,
    StoreVersionError,
)
from hullnav.cli import main
from hullnav.core.errors import HullnavError
from hullnav.studies import paper

TRIALS = 2  # reproduce --quick --trials 2: 28 experiments, 56 trials, 354 rows
SECONDS = 3 + COLUMNS.index("seconds")
CLI = [sys.executable, "-c", "import sys, campaign_trials; from hullnav.cli import main; sys.exit(main())"]


def paper_cfg():
    return paper.study_config(quick=True, trials=TRIALS)  # what `reproduce --quick --trials 2` runs


@pytest.fixture(scope="module")
def paper_store(tmp_path_factory):
    d = tmp_path_factory.mktemp("paper") / "ref"
    campaign.run(paper_cfg(), d, workers=1, progress="quiet")
    return d


def copy_store(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def all_rows(d, drop_seconds=False):
    db = sqlite3.connect(Path(d) / "results.sqlite")
    try:
        out = db.execute("SELECT * FROM results ORDER BY experiment_id, trial, method").fetchall()
    finally:
        db.close()
    return [r[:SECONDS] + r[SECONDS + 1 :] for r in out] if drop_seconds else out


def snapshot(d: Path) -> dict:
    """Every file of the campaign directory, but the writer's lock file (it holds the pid of the last
    process that tried to write: not the store)."""
    return {f.name: f.read_bytes() for f in sorted(d.iterdir()) if f.is_file() and not f.name.endswith(".lock")}


# ---- damage, one function per case ------------------------------------------------------------


def sql(*statements):
    def damage(p: Path) -> None:
        db = sqlite3.connect(p)
        try:
            for s in statements:
                db.execute(s)
            db.commit()
        finally:
            db.close()

    return damage


def garbage_page(p: Path) -> None:
    """Overwrite the page in the middle of the file with random bytes (seeded)."""
    db = sqlite3.connect(p)
    n, size = db.execute("PRAGMA page_count").fetchone()[0], db.execute("PRAGMA page_size").fetchone()[0]
    db.close()
    data = bytearray(p.read_bytes())
    page = n // 2
    data[page * size : (page + 1) * size] = random.Random(22).randbytes(size)
    p.write_bytes(bytes(data))


def truncated(p: Path) -> None:
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])


def not_sqlite(p: Path) -> None:
    p.write_bytes(b"%PDF-1.7\n" + bytes(range(256)) * 40)


def without_unique_key(p: Path) -> None:
    """The results table recreated with the same columns but no UNIQUE (experiment, trial, method)."""
    db = sqlite3.connect(p)
    (ddl,) = db.execute("SELECT sql FROM sqlite_master WHERE name = 'results'").fetchone()
    assert ddl.count("UNIQUE (experiment_id, trial, method)") == 1, ddl
    ddl = ddl.replace("UNIQUE (experiment_id, trial, method)", "CHECK (1)").replace("TABLE results", "TABLE r2", 1)
    db.executescript(
        f"{ddl};INSERT INTO r2 SELECT * FROM results; DROP TABLE results; ALTER TABLE r2 RENAME TO results;"
    )
    db.commit()
    db.close()


FIRST = "(SELECT MIN(rowid) FROM results WHERE status = 'ok')"

#: name -> (damage, error class, fragment of the one line)
CASES = {
    # the cases
    "garbage page in the middle": (garbage_page, StoreCorruptError, "damaged"),
    "written by hullnav 99.0": (
        sql("UPDATE meta SET value = '99.0' WHERE key = 'hullnav_version'"),
        StoreVersionError,
        "written by hullnav 99.0, newer",
    ),
    "unknown extra column": (sql("ALTER TABLE results ADD COLUMN bonus REAL"), StoreSchemaError, "results.bonus"),
    "missing table": (sql("DROP TABLE runs"), StoreSchemaError, "table runs missing"),
    "text in a numeric column (pdop = 'nan')": (
        sql(f"UPDATE results SET pdop = 'nan' WHERE rowid = {FIRST}"),
        StoreCorruptError,
        "pdop holds str 'nan', not a number",
    ),
    "truncated file": (truncated, StoreCorruptError, "damaged"),
    "not an SQLite file": (not_sqlite, StoreError, "not a valid SQLite database"),
    # the rest of their classes
    "unknown table": (sql("CREATE TABLE notes (x)"), StoreSchemaError, "table notes"),
    "unknown trigger": (
        sql("CREATE TRIGGER t AFTER INSERT ON results BEGIN DELETE FROM results; END"),
        StoreSchemaError,
        "trigger t",
    ),
    "unknown index": (sql("CREATE INDEX i ON results (method)"), StoreSchemaError, "index i"),
    "unknown view": (sql("CREATE VIEW v AS SELECT * FROM results"), StoreSchemaError, "view v"),
    "results without its unique key": (without_unique_key, StoreSchemaError, "keys or indexes of table results"),
    "column missing (an older layout)": (sql("ALTER TABLE results DROP COLUMN extra"), StoreSchemaError, "extra"),
    "text in an integer column": (
        sql(f"UPDATE results SET nodes = 'many' WHERE rowid = {FIRST}"),
        StoreCorruptError,
        "nodes holds str 'many', not an integer",
    ),
    "fraction in an integer column": (
        sql(f"UPDATE results SET k = 4.5 WHERE rowid = {FIRST}"),
        StoreCorruptError,
        "k holds float 4.5, not an integer",
    ),
    "blob in a numeric column": (
        sql(f"UPDATE results SET gap = x'00ff' WHERE rowid = {FIRST}"),
        StoreCorruptError,
        "gap holds bytes",
    ),
    "unknown status": (
        sql(f"UPDATE results SET status = 'maybe' WHERE rowid = {FIRST}"),
        StoreCorruptError,
        "status holds 'maybe'",
    ),
    "indices not JSON": (
        sql(f"UPDATE results SET indices = '[1,' WHERE rowid = {FIRST}"),
        StoreCorruptError,
        "not JSON",
    ),
    "row of no experiment": (
        sql(f"UPDATE results SET experiment_id = 5 WHERE rowid = {FIRST}"),
        StoreCorruptError,
        "no experiment of the stored configuration",
    ),
    "row past the last trial": (
        sql(f"UPDATE results SET trial = 999 WHERE rowid = {FIRST}"),
        StoreCorruptError,
        f"the experiment has trials 0-{TRIALS - 1}",
    ),
    "negative trial": (sql(f"UPDATE results SET trial = -1 WHERE rowid = {FIRST}"), StoreCorruptError, "negative"),
    "row of a method the experiment does not run": (
        sql(f"UPDATE results SET method = 'zz' WHERE rowid = {FIRST}"),
        StoreCorruptError,
        "does not run this method",
    ),
    "configuration edited": (
        sql("UPDATE meta SET value = replace(value, '\"seed\":2019', '\"seed\":2020') WHERE key = 'config'"),
        StoreCorruptError,
        "does not match its hash",
    ),
    "no writer version": (sql("DELETE FROM meta WHERE key = 'hullnav_version'"), StoreCorruptError, "hullnav_version"),
    "experiments table short of one": (
        sql("DELETE FROM experiments WHERE rowid = (SELECT MIN(rowid) FROM experiments)"),
        StoreCorruptError,
        "experiments table",
    ),
}


def _resume_api(d):
    campaign.run(paper_cfg(), d, resume=True, workers=1, progress="quiet")


def _report_api(d):
    from hullnav.report.campaign import generic_report

    generic_report(d)


def _stats_api(d):
    from hullnav.studies.paper_stats import paper_summary

    with Store(d, create=False) as st:
        paper_summary(Results(st))


def _resume_cli(d):
    return ["reproduce", "--quick", "--trials", str(TRIALS), "--out", str(d), "--resume", "--workers", "1", "--quiet"]


def _report_cli(d):
    return ["campaign", "report", str(d)]


DOORS = {
    "resume (API)": _resume_api,
    "report (API)": _report_api,
    "paper_stats (API)": _stats_api,
    "resume (CLI)": _resume_cli,
    "report (CLI)": _report_cli,
}


@pytest.mark.parametrize("door", list(DOORS))
@pytest.mark.parametrize("case", list(CASES))
def test_hostile_store_refused_nothing_written(case, door, paper_store, tmp_path, capsys):
    damage, err_type, fragment = CASES[case]
    d = copy_store(paper_store, tmp_path / "d")
    damage(d / "results.sqlite")
    before = snapshot(d)
    if door.endswith("(API)"):
        with pytest.raises(err_type) as ei:
            DOORS[door](d)
        msg = str(ei.value)
        assert isinstance(ei.value, HullnavError) and isinstance(ei.value, StoreError)
        assert "\n" not in msg and "results.sqlite" in msg and fragment in msg, msg
    else:
        try:
            code = main(DOORS[door](d))
        except SystemExit as exc:  # pragma: no cover - argparse
            code = exc.code
        _, err = capsys.readouterr()
        assert code == 2, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in err, err
        assert "results.sqlite" in err and fragment in err, err
    assert snapshot(d) == before  # nothing written: not the store, not a report, not a -wal left behind


def test_text_value_row_is_named(paper_store, tmp_path):
    d = copy_store(paper_store, tmp_path / "d")
    db = sqlite3.connect(d / "results.sqlite")
    rowid, eid, trial, method = db.execute(
        f"SELECT rowid, experiment_id, trial, method FROM results WHERE rowid = {FIRST}"
    ).fetchone()
    db.close()
    CASES["text in a numeric column (pdop = 'nan')"][0](d / "results.sqlite")
    with pytest.raises(StoreCorruptError) as ei:
        Store(d, create=False)
    assert f"results row {rowid} (experiment_id {eid}, trial {trial}, method '{method}'): pdop" in str(ei.value)


def test_results_reader_checks_values_itself(paper_store, tmp_path, monkeypatch):
    """The report's reader checks every numeric field again (a second wall behind check_store)."""
    import json

    from hullnav.campaign import store as store_mod

    def config_only(db, path, *, need_config):  # check_store without its checks
        return json.loads(db.execute("SELECT value FROM meta WHERE key = 'config'").fetchone()[0])

    d = copy_store(paper_store, tmp_path / "d")
    CASES["text in a numeric column (pdop = 'nan')"][0](d / "results.sqlite")
    monkeypatch.setattr(store_mod, "check_store", config_only)
    with pytest.raises(StoreCorruptError, match=r"results row \d+ .*pdop holds str 'nan', not a number"):
        with Store(d, create=False) as st:
            Results(st)


# ---- missing rows: refilled exactly ---------------------------------------------------------------


@pytest.mark.parametrize("via", ["api", "cli"])
def test_deleted_rows_refilled_exactly(via, paper_store, tmp_path, capsys, monkeypatch):
    """1 of 5 rows deleted (every trial loses some): the report refuses the incomplete store with one
    line, --resume refills it to exactly the uninterrupted run (row by row, the selection times
    aside), and the report is then written."""
    d = copy_store(paper_store, tmp_path / "d")
    want = all_rows(paper_store)
    db = sqlite3.connect(d / "results.sqlite")
    db.execute("DELETE FROM results WHERE rowid % 5 = 0")
    db.commit()
    db.close()
    kept = all_rows(d)
    assert len(kept) == len(want) - len(want) // 5  # 354 -> 284 rows
    code = main(_report_cli(d))
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "incomplete" in err and "--resume" in err, err
    assert not (d / "report.md").exists()
    if via == "api":
        info = campaign.run(paper_cfg(), d, resume=True, workers=1, progress="quiet")
        assert info["trials_run"] + info["already"] == info["trials_total"] and info["trials_run"] > 0
    else:
        import hullnav.report.paper as paper_rep  # figures 5-11: drawn by test_campaign_paper, not again here

        drawn = []
        monkeypatch.setattr(paper_rep, "figures", lambda s, out: drawn.append(out))
        assert main(_resume_cli(d)) == 0, capsys.readouterr().err
        assert (d / "report.md").exists() and (d / "summary.json").exists() and len(drawn) == 1
    got = all_rows(d)
    assert len(got) == len(want)
    assert [r[:SECONDS] + r[SECONDS + 1 :] for r in got] == [r[:SECONDS] + r[SECONDS + 1 :] for r in want]
    assert set(kept) <= set(got)  # every row that survived is still there, byte for byte (its time too)


def _syn_cfg(trials=6):
    return config.normalise(
        {
            "name": "partial",
            "seed": 3,
            "trials": trials,
            "trial": "campaign_trials:synthetic_trial",
            "methods": {"a": {"method": "x"}, "b": {"method": "y", "options": {"fail_every": 4}}, "c": {}},
            "grid": [{"name": "g", "points": [5, 7], "methods": ["a", "b", "c"]}],
        }
    )


@pytest.mark.parametrize(
    "where, trials_rerun",
    [
        ("experiment_id = (SELECT MIN(experiment_id) FROM results) AND trial = 3 AND method = 'b'", 1),  # one row
        ("trial = 2", 2),  # whole trials (of both experiments)
        ("method = 'c' AND trial % 2 = 0", 6),  # one method of every other trial
    ],
)
def test_partial_trial_fills_only_the_missing_rows(where, trials_rerun, tmp_path):
    """A trial with some of its rows missing is rerun whole, and only its absent rows are written:
    the rows already stored stay byte for byte (their `seconds` too), no row is duplicated."""
    cfg = _syn_cfg()
    campaign.run(cfg, tmp_path / "ref", workers=1, progress="quiet")
    d = copy_store(tmp_path / "ref", tmp_path / "d")
    db = sqlite3.connect(d / "results.sqlite")
    db.execute(f"DELETE FROM results WHERE {where}")
    db.execute("DELETE FROM runs")  # whatever the bookkeeping says: the rows decide
    db.commit()
    db.close()
    kept = all_rows(d)
    # mark the kept rows' times, so that a rewrite of any of them would show
    db = sqlite3.connect(d / "results.sqlite")
    db.execute("UPDATE results SET seconds = 1234.5")
    db.commit()
    db.close()
    info = campaign.run(cfg, d, resume=True, workers=1, progress="quiet")
    assert info["trials_run"] == trials_rerun
    got = all_rows(d)
    assert len(got) == len({r[:3] for r in got}) == len(all_rows(tmp_path / "ref"))
    assert [r for r in got if r[SECONDS] == 1234.5] == [r[:SECONDS] + (1234.5,) + r[SECONDS + 1 :] for r in kept]
    assert [r[:SECONDS] + r[SECONDS + 1 :] for r in got] == all_rows(tmp_path / "ref", drop_seconds=True)
    assert campaign.run(cfg, d, resume=True, workers=1, progress="quiet")["trials_run"] == 0


def test_rows_checked_before_they_are_written():
    """A faulty trial function cannot poison the store: rows of unknown methods, duplicates, missing
    methods and values of the wrong type become error rows naming the problem."""
    exp = {"id": 7, "methods": ["a", "b"]}
    blank = [None] * len(COLUMNS)

    def row(t, m, **kw):
        v = dict(zip(COLUMNS, blank))
        v.update(status="ok", **kw)
        return (7, t, m, *[v[c] for c in COLUMNS])

    rows = [
        row(0, "a", pdop=0.5),
        row(0, "b", pdop="nan"),  # text in a numeric column
        row(1, "a", k=2.5),  # a fraction in an integer column
        row(2, "a"),
        row(2, "zz"),  # a method the experiment does not run
        row(3, "a"),
        row(3, "a"),  # twice
        row(4, "b"),  # "a" missing
    ]
    out = checked_rows(Chunk(exp, [0, 1, 2, 3, 4]), rows)
    got = {(r[1], r[2]): r for r in out}
    assert sorted(got) == [(t, m) for t in range(5) for m in ("a", "b")] and len(out) == 10
    err = {k: r[4] for k, r in got.items() if r[3] == "error"}
    assert got[(0, "a")][3] == "ok" and "pdop = 'nan' (str) is not a number" in err[(0, "b")]
    assert "k = '2.5' (float) is not an integer" in err[(1, "a")]
    assert "method 'zz'" in err[(2, "a")] and "method 'zz'" in err[(2, "b")]
    assert "2 rows for method 'a'" in err[(3, "b")]
    assert "no row for this method" in err[(4, "a")] and got[(4, "b")][3] == "ok"


# ---- workers die with their parent ----------------------------------------------------------------

LINUX = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc (Linux) to list processes")


def _stat(pid: int):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()
    except OSError:
        return None


def alive(pid: int) -> bool:
    """Running (a zombie waiting for init to reap it is dead)."""
    st = _stat(pid)
    return st is not None and st[0] != "Z"


def descendants(root: int) -> list[int]:
    kids: dict[int, list[int]] = {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            st = _stat(int(name))
            if st is not None:
                kids.setdefault(int(st[1]), []).append(int(name))
    out, todo = [], [root]
    while todo:
        for c in kids.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


#: what was measured by the tests below (printed with -s): seconds from the kill to the last death
MEASURED: dict[str, float] = {}


def left_alive(pids, seconds=5.0, label="") -> list[int]:
    """The processes of ``pids`` still alive ``seconds`` after now (polled: returns once all died)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        if not any(alive(p) for p in pids):
            MEASURED[label] = time.monotonic() - t0
            print(f"{label}: {len(pids)} processes, all gone {MEASURED[label]:.2f} s after the kill")
            return []
        time.sleep(0.05)
    return [p for p in pids if alive(p)]


TOML = """
name = "orphans"
seed = 1
trials = 40
trial = "campaign_trials:synthetic_trial"
[methods.a]
method = "x"
options = { sleep = 0.05 }
[methods.b]
method = "y"
[[grid]]
name = "g"
points = [5, 6]
methods = ["a", "b"]
"""


@LINUX
def test_kill_9_leaves_no_worker_alive(tmp_path):
    """`kill -9` of `campaign run --workers 2` (the parent alone, not its process group): 5 s later no
    process it started is alive; a resume then completes the store, every trial once."""
    cfg = tmp_path / "c.toml"
    cfg.write_text(TOML)
    out = tmp_path / "o"
    argv = ["campaign", "run", str(cfg), "--out", str(out), "--workers", "2", "--commit-seconds", "0.2"]
    proc = subprocess.Popen(
        CLI + argv + ["--no-report", "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,  # the killed run's resource tracker reports its semaphores
        start_new_session=True,
    )
    db = out / "results.sqlite"
    kids, n = [], 0
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and n == 0:
            time.sleep(0.1)
            if db.exists():
                try:
                    con = sqlite3.connect(db, timeout=1)
                    n = con.execute("SELECT COUNT(*) FROM results").fetchone()[0]
                    con.close()
                except sqlite3.Error:
                    n = 0
        kids = descendants(proc.pid)
        workers = [k for k in kids if "spawn_main" in Path(f"/proc/{k}/cmdline").read_bytes().decode(errors="replace")]
    finally:
        os.kill(proc.pid, signal.SIGKILL)  # the campaign process only
        proc.wait(timeout=30)
    try:
        assert 0 < n < 2 * 40 * 2, "the campaign should have been writing when it was killed"
        assert len(workers) == 2, kids
        assert left_alive(kids, label="campaign run --workers 2, kill -9") == []
    finally:
        for k in kids:
            if alive(k):
                os.kill(k, signal.SIGKILL)
    r = subprocess.run(CLI + argv + ["--resume", "--no-report", "--quiet"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rows = all_rows(out)
    assert len(rows) == len({x[:3] for x in rows}) == 2 * 40 * 2


CHILD = """
import os, sys, time, multiprocessing as mp
from concurrent.futures import ProcessPoolExecutor
from hullnav.campaign import executors


def init_watchdog(parent):  # the portable path alone: no PR_SET_PDEATHSIG
    executors._set_pdeathsig = lambda: False
    executors.worker_init(parent)


def init_pdeathsig(parent):  # the Linux path alone: no watchdog thread
    assert executors._set_pdeathsig()


def nap(_):
    time.sleep(0.3)
    return os.getpid()


if __name__ == "__main__":
    pools = [
        ProcessPoolExecutor(2, mp_context=mp.get_context("spawn"), initializer=init, initargs=(os.getpid(),))
        for init in (init_watchdog, init_pdeathsig)
    ]
    for pool in pools:
        list(pool.map(nap, range(4)))
        pool.submit(time.sleep, 300)
        pool.submit(time.sleep, 300)
    print(";".join(" ".join(str(p) for p in pool._processes) for pool in pools), flush=True)
    time.sleep(300)
"""


@LINUX
def test_each_death_path_alone(tmp_path):
    """Each of the two mechanisms alone kills two busy workers when their parent is killed -9: the
    watchdog (the parent's pipe; what other platforms have) and PR_SET_PDEATHSIG (Linux)."""
    (tmp_path / "wdchild.py").write_text(textwrap.dedent(CHILD))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen(
        [sys.executable, str(tmp_path / "wdchild.py")],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env=env,
    )
    groups = []
    try:
        line = proc.stdout.readline()
        groups = [[int(x) for x in g.split()] for g in line.strip().split(";")]
        assert [len(g) for g in groups] == [2, 2] and all(alive(p) for g in groups for p in g), line
        time.sleep(0.3)  # all four busy in time.sleep(300)
    finally:
        proc.kill()
        proc.wait(timeout=30)
    try:
        for path, pids in zip(("watchdog", "pdeathsig"), groups):
            assert left_alive(pids, label=f"{path} alone, kill -9") == [], path
    finally:
        for p in (p for g in groups for p in g):
            if alive(p):
                os.kill(p, signal.SIGKILL)
