"""``hullnav approach``: an approach from 20 m to 2 m; pose error and estimator time per selection method."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .common import CliError, positive_float, positive_int


def add_parser(sub) -> None:
    from ..studies.approach import DEFAULT_METHODS, ApproachConfig

    c = ApproachConfig()
    p = sub.add_parser(
        "approach",
        help="approach sequence: pose error and estimator time vs range per method",
        description="A chaser approaches the target from --start to --end metres while the target "
        "rotates slowly. Each frame: project the features, add noise and mismatches, reject "
        "outliers, select with each method, estimate the pose. Writes approach_error.png, "
        "approach_time.png and summary.json.",
    )
    p.add_argument("--out", default="out/approach", help="output folder (out/approach)")
    p.add_argument("--start", type=positive_float, default=None, help="initial range, m (20; basilisk: 50)")
    p.add_argument("--end", type=positive_float, default=None, help="final range, m (2)")
    p.add_argument("--frames", type=positive_int, default=c.frames, help="frames, geometrically spaced in range (40)")
    p.add_argument("--points", type=positive_int, default=c.n_points, help="feature points on the target (60)")
    p.add_argument("--target-size", type=positive_float, default=c.target_size, help="side of the square target, m (2)")
    p.add_argument("--depth", type=float, default=c.depth, help="target extent along its z axis, m (0: planar)")
    p.add_argument("--sigma-px", type=positive_float, default=c.sigma_px, help="image noise, px (0.5)")
    p.add_argument("--outliers", type=float, default=c.outlier_fraction, help="fraction of mismatches (0.15)")
    p.add_argument("--trials", type=positive_int, default=c.trials, help="noise draws per frame (5)")
    p.add_argument(
        "--init",
        choices=("consensus", "cold", "tracking"),
        default=c.init,
        help="estimator start: the RANSAC pose, the core's DLT (cold) or the previous frame (consensus)",
    )
    p.add_argument(
        "--methods",
        default=None,
        help=f"comma-separated selection methods (kinematic: {','.join(DEFAULT_METHODS)}; basilisk: "
        "all,hull,hull@predicted,exchange:gdop,optimal:gdop,random)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quiet", action="store_true")
    p.add_argument(
        "--engine",
        choices=("kinematic", "basilisk"),
        default="kinematic",
        help="kinematic (default, light): hand-written motion, one pose per frame; basilisk: the closed "
        "loop inside a Basilisk simulation with the relative-navigation filter (pip install "
        "'hullnav[basilisk]'; docs/basilisk.md)",
    )
    b = p.add_argument_group("basilisk engine (a Monte Carlo campaign: resumable, local or on Dask)")
    b.add_argument("--quick", action="store_true", help="one approach per method (about 1 minute)")
    b.add_argument("--runs", type=positive_int, default=None, help="approaches per method (1 quick, else 10)")
    b.add_argument("--frame-hz", type=positive_float, default=None, help="camera frame rate, Hz (1)")
    b.add_argument("--approach-s", type=positive_float, default=None, help="duration of the approach, s (240)")
    b.add_argument("--hold-s", type=float, default=None, help="time held at the final range, s (20)")
    b.add_argument(
        "--reproducible",
        action="store_true",
        help="the 10 ms frame budget is only accounted, not the time limit of the searches (exchange, "
        "optimal): the numbers then do not depend on the machine's load",
    )
    x = b.add_mutually_exclusive_group()
    x.add_argument("--workers", type=positive_int, default=1, help="local worker processes (1: this process)")
    x.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster, e.g. tcp://host:8786")
    b.add_argument(
        "--resume",
        action="store_true",
        help="continue the campaign stored in --out (only the missing runs; refused if the set-up differs)",
    )
    p.set_defaults(func=run)


def run_basilisk(args) -> int:
    from ..basilisk import available

    if not available():
        raise CliError("--engine basilisk needs Basilisk: pip install 'hullnav[basilisk]'")
    from dataclasses import replace

    from ..basilisk import ScenarioConfig
    from ..basilisk.montecarlo import run_campaign
    from ..basilisk.scenario import DEFAULT_METHODS as BSK_METHODS
    from ..campaign.store import StoreError
    from ..core.errors import HullnavError
    from ..report.basilisk import mc_table, table, write

    methods = BSK_METHODS if args.methods is None else [m.strip() for m in args.methods.split(",") if m.strip()]
    if not methods:
        raise CliError("--methods: no method given")
    if len(set(methods)) != len(methods):
        raise CliError("--methods: a method is listed twice")
    if args.hold_s is not None and args.hold_s < 0:
        raise CliError(f"--hold-s must be >= 0, got {args.hold_s}")
    runs = args.runs if args.runs is not None else (1 if args.quick else 10)
    base = ScenarioConfig()
    pick = lambda v, d: d if v is None else v  # noqa: E731
    scen = replace(
        base,
        start_m=pick(args.start, base.start_m),
        end_m=pick(args.end, base.end_m),
        frame_hz=pick(args.frame_hz, base.frame_hz),
        approach_s=pick(args.approach_s, base.approach_s),
        hold_s=pick(args.hold_s, base.hold_s),
        budget_limits_search=not args.reproducible,
    )
    if not scen.start_m > scen.end_m:
        raise CliError(f"--start ({scen.start_m:g} m) must be beyond --end ({scen.end_m:g} m)")
    try:
        res = run_campaign(
            args.out,
            scen,
            list(methods),
            runs=runs,
            seed=args.seed,
            resume=args.resume,
            workers=args.workers,
            scheduler=args.scheduler,
            progress="quiet" if args.quiet else None,
        )
    except KeyboardInterrupt:
        print(
            f"hullnav approach: interrupted; the finished runs are stored in {args.out}; continue with the same "
            "command and --resume",
            file=sys.stderr,
        )
        return 130
    except (StoreError, HullnavError) as exc:
        raise CliError(str(exc)) from None
    if not res["runs"]:
        raise CliError(f"no run finished for every method (failed rows: {res['failed']})")
    files = write(res, args.out)
    if not args.quiet:
        print(table(res))
        print()
        print(mc_table(res))
        print(
            f"wrote {files['json']}, {files['table']} and {len(files['figures'])} figures; the runs are in "
            f"{Path(args.out) / 'results.sqlite'}"
        )
    return 0


def run(args) -> int:
    if args.engine == "basilisk":
        return run_basilisk(args)
    from ..studies.approach import DEFAULT_METHODS, ApproachConfig, run_approach

    if args.methods is None:
        args.methods = ",".join(DEFAULT_METHODS)
    c = ApproachConfig()
    args.start = c.start_m if args.start is None else args.start
    args.end = c.end_m if args.end is None else args.end
    if args.points < 6:
        raise CliError("--points must be at least 6")
    if not (0 <= args.outliers < 0.6):
        raise CliError(f"--outliers must be in [0, 0.6), got {args.outliers}")
    if args.depth < 0:
        raise CliError("--depth must be >= 0")
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not methods:
        raise CliError("--methods: no method given")
    cfg = ApproachConfig(
        start_m=args.start,
        end_m=args.end,
        frames=args.frames,
        n_points=args.points,
        target_size=args.target_size,
        depth=args.depth,
        sigma_px=args.sigma_px,
        outlier_fraction=args.outliers,
        trials=args.trials,
        init=args.init,
        seed=args.seed,
    )
    log = None if args.quiet else (lambda s: print(f"[approach] {s}", file=sys.stderr, flush=True))
    res = run_approach(cfg, methods, progress=log)
    from ..report.pipeline import approach_figures

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res["figures"] = approach_figures(res, out)
    (out / "summary.json").write_text(json.dumps(res, indent=1))
    if not args.quiet:
        print(
            f"{'method':10s} {'mean k':>7s} {'pos err 2m':>11s} {'att err 2m':>11s} {'meas/pred':>10s} "
            f"{'est time':>9s} {'vs all':>7s} {'gross':>6s}"
        )
        for m in res["methods"]:
            s = res["summary"][m]
            print(
                f"{m:10s} {s['mean_k']:7.1f} {s['position_error_m_at_end']:10.4f}m {s['attitude_error_deg_at_end']:10.3f}d "
                f"{s['median_position_ratio']:10.2f} {1e3 * s['estimate_seconds_total']:7.2f}ms "
                f"{s.get('estimate_time_vs_all', float('nan')):7.2f} {s['gross_errors']:6d}"
            )
        print(f"wrote {out}/summary.json and {len(res['figures'])} figures")
    return 0
