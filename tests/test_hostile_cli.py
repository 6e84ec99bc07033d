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


# ---- every number of every command, checked at parse time (issue #22) ----------------------------
# Each case: exit 2, one line on stderr naming the option, no traceback, nothing written to --out, and
# nothing run (the engines below are replaced by a trap).  "{pts}" is POINTS.csv, "{out}" the --out
# folder, "{cam}" a camera file, "{toml:NAME}" a campaign file from TOMLS.

TOMLS = {
    "good": GOOD_TOML,
    "nul": GOOD_TOML.replace("[[grid]]", '[[grid]]\nname = "a\\u0000b"'),
    "esc": GOOD_TOML.replace("[[grid]]", '[[grid]]\nname = "a\\u001b[2Jb"'),
    "newline": GOOD_TOML.replace("[[grid]]", '[[grid]]\nname = "a\\nb"'),
    "slash": GOOD_TOML.replace("[[grid]]", '[[grid]]\nname = "../../x"'),
    "name-nul": GOOD_TOML.replace('name = "h"', 'name = "h\\u0000"'),
    "bf-1e300": GOOD_TOML.replace('method = "hull"', 'method = "brute-force"\ntime_limit = 1e300\nk = 6'),
    "bf-size": GOOD_TOML.replace('method = "hull"', 'method = "brute-force"\nk = 20').replace("[6]", "[40]"),
    "maxarea-100k": GOOD_TOML.replace('method = "hull"', 'method = "max-area"').replace("[6]", "[100000]"),
}

S = ["--frames", "3", "--trials", "1", "--points", "10", "--quiet"]  # a small kinematic approach
B = ["--engine", "basilisk", "--quick", "--quiet"]  # the Basilisk approach
V = ["--trials", "2", "--sweep-trials", "1", "--quiet", "--workers", "1"]  # a small validation


def _camera_file(tmp_path):
    p = tmp_path / "cam.json"
    p.write_text(
        '{"camera_matrix": [[500, 0, 320], [0, 500, 240], [0, 0, 1]], "distortion_coefficients": [0, 0, 0, 0, 0], '
        '"image_width": 640, "image_height": 480}'
    )
    return p


def _dop_select(option, value, fragment=None):
    return [(c, [c, "{pts}", option, value], fragment or option) for c in ("dop", "select")]


