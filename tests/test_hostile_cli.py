"""Hostile input to the command line (issue #13): one line on stderr and exit status 2, never a
traceback, never unbounded work.  Table-driven and in-process (``hullnav.cli.main``), so the whole
table costs well under a second per row."""

from __future__ import annotations

import os
import sqlite3
import stat
import sys

import pytest

from hullnav.cli import main

POINTS = (
    "x,y\n"
    + "\n".join(
        f"{x},{y}" for x, y in [(0, 0), (1, 0), (1, 1), (0, 1), (0.5, 0.2), (0.2, 0.7), (-0.6, 0.4), (0.3, -0.8)]
    )
    + "\n"
)

GOOD_TOML = """
name = "h"
trials = 2
[methods.hull]
method = "hull"
[[grid]]
points = [6]
methods = ["hull"]
"""

SYNTH_TOML = """
name = "s"
trials = {trials}
trial = "campaign_trials:synthetic_trial"
[methods.a]
method = "x"
options = {{ sleep = {sleep} }}
[[grid]]
points = [5]
methods = ["a"]
"""


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def one_line_2(code, err, fragment):
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert fragment.lower() in err.lower(), err


@pytest.fixture
def pts(tmp_path):
    p = tmp_path / "p.csv"
    p.write_text(POINTS)
    return p


# ---- dop / select ------------------------------------------------------------------------------


