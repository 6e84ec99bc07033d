"""Campaign engine throughput and the paper study's wall time.

    python benchmarks/bench_campaign.py [--full]

Prints one table: trials/s of the engine on a no-op (synthetic) trial for each executor, relative to
the in-process peer measured in the same run, then the wall time of `hullnav reproduce --quick`
(and of the full study with --full) on 1 and 2 local workers.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hullnav import campaign
from hullnav.campaign import config

# the no-op trial is test-only code: tests/campaign_trials.py (on the path of this process and its workers)
_TESTS = str(Path(__file__).resolve().parents[1] / "tests")
sys.path.insert(0, _TESTS)
os.environ["PYTHONPATH"] = os.pathsep.join([_TESTS, *filter(None, [os.environ.get("PYTHONPATH")])])
import campaign_trials  # noqa: E402,F401  (registers the test-only trial: campaign files may only name registered ones)


def synthetic(trials: int):
    return config.normalise(
        {
            "name": "bench",
            "seed": 1,
            "trials": trials,
            "trial": "campaign_trials:synthetic_trial",
            "methods": {"a": {"method": "x"}, "b": {"method": "y"}},
            "grid": [{"points": [5, 6, 7, 8], "methods": ["a", "b"], "sweep": {"tz": [1.0, 2.0, 3.0, 4.0, 5.0]}}],
        }
    )


def timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true", help="also time the full study (about a minute or more)")
    ap.add_argument("--trials", type=int, default=250)
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="hullnav-bench-")
    cfg = synthetic(args.trials)
    ntr = len(config.expand(cfg)) * args.trials
    rows = []

    def run(tag, **kw):
        d = os.path.join(tmp, tag)
        return timed(lambda: campaign.run(cfg, d, progress="quiet", **kw))

    base = run("inproc", workers=1)
    rows.append(("in-process (peer)", base))
    rows.append(("process pool, 2 workers", run("pool2", workers=2)))
    try:
        import distributed

        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
            rows.append(("dask LocalCluster, 2 procs", run("dask2", scheduler=cl.scheduler_address)))
    except ImportError:
        pass
    print(f"engine on a no-op trial ({ntr} trials x 2 methods; cpu count {os.cpu_count()})")
    print(f"{'executor':32s} {'wall s':>8s} {'trials/s':>10s} {'vs peer':>8s}")
    for name, t in rows:
        print(f"{name:32s} {t:8.2f} {ntr / t:10.0f} {base / t:8.2f}")
    print()
    studies = [("--quick", ["--quick"])] + ([("full", [])] if args.full else [])
    print(f"{'study':10s} {'workers':>7s} {'wall s':>8s}")
    for name, extra in studies:
        for w in (1, 2):
            d = os.path.join(tmp, f"study-{name}-{w}")
            cmd = [
                sys.executable,
                "-c",
                "import sys, campaign_trials; from hullnav.cli import main; sys.exit(main())",
                "reproduce",
                *extra,
                "--out",
                d,
                "--workers",
                str(w),
                "--quiet",
            ]
            t = timed(lambda: subprocess.run(cmd, check=True))
            print(f"{name:10s} {w:7d} {t:8.1f}")
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