NUMBER_CASES = [
    # dop / select: the camera, the pose, the noise (values the engine refused without naming the option, or took)
    *_dop_select("--sigma-px", "1e300"),
    *_dop_select("--sigma-px", "1e-300"),
    *_dop_select("--sigma-px", "nan"),
    *_dop_select("--sigma-px", "-inf"),
    *_dop_select("--focal-mm", "1e300"),
    *_dop_select("--focal-mm", "1e-300"),
    *_dop_select("--focal-mm", "inf"),
    *_dop_select("--pixel-um", "1e300"),
    *_dop_select("--pixel-um", "1e-300"),
    *_dop_select("--width", "2147483647"),
    *_dop_select("--height", "2147483647"),
    *_dop_select("--width", "0"),
    *_dop_select("--position", "0,0,1e300"),
    *_dop_select("--position", "1e300,0,10"),
    *_dop_select("--position", "0,0,nan"),
    *_dop_select("--position", "0,0"),
    *_dop_select("--position", "0,0,-10", "--position"),  # every point behind the camera
    *_dop_select("--attitude-deg", "1e300,0,0"),
    *_dop_select("--attitude-deg", "0,inf,0"),
    *_dop_select("--pixels", "opencv"),  # accepted and ignored before: no command here reads image coordinates
    *_dop_select("--pixels", "centered"),
    ("dop", ["dop", "{pts}", "--camera", "{cam}", "--focal-mm", "5"], "--focal-mm"),  # ignored with --camera
    ("select", ["select", "{pts}", "--camera", "{cam}", "--width", "640"], "--width"),
    # select's own options
    ("select", ["select", "{pts}", "--k", "2147483647"], "--k"),
    ("select", ["select", "{pts}", "--k", "0"], "--k"),
    ("select", ["select", "{pts}", "--k", "9"], "--k"),  # 8 visible points: the engine's message named no option
    ("select", ["select", "{pts}", "--method", "exchange", "--time-limit", "1e300"], "--time-limit"),
    ("select", ["select", "{pts}", "--method", "exchange", "--time-limit", "1e-300"], "--time-limit"),
    ("select", ["select", "{pts}", "--method", "exchange", "--time-limit", "nan"], "--time-limit"),
    ("select", ["select", "{pts}", "--method", "hull", "--time-limit", "1"], "--time-limit"),  # hull does not search
    ("select", ["select", "{pts}", "--method", "hull", "--seed", "3"], "--seed"),  # only random reads a seed
    ("select", ["select", "{pts}", "--method", "random", "--k", "4", "--seed", "1e3"], "--seed"),
    ("select", ["select", "{pts}", "--plot", "{out}/x.txt"], "--plot"),  # no such image format
    ("select", ["select", "{pts}", "--plot", "{out}/no/such/x.png"], "--plot"),
    ("select", ["select", "{pts}", "--plot", "{out}"], "--plot"),  # a folder
    # validate
    ("validate", ["validate", *V, "--out", "{out}", "--position", "0,0,-10"], "--position"),  # behind the camera
    ("validate", ["validate", *V, "--out", "{out}", "--position", "0,0,0"], "--position"),
    ("validate", ["validate", *V, "--out", "{out}", "--position", "0,0,1e-300"], "--position"),  # ran, all failed
    ("validate", ["validate", *V, "--out", "{out}", "--position", "0,0,0.8"], "--position"),  # inside the target
    ("validate", ["validate", *V, "--out", "{out}", "--position", "0,0,1e300"], "--position"),
    ("validate", ["validate", *V, "--out", "{out}", "--attitude-deg", "1e300,0,0"], "--attitude-deg"),
    ("validate", ["validate", *V, "--out", "{out}", "--points", "2147483647"], "--points"),
    ("validate", ["validate", *V, "--out", "{out}", "--points", "3"], "--points"),
    ("validate", ["validate", *V, "--out", "{out}", "--trials", "2147483647"], "--trials"),
    ("validate", ["validate", *V, "--out", "{out}", "--sweep-trials", "2147483647"], "--sweep-trials"),
    ("validate", ["validate", "--trials", "9000000", "--sweep-trials", "9000000", "--out", "{out}"], "--trials"),
    ("validate", ["validate", *V, "--out", "{out}", "--seed", "-1"], "--seed"),
    ("validate", ["validate", *V, "--out", "{out}", "--sigma-px", "1e300"], "--sigma-px"),
    ("validate", ["validate", *V, "--out", "{out}", "--commit-seconds", "1e300"], "--commit-seconds"),
    ("validate", ["validate", *V, "--out", "{out}", "--commit-seconds", "1e-300"], "--commit-seconds"),
    ("validate", ["validate", *V, "--out", "{out}", "--commit-seconds", "nan"], "--commit-seconds"),
    ("validate", ["validate", *V, "--out", "{out}", "--workers", "0"], "--workers"),
    ("validate", ["validate", *V, "--out", "{out}", "--workers", "99999999999999999999"], "--workers"),
    (
        "validate",
        ["validate", *V, "--out", "{out}", "--scenario", "fig8", "--position", "1,1,5", "--attitude-deg", "1,1,1"],
        "--scenario",
    ),
    # demo
    ("demo", ["demo", "--out", "{out}", "--k", "2147483647"], "--k"),
    ("demo", ["demo", "--out", "{out}", "--k", "3"], "--k"),
    ("demo", ["demo", "--out", "{out}", "--seed", "-1"], "--seed"),
    ("demo", ["demo", "--out", "{out}", "--plate-m", "1e300"], "--plate-m"),
    ("demo", ["demo", "--out", "{out}", "--plate-m", "1e-300"], "--plate-m"),
    ("demo", ["demo", "--out", "{out}", "--threshold-px", "1e300"], "--threshold-px"),
    ("demo", ["demo", "--out", "{out}", "--threshold-px", "nan"], "--threshold-px"),
    ("demo", ["demo", "--out", "{out}", "--position", "0,0,1e300"], "--position"),
    ("demo", ["demo", "--out", "{out}", "--position", "0,0,-1"], "--position"),
    ("demo", ["demo", "--out", "{out}", "--position", "0,0,1e-300"], "--position"),  # named no option before
    ("demo", ["demo", "--out", "{out}", "--position", "0,0,0.5"], "--position"),  # the 1 m plate's corners behind
    ("demo", ["demo", "--out", "{out}", "--attitude-deg", "1e300,0,0"], "--attitude-deg"),
    # approach, kinematic engine
    ("approach", ["approach", "--out", "{out}", *S, "--seed", "-1"], "--seed"),
    ("approach", ["approach", "--out", "{out}", *S, "--depth", "inf"], "--depth"),
    ("approach", ["approach", "--out", "{out}", *S, "--depth", "nan"], "--depth"),
    ("approach", ["approach", "--out", "{out}", *S, "--depth", "1e300"], "--depth"),
    ("approach", ["approach", "--out", "{out}", *S, "--depth", "-1"], "--depth"),
    ("approach", ["approach", "--out", "{out}", *S, "--target-size", "1e300"], "--target-size"),
    ("approach", ["approach", "--out", "{out}", *S, "--target-size", "1e-300"], "--target-size"),
    ("approach", ["approach", "--out", "{out}", *S, "--sigma-px", "1e300"], "--sigma-px"),
    ("approach", ["approach", "--out", "{out}", *S, "--end", "1e-300"], "--end"),
    ("approach", ["approach", "--out", "{out}", *S, "--end", "1"], "--end"),  # the 2 m target reaches the camera
    ("approach", ["approach", "--out", "{out}", *S, "--start", "1e300"], "--start"),
    ("approach", ["approach", "--out", "{out}", *S, "--start", "1000"], "--start"),  # the target spans 0.9 px
    ("approach", ["approach", "--out", "{out}", *S, "--start", "2", "--end", "3"], "--start"),
    ("approach", ["approach", "--out", "{out}", "--quiet", "--frames", "2147483647"], "--frames"),
    ("approach", ["approach", "--out", "{out}", "--quiet", "--frames", "1"], "--frames"),
    ("approach", ["approach", "--out", "{out}", "--quiet", "--points", "2147483647"], "--points"),
    ("approach", ["approach", "--out", "{out}", "--quiet", "--trials", "2147483647"], "--trials"),
    ("approach", ["approach", "--out", "{out}", "--quiet", "--frames", "100000", "--trials", "1000"], "--frames"),
    ("approach", ["approach", "--out", "{out}", *S, "--outliers", "nan"], "--outliers"),
    ("approach", ["approach", "--out", "{out}", *S, "--outliers", "0.6"], "--outliers"),
    ("approach", ["approach", "--out", "{out}", *S, "--frame-hz", "2"], "--frame-hz"),  # a Basilisk option
    ("approach", ["approach", "--out", "{out}", *S, "--runs", "2"], "--runs"),
    ("approach", ["approach", "--out", "{out}", *S, "--workers", "4"], "--workers"),
    ("approach", ["approach", "--out", "{out}", *S, "--quick"], "--quick"),
    # approach, Basilisk engine (refused at parse time or before Basilisk is imported)
    ("approach", ["approach", *B, "--out", "{out}", "--frame-hz", "1e6"], "--frame-hz"),
    ("approach", ["approach", *B, "--out", "{out}", "--frame-hz", "1e-300"], "--frame-hz"),
    ("approach", ["approach", *B, "--out", "{out}", "--frame-hz", "99"], "--frame-hz"),  # 25 740 frames a run
    ("approach", ["approach", *B, "--out", "{out}", "--frame-hz", "0.001"], "--frame-hz"),  # 0.26 frames a run
    ("approach", ["approach", *B, "--out", "{out}", "--start", "2"], "--start"),  # not beyond --end
    ("approach", ["approach", *B, "--out", "{out}", "--hold-s", "inf"], "--hold-s"),
    ("approach", ["approach", *B, "--out", "{out}", "--hold-s", "nan"], "--hold-s"),
    ("approach", ["approach", *B, "--out", "{out}", "--hold-s", "-1"], "--hold-s"),
    ("approach", ["approach", *B, "--out", "{out}", "--approach-s", "1e300"], "--approach-s"),
    ("approach", ["approach", *B, "--out", "{out}", "--runs", "2147483647"], "--runs"),
    ("approach", ["approach", *B, "--out", "{out}", "--seed", "-1"], "--seed"),
    ("approach", ["approach", *B, "--out", "{out}", "--end", "1e-300"], "--end"),
    ("approach", ["approach", *B, "--out", "{out}", "--frames", "10"], "--frames"),  # a kinematic option
    ("approach", ["approach", *B, "--out", "{out}", "--sigma-px", "2"], "--sigma-px"),
    ("approach", ["approach", *B, "--out", "{out}", "--init", "cold"], "--init"),
    # reproduce
    (
        "reproduce",
        ["reproduce", "--quick", "--quiet", "--out", "{out}", "--commit-seconds", "1e300"],
        "--commit-seconds",
    ),
    ("reproduce", ["reproduce", "--quick", "--quiet", "--out", "{out}", "--commit-seconds", "inf"], "--commit-seconds"),
    ("reproduce", ["reproduce", "--quick", "--quiet", "--out", "{out}", "--trials", "2147483647"], "--trials"),
    ("reproduce", ["reproduce", "--quick", "--quiet", "--out", "{out}", "--seed", str(2**63)], "--seed"),
    ("reproduce", ["reproduce", "--quick", "--quiet", "--out", "{out}", "--workers", "-3"], "--workers"),
    # campaign run: numbers and names
    ("campaign", ["campaign", "run", "{toml:good}", "--out", "{out}", "--commit-seconds", "inf"], "--commit-seconds"),
    ("campaign", ["campaign", "run", "{toml:good}", "--out", "{out}", "--commit-seconds", "0"], "--commit-seconds"),
    ("campaign", ["campaign", "run", "{toml:good}", "--out", "{out}", "--workers", "1e3"], "--workers"),
]
# campaign files that `campaign run` refused (or died on, or never finished) and `campaign check` accepted:
# now refused by both, before any trial, naming the key
CHECK_AND_RUN = [
    ("nul", "grid[0].name"),  # a traceback in the report (embedded null byte) before
    ("esc", "grid[0].name"),
    ("newline", "grid[0].name"),
    ("slash", "grid[0].name"),
    ("name-nul", "name"),
    ("bf-1e300", "time_limit"),  # never finished before
    ("bf-size", "max_subsets"),  # every trial an error row before
    ("maxarea-100k", "max-area"),  # every trial an error row before
]
NUMBER_CASES += [
    (f"campaign {a}", ["campaign", a, "{toml:" + name + "}"] + (["--out", "{out}", "--quiet"] if a == "run" else []), f)
    for name, f in CHECK_AND_RUN
    for a in ("check", "run")
]