def _csv(tmp_path, text, name="bad.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


CSV_CASES = [
    ("huge cell", lambda t: _csv(t, "x,y,z\n" + "1" * 200_000 + ",0,0\n"), "cell"),
    ("huge file", lambda t: _csv(t, "x,y,z\n" + "1,2,3\n" * 12_000_000), "larger than"),
    ("nul bytes", lambda t: _csv(t, "x,y,z\n1,2\x00,3\n"), "bad.csv"),
    ("binary", lambda t: (t / "b.csv").write_bytes(b"\xff\xfe\x00\x01" * 100) and t / "b.csv", "b.csv"),
    ("empty", lambda t: _csv(t, ""), "empty"),
    ("no header", lambda t: _csv(t, "1,2,3\n"), "header"),
    ("nan", lambda t: _csv(t, "x,y\n1,nan\n"), "finite"),
    ("too many rows", lambda t: _csv(t, "x,y\n" + "1,2\n" * 1_000_001), "rows"),
    ("a line of 5000 cells", lambda t: _csv(t, "x,y\n" + "1," * 5000 + "1\n"), "line 2: longer than"),
    ("rows of 900 cells", lambda t: _csv(t, "x,y\n" + ("1," * 900 + "1\n") * 50), "line 2: expected 2 values"),
]


@pytest.mark.parametrize("cmd", ["dop", "select"])
@pytest.mark.parametrize("name,make,fragment", CSV_CASES, ids=[c[0] for c in CSV_CASES])
def test_bad_csv(cmd, name, make, fragment, tmp_path, capsys):
    if name in ("huge file", "too many rows") and cmd == "select":
        pytest.skip("same reader as dop")
    code, _, err = run(capsys, cmd, make(tmp_path))
    one_line_2(code, err, fragment)


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_dev_zero_is_bounded(capsys):
    code, _, err = run(capsys, "dop", "/dev/zero")
    one_line_2(code, err, "/dev/zero")


ARG_CASES = [
    (["dop", "{pts}", "--subset", "99999999999999999999999,0,1,2"], "--subset"),
    (["dop", "{pts}", "--subset", "-99999999999999999999999,0,1,2"], "--subset"),
    (["dop", "{pts}", "--subset", "0,1,2,99"], "subset"),
    (["select", "{pts}", "--method", "random", "--k", "4", "--seed", "-1"], "--seed"),
    (["select", "{pts}", "--method", "random", "--k", "4", "--seed", str(2**70)], "--seed"),
    (["select", "{pts}", "--method", "nosuch"], "method"),
    (["select", "{pts}", "--k", "99999999999999999999999"], "--k"),
    (["select", "{pts}", "--method", "exchange", "--k", "-3"], "k"),
    (["dop", "{pts}", "--sigma-px", "1e300"], "sigma"),
    (["dop", "{pts}", "--width", "99999999999999999999"], "--width"),
    (["reproduce", "--trials", "1000000000000", "--out", "{tmp}/r"], "trials"),
    (["reproduce", "--trials", "100000000", "--out", "{tmp}/r"], "limit"),
    (["reproduce", "--trials", "500000", "--out", "{tmp}/r"], "limit"),  # 500 000 x the study's cells
    (["reproduce", "--seed", "-1", "--out", "{tmp}/r"], "--seed"),
    (["reproduce", "--quick", "--scheduler", "not a url", "--out", "{tmp}/r"], "scheduler"),
    (["campaign", "run", "{good}", "--scheduler", "not a url", "--out", "{tmp}/o"], "scheduler"),
]


@pytest.mark.parametrize("argv,fragment", ARG_CASES, ids=[" ".join(a[0][:1] + a[0][2:4]) for a in ARG_CASES])
def test_bad_arguments(argv, fragment, pts, tmp_path, capsys):
    good = tmp_path / "good.toml"
    good.write_text(GOOD_TOML)
    argv = [a.format(pts=pts, tmp=tmp_path, good=good) for a in argv]
    code, _, err = run(capsys, *argv)
    one_line_2(code, err, fragment)
    assert not (tmp_path / "r" / "results.sqlite").exists()  # refused before anything was written


# ---- campaign configs: refused by `check` and by `run`, before any trial ------------------------

BASE = """
name = "bad"
trials = 2
{top}
[methods.m]
{method}
[[grid]]
points = [6]
methods = ["m"]
"""

CONFIG_CASES = [
    ("unknown method", "", 'method = "nosuch"', "nosuch"),
    ("method not a string", "", "method = 3", "method"),
    ("time_limit in options", "", 'method = "exchange"\noptions = { time_limit = 1 }', "time_limit"),
    ("misspelled option", "", 'method = "exchange"\noptions = { gap_toll = 1e-3 }', "gap_toll"),
    ("bad option type", "", 'method = "optimal"\noptions = { gap_tol = "small" }', "gap_tol"),
    ("bad option value", "", 'method = "relaxation"\noptions = { rel_tol = -1.0 }', "rel_tol"),
    ("seed option", "", 'method = "random"\noptions = { seed = 3 }', "seed"),
    ("nosuchmodule", 'trial = "nosuchmodule:fn"', 'method = "hull"', "nosuchmodule"),
    ("nosuchfn", 'trial = "hullnav.campaign.trial:nosuchfn"', 'method = "hull"', "nosuchfn"),
    ("arbitrary code", 'trial = "os:getcwd"', 'method = "hull"', "os:getcwd"),
    ("arbitrary code 2", 'trial = "os:system"', 'method = "hull"', "registered"),
    ("reserved study", 'study = "paper-2019"', 'method = "hull"', "study"),
    ("unknown study", 'study = "nosuch"', 'method = "hull"', "study"),
    ("huge trials", "", 'method = "hull"', "trials"),
    ("huge k", "", 'method = "exchange"\nk = 99999999999999999999', "k"),
]


def _config(tmp_path, name, top, method):
    text = BASE.format(top=top, method=method)
    if name == "huge trials":
        text = text.replace("trials = 2", "trials = 99999999999999999999999")
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("name,top,method,fragment", CONFIG_CASES, ids=[c[0] for c in CONFIG_CASES])
def test_bad_config_refused_by_check_and_run(name, top, method, fragment, tmp_path, capsys, monkeypatch):
    import hullnav.campaign.trial as trial_mod

    p = _config(tmp_path, name, top, method)
    code, _, err = run(capsys, "campaign", "check", p)
    one_line_2(code, err, fragment)
    called = []
    monkeypatch.setattr(trial_mod, "selection_trial", lambda *a: called.append(a) or [])
    code, _, err = run(capsys, "campaign", "run", p, "--out", tmp_path / "o", "--workers", "1", "--quiet")
    one_line_2(code, err, fragment)
    assert not called
    assert not (tmp_path / "o" / "results.sqlite").exists()


def test_huge_trial_total_refused_quickly(tmp_path, capsys):
    # many grid cells x a large trial count: refused by the total limit before planning
    p = tmp_path / "big.toml"
    p.write_text(
        BASE.format(top="", method='method = "hull"')
        .replace("trials = 2", "trials = 9000000")
        .replace("points = [6]", "points = [6, 7, 8, 9]")
    )
    code, _, err = run(capsys, "campaign", "check", p)
    one_line_2(code, err, "trials")


# ---- results stores: empty, garbage, read-only, locked, deleted ---------------------------------


def _campaign(tmp_path, capsys, trials=3):
    cfg = tmp_path / "s.toml"
    cfg.write_text(SYNTH_TOML.format(trials=trials, sleep=0.0))
    out = tmp_path / "o"
    code, _, err = run(capsys, "campaign", "run", cfg, "--out", out, "--workers", "1", "--quiet", "--no-report")
    assert code == 0, err
    return cfg, out


def _foreign_db(path):
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE t (x)")
    return path.read_bytes()


STORE_CASES = [
    (cmd, content)
    for cmd in (["campaign", "report"], ["campaign", "export"], ["reproduce", "--quick", "--out"])
    for content in (b"", b"garbage" * 300, b"SQLite format 3\x00" + b"\x07" * 5000, "foreign")
    if not (cmd[0] == "reproduce" and content == b"")
]  # an empty file is a new store to a writer


@pytest.mark.parametrize("cmd,content", STORE_CASES)
def test_empty_or_garbage_store(content, cmd, tmp_path, capsys):
    if content == "foreign":
        content = _foreign_db(tmp_path / "f.sqlite")
    d = tmp_path / "d"
    d.mkdir()
    (d / "results.sqlite").write_bytes(content)
    code, _, err = run(capsys, *cmd, d)
    one_line_2(code, err, "results.sqlite")
    assert (d / "results.sqlite").read_bytes() == content  # never overwritten


@pytest.mark.skipif(
    hasattr(os, "geteuid") and os.geteuid() == 0 and sys.platform != "linux", reason="root ignores file modes"
)
def test_resume_read_only_store(tmp_path, capsys):
    cfg, out = _campaign(tmp_path, capsys)
    with sqlite3.connect(out / "results.sqlite") as db:
        before = db.execute("SELECT * FROM results ORDER BY experiment_id, trial, method").fetchall()
    cfg.write_text(SYNTH_TOML.format(trials=3, sleep=0.0))
    # a resume with more trials must write; the store is read-only
    for f in out.iterdir():
        os.chmod(f, stat.S_IRUSR | stat.S_IRGRP)
    os.chmod(out, stat.S_IRUSR | stat.S_IXUSR)
    try:
        if os.access(out / "results.sqlite", os.W_OK):
            pytest.skip("running as root: file modes do not stop writes")
        code, _, err = run(capsys, "campaign", "run", cfg, "--out", out, "--resume", "--workers", "1", "--quiet")
        one_line_2(code, err, "read-only")
    finally:
        os.chmod(out, stat.S_IRWXU)
        for f in out.iterdir():
            os.chmod(f, stat.S_IRUSR | stat.S_IWUSR)
    with sqlite3.connect(out / "results.sqlite") as db:
        assert db.execute("SELECT * FROM results ORDER BY experiment_id, trial, method").fetchall() == before


def test_read_only_store_flag(tmp_path, capsys, monkeypatch):
    """Root ignores file modes, so also simulate a read-only file system: SQLite's own error."""
    from hullnav.campaign import store as store_mod

    cfg, out = _campaign(tmp_path, capsys)
    real = store_mod.sqlite3.connect

    def ro_connect(path, *a, **kw):
        return real(f"file:{path}?mode=ro", *a, uri=True, **kw)

    monkeypatch.setattr(store_mod.sqlite3, "connect", ro_connect)
    code, _, err = run(capsys, "campaign", "run", cfg, "--out", out, "--resume", "--workers", "1", "--quiet")
    one_line_2(code, err, "read-only")


def test_second_writer_refused_at_once(tmp_path, capsys):
    import time

    from hullnav.campaign.store import writer_lock

    cfg, out = _campaign(tmp_path, capsys)
    with sqlite3.connect(out / "results.sqlite") as db:
        before = db.execute("SELECT COUNT(*) FROM results").fetchone()[0]
    with writer_lock(out / "results.sqlite"):
        t0 = time.monotonic()
        code, _, err = run(capsys, "campaign", "run", cfg, "--out", out, "--resume", "--workers", "1", "--quiet")
        assert time.monotonic() - t0 < 1.0
        one_line_2(code, err, "another")
        cfg2 = tmp_path / "s2.toml"
        cfg2.write_text(SYNTH_TOML.format(trials=5, sleep=0.0))
        code, _, err = run(capsys, "campaign", "run", cfg2, "--out", out, "--workers", "1", "--quiet")
        assert code == 2
    with sqlite3.connect(out / "results.sqlite") as db:
        assert db.execute("SELECT COUNT(*) FROM results").fetchone()[0] == before
    # readers are not writers: report and export still work while nobody writes
    code, _, err = run(capsys, "campaign", "export", out)
    assert code == 0, err


def test_two_processes_one_store(tmp_path):
    """Two real `campaign run --out D` started together: one runs, the other is refused with one
    line (never IntegrityError), and the store holds every trial exactly once."""
    import subprocess

    cfg = tmp_path / "s.toml"
    cfg.write_text(SYNTH_TOML.format(trials=20, sleep=0.02))
    out = tmp_path / "o"
    cli = [
        sys.executable,
        "-c",
        "import sys, campaign_trials; from hullnav.cli import main; sys.exit(main())",
        "campaign",
        "run",
        str(cfg),
        "--out",
        str(out),
        "--workers",
        "1",
        "--quiet",
        "--no-report",
    ]
    procs = [subprocess.Popen(cli, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    res = [(p.wait(timeout=120), p.stderr.read()) for p in procs]
    codes = sorted(c for c, _ in res)
    assert codes == [0, 2], res
    err = next(e for c, e in res if c == 2)
    assert "Traceback" not in err and "IntegrityError" not in err and len(err.strip().splitlines()) == 1, err
    with sqlite3.connect(out / "results.sqlite") as db:
        rows = db.execute("SELECT experiment_id, trial, method FROM results").fetchall()
    assert len(rows) == len(set(rows)) == 20


def test_resume_after_store_deleted(tmp_path, capsys):
    cfg, out = _campaign(tmp_path, capsys)
    # a crashed writer leaves its -wal/-shm behind; the main file is then deleted
    db = sqlite3.connect(out / "results.sqlite")
    db.execute("PRAGMA journal_mode=WAL")
    db.execute("PRAGMA wal_autocheckpoint=0")
    db.execute("INSERT INTO meta VALUES ('x', 'y')")
    db.commit()
    assert (out / "results.sqlite-wal").exists()
    os.remove(out / "results.sqlite")
    code, _, err = run(
        capsys, "campaign", "run", cfg, "--out", out, "--resume", "--workers", "1", "--quiet", "--no-report"
    )
    db.close()
    assert code == 0, err
    with sqlite3.connect(out / "results.sqlite") as db2:
        rows = db2.execute("SELECT experiment_id, trial, method FROM results").fetchall()
    assert len(rows) == len(set(rows)) == 3


# ---- memory: bounded (<= 1 GiB peak RSS) on every input that could blow up -----------------------

_MEMORY_CHILD = r"""
import json, math, sys
import numpy as np
import hullnav
from hullnav.cli import main
from hullnav.errors import HullnavError

tmp = sys.argv[1]

def hwm_kib():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1])

def write(name, text):
    with open(f"{tmp}/{name}", "w") as fh:
        fh.write(text)
    return f"{tmp}/{name}"

def toml(name, trials, points="[6]"):
    return write(name, f'name = "m"\ntrials = {trials}\n[methods.m]\nmethod = "hull"\n'
                       f'[[grid]]\npoints = {points}\nmethods = ["m"]\n')

n = 15000
circle = "x,y\n" + "".join(f"{0.5 * math.cos(2 * math.pi * i / n)!r},{0.5 * math.sin(2 * math.pi * i / n)!r}\n"
                           for i in range(n))
CAM = hullnav.Camera.paper()
PTS = np.c_[np.random.default_rng(1).uniform(-1, 1, (12, 2)), np.zeros(12)]
XY = hullnav.project(CAM, hullnav.Pose.from_euler([0.5, 1, 10], [30, 10, 25], degrees=True), PTS).xy
CASES = [
    ("dop /dev/zero", lambda: ["dop", "/dev/zero"], "/dev/zero"),
    ("one row of 21M cells (63 MB)", lambda: ["dop", write("wide.csv", "x,y\n" + "11," * 21_000_000 + "1\n")], "line 2"),
    ("a 200 000-character cell", lambda: ["dop", write("cell.csv", "x,y,z\n" + "1" * 200_000 + ",0,0\n")], "cell"),
    ("1 000 001 rows", lambda: ["dop", write("rows.csv", "x,y\n" + "1,2\n" * 1_000_001)], "rows"),
    ("max-area, 15 000-vertex hull", lambda: ["select", write("circle.csv", circle), "--method", "max-area"], "max-area"),
    ("TOML trials = 1e23", lambda: ["campaign", "check", toml("t1.toml", "99999999999999999999999")], "trials"),
    ("TOML 4 x 9e6 trials (run)", lambda: ["campaign", "run", toml("t2.toml", 9_000_000, "[6, 7, 8, 9]"),
                                           "--out", f"{tmp}/o", "--quiet"], "trials"),
    ("reproduce --trials 1e12", lambda: ["reproduce", "--trials", "1000000000000", "--out", f"{tmp}/r"], "trials"),
    ("reproduce --trials 500000", lambda: ["reproduce", "--trials", "500000", "--out", f"{tmp}/r"], "limit"),
    ("reject_outliers batch=1e7", lambda: lambda: hullnav.reject_outliers(CAM, PTS, XY, batch=10 ** 7), "batch"),
    ("select max-area k=None, 15 000 points", lambda: lambda: hullnav.select(
        CAM, hullnav.Pose.from_euler([0.5, 1, 10], [30, 10, 25], degrees=True),
        np.c_[np.random.default_rng(2).uniform(-1, 1, (15000, 2)), np.zeros(15000)], "max-area"), "max-area"),
]
out = []
for name, make, fragment in CASES:
    arg = make()
    with open("/proc/self/clear_refs", "w") as fh:   # reset the peak RSS to the current RSS
        fh.write("5")
    import contextlib, io
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = arg() if callable(arg) else main(arg)
            msg = err.getvalue()
        except HullnavError as exc:
            code, msg = 2, str(exc)
        except SystemExit as exc:
            code, msg = exc.code, err.getvalue()
    out.append({"case": name, "code": code, "message": msg.strip(), "fragment": fragment, "peak_mib": hwm_kib() / 1024})
print(json.dumps(out))
"""


@pytest.mark.skipif(not os.access("/proc/self/clear_refs", os.W_OK), reason="needs Linux /proc/self/clear_refs")
def test_memory_bounded_on_hostile_inputs(tmp_path):
    """Each input that could allocate without bound (endless or huge files, huge trial counts, a
    quadratic workspace, a huge batch), run in one child process: refused with one line / a
    HullnavError, and the child's peak RSS during the case (VmHWM, reset before each) stays under
    1 GiB.  An address-space limit of 3 GiB keeps a regression from exhausting the machine."""
    import json
    import resource
    import subprocess

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))

    res = subprocess.run(
        [sys.executable, "-c", _MEMORY_CHILD, str(tmp_path)],
        capture_output=True,
        text=True,
        preexec_fn=limit,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr[-4000:]
    rows = json.loads(res.stdout.strip().splitlines()[-1])
    print("\n".join(f"{r['peak_mib']:7.0f} MiB  {r['case']}: {r['message'][:90]}" for r in rows))
    for r in rows:
        assert r["code"] == 2, r
        assert r["fragment"].lower() in r["message"].lower() and "Traceback" not in r["message"], r
        assert "out of memory" not in r["message"], r  # refused by a limit, not by luck
        assert r["peak_mib"] < 1024, r


def test_second_writer_refused_within_1s_while_another_process_writes(tmp_path, capsys):
    """A real `campaign run` process is writing; a second run on the same --out (resume, fresh, and
    `reproduce`) is refused in < 1 s each (measured from the call, not the interpreter's start) with
    one line naming the holder's pid, and the first run completes with every trial exactly once."""
    import subprocess
    import time

    cfg = tmp_path / "s.toml"
    cfg.write_text(SYNTH_TOML.format(trials=40, sleep=0.05))
    out = tmp_path / "o"
    cli = [
        sys.executable,
        "-c",
        "import sys, campaign_trials; from hullnav.cli import main; sys.exit(main())",
        "campaign",
        "run",
        str(cfg),
        "--out",
        str(out),
        "--workers",
        "1",
        "--quiet",
        "--no-report",
    ]
    p = subprocess.Popen(cli, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lock = out / "results.sqlite.lock"
        end = time.monotonic() + 120
        while not (lock.exists() and lock.read_text().strip() == str(p.pid)):
            assert p.poll() is None and time.monotonic() < end, p.stderr.read() if p.poll() is not None else "timeout"
            time.sleep(0.01)
        times = []
        for argv in (
            ["campaign", "run", cfg, "--out", out, "--resume", "--workers", "1", "--quiet"],
            ["campaign", "run", cfg, "--out", out, "--workers", "1", "--quiet"],
            ["reproduce", "--quick", "--out", out],
        ):
            t0 = time.monotonic()
            code, _, err = run(capsys, *argv)
            times.append(time.monotonic() - t0)
            one_line_2(code, err, f"another hullnav run (pid {p.pid})")
        assert p.poll() is None, "the first run ended before the second writers were tried"
        assert max(times) < 1.0, times
        print(f"second writer refused in {', '.join(f'{t * 1e3:.0f}' for t in times)} ms")
        assert p.wait(timeout=120) == 0, p.stderr.read()
    finally:
        p.kill()
    with sqlite3.connect(out / "results.sqlite") as db:
        keys = db.execute("SELECT experiment_id, trial, method FROM results").fetchall()
        status = db.execute("SELECT status FROM runs").fetchall()
    assert len(keys) == len(set(keys)) == 40
    assert status == [("complete",)]
