"""Closed-loop V-bar approach inside Basilisk with hullnav's pose sensor and relative-navigation filter.

    pip install ".[basilisk]"
    python examples/basilisk_approach.py --quick                       # 1 run per method, < 1 min
    python examples/basilisk_approach.py --runs 50 --workers 2 --out basilisk-approach

Writes approach.json, table.md and the figures basilisk_{errors,nees,times}.png to --out
(docs/basilisk.md describes the scenario and the figures).  This runs in one process pool without
a store; ``hullnav approach --engine basilisk --runs N`` runs the same approaches as a resumable
campaign (local or on Dask) and writes the Monte Carlo table too (docs/basilisk.md).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace

from hullnav.basilisk import ScenarioConfig, run_approach
from hullnav.basilisk.scenario import DEFAULT_METHODS
from hullnav.report.basilisk import table, write


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="1 run per method (≈ 45 s on 2 shared cores)")
    p.add_argument("--runs", type=int, default=None, help="approaches per method (default 1 quick, 10 otherwise)")
    p.add_argument(
        "--methods",
        default=",".join(DEFAULT_METHODS),
        help="comma-separated, METHOD[:CRITERION][@POINTS]; @predicted selects on the model points "
        "projected at the consensus pose, e.g. hull@predicted (the default: @measured)",
    )
    p.add_argument("--target", choices=("box", "plate"), default="box")
    p.add_argument("--nis-gate", type=float, default=None, help="reject updates above this NIS (e.g. 22.46)")
    p.add_argument("--start-m", type=float, default=50.0, help="initial range on V-bar")
    p.add_argument("--end-m", type=float, default=2.0, help="final range")
    p.add_argument("--approach-s", type=float, default=240.0, help="duration of the approach")
    p.add_argument("--hold-s", type=float, default=20.0, help="time held at the final range")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="basilisk-approach")
    a = p.parse_args(argv)
    runs = a.runs if a.runs is not None else (1 if a.quick else 10)
    cfg = replace(
        ScenarioConfig(),
        target=a.target,
        seed=a.seed,
        nis_gate=a.nis_gate,
        start_m=a.start_m,
        end_m=a.end_m,
        approach_s=a.approach_s,
        hold_s=a.hold_s,
    )
    t0 = time.perf_counter()
    res = run_approach(
        cfg,
        [m for m in a.methods.split(",") if m],
        runs=runs,
        workers=a.workers,
        progress=lambda s: print(s, file=sys.stderr),
    )
    files = write(res, a.out)
    print(table(res))
    print(
        f"\n{runs} run(s) x {len(res['methods'])} methods in {time.perf_counter() - t0:.1f} s; wrote {files['json']}, "
        f"{files['table']}, " + ", ".join(str(f) for f in files["figures"])
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