@pytest.fixture
def trap(monkeypatch):
    """Replace what would run (selection, the studies, the campaign engine) by a recorder."""
    import hullnav.campaign as campaign_pkg
    import hullnav.campaign.runner as runner_mod
    import hullnav.core.select as select_mod
    import hullnav.studies.approach as approach_mod
    import hullnav.studies.demo as demo_mod

    called = []

    def rec(name):
        def f(*a, **kw):
            called.append(name)
            raise AssertionError(f"{name} ran")

        return f

    monkeypatch.setattr(select_mod, "select", rec("select"))
    monkeypatch.setattr(campaign_pkg, "run", rec("campaign.run"))
    monkeypatch.setattr(runner_mod, "run", rec("campaign.runner.run"))
    monkeypatch.setattr(approach_mod, "run_approach", rec("run_approach"))
    monkeypatch.setattr(demo_mod, "run_demo", rec("run_demo"))
    return called


def _fill(argv, tmp_path, pts):
    out = []
    for a in argv:
        if a.startswith("{toml:"):
            name = a[6:-1]
            p = tmp_path / f"{name}.toml"
            p.write_text(TOMLS[name])
            a = str(p)
        out.append(a.format(pts=pts, out=tmp_path / "o", cam=tmp_path / "cam.json"))
    return out


