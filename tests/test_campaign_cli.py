"""``hullnav campaign`` / ``hullnav reproduce`` CLIs: exit codes, kill -9 and resume."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from hullnav.campaign.store import COLUMNS, Store
from hullnav.cli import main

CLI = [sys.executable, "-c", "import sys, campaign_trials; from hullnav.cli import main; sys.exit(main())"]

TOML = """
name = "kill-test"
seed = 9
trials = {trials}
trial = "campaign_trials:synthetic_trial"

[methods.a]
method = "x"
options = {{ sleep = {sleep} }}

[methods.b]
method = "y"
options = {{ fail_every = 7 }}

[[grid]]
name = "g"
points = [5, 6]
methods = ["a", "b"]
sweep = {{ tz = [4.0, 8.0] }}
"""


def write_cfg(tmp_path, trials=10, sleep=0.0, name="c.toml"):
    p = tmp_path / name
    p.write_text(TOML.format(trials=trials, sleep=sleep))
    return p


def seconds_free(rows):
    i = 3 + COLUMNS.index("seconds")
    return [r[:i] + r[i + 1 :] for r in rows]


def test_campaign_run_report_export(tmp_path, capsys):
    cfg = write_cfg(tmp_path)
    out = tmp_path / "o"
    assert main(["campaign", "run", str(cfg), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    for f in ("results.sqlite", "report.md", "summary.json", "grid-g.png"):
        assert (out / f).exists(), f
    assert main(["campaign", "report", str(out), "--out", str(tmp_path / "rep")]) == 0
    assert (tmp_path / "rep" / "report.md").exists()
    assert main(["campaign", "export", str(out), "--format", "csv"]) == 0
    assert (out / "results.csv").read_text().count("\n") == 1 + 4 * 10 * 2
    assert main(["campaign", "check", str(cfg)]) == 0
    assert "4 experiments x 10 trials" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["campaign", "run", "nope.toml"], "no such file"),
        (["campaign", "report", "."], "no campaign here"),
        (["campaign", "export", "."], "no campaign here"),
    ],
)
def test_cli_user_errors_exit_2(argv, msg, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert msg in err and len(err.strip().splitlines()) == 1


def test_invalid_config_exit_2_names_key(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text('trials = 3\n[methods.a]\ncriterion = "volume"\n[[grid]]\npoints=[5]\nmethods=["a"]\n')
    assert main(["campaign", "run", str(p), "--out", str(tmp_path / "o")]) == 2
    assert "methods.a.criterion" in capsys.readouterr().err
    assert main(["campaign", "check", str(p)]) == 2


def test_argparse_errors_exit_2(capsys):
    for argv in (
        ["reproduce", "--trials", "0"],
        ["campaign", "run", "x.toml", "--workers", "0"],
        ["reproduce", "--workers", "2", "--scheduler", "tcp://x:1"],
    ):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2


def test_rerun_without_resume_and_changed_config(tmp_path, capsys):
    cfg = write_cfg(tmp_path)
    out = str(tmp_path / "o")
    assert main(["campaign", "run", str(cfg), "--out", out, "--workers", "1", "--quiet", "--no-report"]) == 0
    assert main(["campaign", "run", str(cfg), "--out", out, "--workers", "1", "--quiet"]) == 2
    assert "--resume" in capsys.readouterr().err
    other = write_cfg(tmp_path, trials=11, name="d.toml")
    assert main(["campaign", "run", str(other), "--out", out, "--resume", "--quiet"]) == 2
    assert "differs in: trials" in capsys.readouterr().err
    assert main(["campaign", "run", str(cfg), "--out", out, "--resume", "--quiet"]) == 0


def test_kill_9_then_resume(tmp_path):
    """kill -9 a running campaign (and its workers), resume: identical rows, none lost or duplicated."""
    cfg = write_cfg(tmp_path, trials=40, sleep=0.03)
    ref = tmp_path / "ref"  # the same numbers without the sleep (sleep only slows the trial down)
    fast = write_cfg(tmp_path, trials=40, sleep=0.0, name="fast.toml")
    assert main(["campaign", "run", str(fast), "--out", str(ref), "--workers", "1", "--quiet", "--no-report"]) == 0
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        CLI
        + [
            "campaign",
            "run",
            str(cfg),
            "--out",
            str(out),
            "--workers",
            "2",
            "--commit-seconds",
            "0.2",
            "--no-report",
            "--progress",
            "lines",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    db = out / "results.sqlite"
    total = 4 * 40 * 2
    n = 0
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if db.exists():
                try:
                    con = sqlite3.connect(db, timeout=1)
                    n = con.execute("SELECT COUNT(*) FROM results").fetchone()[0]
                    con.close()
                except sqlite3.OperationalError:
                    n = 0
                if n > 0:
                    break
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the campaign process and its workers
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert 0 < n < total, "the campaign should have been killed part-way"
    with Store(out, create=False) as st:
        part = st.rows()
    # only whole trials were committed
    per = {}
    for r in part:
        per.setdefault((r[0], r[1]), set()).add(r[2])
    assert all(v == {"a", "b"} for v in per.values())
    r = subprocess.run(
        CLI + ["campaign", "run", str(cfg), "--out", str(out), "--resume", "--workers", "2", "--quiet", "--no-report"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    with Store(out, create=False) as st, Store(ref, create=False) as st_ref:
        got, want = st.rows(), st_ref.rows()
        runs = st.runs()
    assert len(got) == total and len({(x[0], x[1], x[2]) for x in got}) == total
    assert seconds_free(got) == seconds_free(want)
    assert runs[0]["status"] == "running" and runs[-1]["status"] == "complete"  # the killed run never finished
