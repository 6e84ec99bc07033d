"""``hullnav approach``: an approach from 20 m to 2 m; pose error and estimator time per selection method."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .common import CliError, positive_float, positive_int


def add_parser(sub) -> None:
    from ..studies.approach import DEFAULT_METHODS, ApproachConfig

    c = ApproachConfig()
    p = sub.add_parser("approach", help="approach sequence: pose error and estimator time vs range per method",
                       description="A chaser approaches the target from --start to --end metres while the target "
                                   "rotates slowly. Each frame: project the features, add noise and mismatches, reject "
                                   "outliers, select with each method, estimate the pose. Writes approach_error.png, "
                                   "approach_time.png and summary.json.")
    p.add_argument("--out", default="out/approach", help="output folder (out/approach)")
    p.add_argument("--start", type=positive_float, default=c.start_m, help="initial range, m (20)")
    p.add_argument("--end", type=positive_float, default=c.end_m, help="final range, m (2)")
    p.add_argument("--frames", type=positive_int, default=c.frames, help="frames, geometrically spaced in range (40)")
    p.add_argument("--points", type=positive_int, default=c.n_points, help="feature points on the target (60)")
    p.add_argument("--target-size", type=positive_float, default=c.target_size, help="side of the square target, m (2)")
    p.add_argument("--depth", type=float, default=c.depth, help="target extent along its z axis, m (0: planar)")
    p.add_argument("--sigma-px", type=positive_float, default=c.sigma_px, help="image noise, px (0.5)")
    p.add_argument("--outliers", type=float, default=c.outlier_fraction, help="fraction of mismatches (0.15)")
    p.add_argument("--trials", type=positive_int, default=c.trials, help="noise draws per frame (5)")
    p.add_argument("--init", choices=("consensus", "cold", "tracking"), default=c.init,
                   help="estimator start: the RANSAC pose, the core's DLT (cold) or the previous frame (consensus)")
    p.add_argument("--methods", default=",".join(DEFAULT_METHODS), help="comma-separated selection methods")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..studies.approach import ApproachConfig, run_approach

    if args.points < 6:
        raise CliError("--points must be at least 6")
    if not (0 <= args.outliers < 0.6):
        raise CliError(f"--outliers must be in [0, 0.6), got {args.outliers}")
    if args.depth < 0:
        raise CliError("--depth must be >= 0")
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not methods:
        raise CliError("--methods: no method given")
    cfg = ApproachConfig(start_m=args.start, end_m=args.end, frames=args.frames, n_points=args.points,
                         target_size=args.target_size, depth=args.depth, sigma_px=args.sigma_px,
                         outlier_fraction=args.outliers, trials=args.trials, init=args.init, seed=args.seed)
    log = None if args.quiet else (lambda s: print(f"[approach] {s}", file=sys.stderr, flush=True))
    res = run_approach(cfg, methods, progress=log)
    from ..report.pipeline import approach_figures

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res["figures"] = approach_figures(res, out)
    (out / "summary.json").write_text(json.dumps(res, indent=1))
    if not args.quiet:
        print(f"{'method':10s} {'mean k':>7s} {'pos err 2m':>11s} {'att err 2m':>11s} {'meas/pred':>10s} "
              f"{'est time':>9s} {'vs all':>7s} {'gross':>6s}")
        for m in res["methods"]:
            s = res["summary"][m]
            print(f"{m:10s} {s['mean_k']:7.1f} {s['position_error_m_at_end']:10.4f}m {s['attitude_error_deg_at_end']:10.3f}d "
                  f"{s['median_position_ratio']:10.2f} {1e3 * s['estimate_seconds_total']:7.2f}ms "
                  f"{s.get('estimate_time_vs_all', float('nan')):7.2f} {s['gross_errors']:6d}")
        print(f"wrote {out}/summary.json and {len(res['figures'])} figures")
    return 0