@pytest.mark.parametrize("cmd,argv,fragment", NUMBER_CASES, ids=[" ".join(c[1][:1] + c[1][-2:]) for c in NUMBER_CASES])
def test_every_number_refused_at_once(cmd, argv, fragment, pts, tmp_path, capsys, trap):
    _camera_file(tmp_path)
    o = tmp_path / "o"
    o.mkdir()  # an empty --out (and a folder for `--plot {out}`): still empty afterwards
    code, out, err = run(capsys, *_fill(argv, tmp_path, pts))
    one_line_2(code, err, fragment)
    assert not trap, f"ran {trap} before refusing"
    assert not any(o.iterdir()), f"wrote into --out: {sorted(o.iterdir())}"


# ---- --workers: capped at what the work can use ---------------------------------------------------


def _descendants(pid: int) -> set[int]:
    kids: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
            kids.setdefault(ppid, []).append(int(d))
    out, todo = set(), [pid]
    while todo:
        for c in kids.get(todo.pop(), []):
            if c not in out:
                out.add(c)
                todo.append(c)
    return out


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs Linux /proc")
def test_workers_1000_on_24_trials(tmp_path):
    """`--workers 1000` on 24 trials started 27 processes (908 MiB); now at most
    min(1000, 24, worker_limit()) workers (worker_limit: twice the usable cores) plus the
    multiprocessing helper, and every trial is stored once."""
    import subprocess
    import time

    from hullnav.cli.common import worker_limit

    cfg = tmp_path / "s.toml"
    cfg.write_text(SYNTH_TOML.format(trials=24, sleep=0.05))
    out = tmp_path / "o"
    cli = [sys.executable, "-c", "import sys, campaign_trials; from hullnav.cli import main; sys.exit(main())"]
    args = ["campaign", "run", str(cfg), "--out", str(out), "--workers", "1000", "--quiet", "--no-report"]
    p = subprocess.Popen(cli + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    peak = 0
    while p.poll() is None:
        peak = max(peak, len(_descendants(p.pid)))
        time.sleep(0.01)
    assert p.returncode == 0, p.stderr.read()
    cap = min(24, worker_limit())
    print(f"--workers 1000 on 24 trials: at most {peak} child processes (cap {cap})")
    assert 1 <= peak <= cap + 2  # the workers, the resource tracker / fork server
    with sqlite3.connect(out / "results.sqlite") as db:
        assert db.execute("SELECT COUNT(DISTINCT trial) FROM results").fetchone()[0] == 24


@pytest.mark.parametrize(
    "argv,trials",
    [
        (["campaign", "run", "{toml:good}", "--out", "{out}", "--workers", "2147483647", "--quiet"], 2),
        (["campaign", "run", "{toml:good}", "--out", "{out}", "--quiet"], 2),  # the default is capped too
        (["reproduce", "--quick", "--out", "{out}", "--workers", "2147483647", "--quiet"], None),
        (["validate", "--trials", "1", "--sweep-trials", "1", "--out", "{out}", "--workers", "1000", "--quiet"], None),
    ],
)
def test_workers_capped(argv, trials, pts, tmp_path, capsys, monkeypatch):
    """What the command passes to the campaign engine: min(--workers, trials, worker_limit())."""
    import hullnav.campaign as campaign_pkg
    from hullnav.campaign.executors import default_workers
    from hullnav.cli.common import worker_limit

    seen = {}

    def fake_run(cfg, out, **kw):
        from hullnav.campaign.config import expand

        seen["workers"], seen["trials"] = kw["workers"], sum(e.trials for e in expand(cfg))
        raise KeyboardInterrupt  # every command stops there: "interrupted", status 130

    monkeypatch.setattr(campaign_pkg, "run", fake_run)
    code, _, err = run(capsys, *_fill(argv, tmp_path, pts))
    assert code == 130, err
    asked = int(argv[argv.index("--workers") + 1]) if "--workers" in argv else default_workers()
    assert seen["workers"] == min(asked, seen["trials"], worker_limit())
    if trials is not None:
        assert seen["trials"] == trials


# ---- --plot writes exactly the file it reports ------------------------------------------------------


@pytest.mark.parametrize(
    "name,magic", [("noext", b"\x89PNG"), ("fig.png", b"\x89PNG"), ("fig.PDF", b"%PDF"), ("fig.svg", b"<?xml")]
)
def test_plot_writes_exactly_the_file_it_reports(name, magic, pts, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    target = tmp_path / "plots" / name
    target.parent.mkdir()
    code, out, err = run(capsys, "select", pts, "--plot", target, "--json")
    assert code == 0, err
    import json

    assert json.loads(out)["plot"] == str(target)
    assert sorted(p.name for p in target.parent.iterdir()) == [name]  # noext: no noext.png beside it
    assert target.read_bytes()[:5].startswith(magic)


# ---- figures on degenerate data: drawn, never a traceback -------------------------------------------


def _degenerate(value):
    m = ["hull", "exchange"]
    stat = {
        k: value
        for k in (
            "rms_position_m",
            "predicted_position_m",
            "rms_attitude_rad",
            "predicted_attitude_rad",
            "position_ratio",
            "attitude_ratio",
            "mean_k",
        )
    }
    stat.update(axis_std=[value] * 6, axis_predicted=[value] * 6, outliers=0)
    validation = {
        "methods": m,
        "scenario": {"sigma_px": 0.5},
        "main": {"truth": {x: stat for x in m}, "cold": {x: stat for x in m}},
        "noise_sweep": {"0.5": {x: stat for x in m}, "2.0": {x: stat for x in m}},
        "range_sweep": {"5.0": {x: stat for x in m}, "10.0": {x: stat for x in m}},
        "depth_sweep": {"0.0": {x: stat for x in m}, "0.5": {x: stat for x in m}},
        "timing": {"estimator_median_seconds": {"truth": {x: value for x in m}, "cold": {x: value for x in m}}},
    }
    per = {k: [value] * 3 for k in stat if k not in ("axis_std", "axis_predicted", "outliers")}
    per.update(estimate_seconds=[value] * 3, method_seconds=[value] * 3, k=[value] * 3)
    approach = {
        "range_m": [20.0, 6.3, 2.0],
        "methods": m,
        "config": {"sigma_px": 0.5, "outlier_fraction": 0.15, "trials": 1, "init": "consensus", "n_points": 10},
        "per_method": {x: per for x in m},
    }
    return validation, approach


@pytest.mark.parametrize("value", [float("nan"), 0.0], ids=["nan", "zero"])
def test_figures_on_degenerate_data(value, tmp_path):
    """Every trial failed (NaN), or every error is 0: a log axis with no positive value made
    matplotlib raise ("Data has no positive values") after the whole run (`validate --position
    0,0,-10`, `approach --depth 1e300`); such an axis is now drawn linear."""
    pytest.importorskip("matplotlib")
    from hullnav.report.pipeline import approach_figures
    from hullnav.report.validation import figures

    validation, approach = _degenerate(value)
    assert len(figures(validation, tmp_path / "v")) == 6
    assert len(approach_figures(approach, tmp_path / "a")) == 2
    assert all(p.stat().st_size > 1000 for p in (tmp_path / "v").iterdir())


def test_basilisk_constants_agree_with_the_scenario():
    """The CLI checks --frame-hz before importing Basilisk, with copies of ScenarioConfig's figures."""
    pytest.importorskip("Basilisk")
    from hullnav.basilisk.scenario import ScenarioConfig
    from hullnav.cli.approach import BASILISK_DEFAULTS, FRAME_HZ_MAX

    assert FRAME_HZ_MAX == pytest.approx(1.0 / ScenarioConfig.frame_budget_s)
    c = ScenarioConfig()
    assert {k: getattr(c, k) for k in BASILISK_DEFAULTS} == BASILISK_DEFAULTS
