"""``hullnav validate``: does DOP predict the real pose error? (Monte Carlo with a real estimator.)"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from ._campaign_opts import add_exec_options, campaign_trials, progress_mode
from .common import (
    SIGMA_PX_RANGE,
    CliError,
    _g,
    attitude_deg,
    cap_workers,
    points_int,
    position_m,
    seed_int,
    sigma_px,
    trials_int,
)

SCENARIOS = {
    "paper": ((0.5, 1.0, 10.0), (30.0, 10.0, 25.0)),  # Table 1
    "fig8": ((1.0, 1.0, 5.0), (10.0, 10.0, 10.0)),  # the pose of the paper's figs. 8-9
}


def add_parser(sub) -> None:
    p = sub.add_parser(
        "validate",
        help="Monte Carlo: measured pose error vs sigma*DOP",
        description="Select with each method, add Gaussian pixel noise, estimate the pose and compare the "
        "error with the DOP prediction; sweeps noise, range and target depth. Runs as a "
        "resumable campaign (results.sqlite in --out; --resume, --workers, --scheduler) and "
        "writes summary.json and the figures.",
    )
    p.add_argument(
        "--scenario",
        choices=sorted(SCENARIOS),
        default=None,
        help="base pose (default: paper Table 1); refused when --position and --attitude-deg replace it",
    )
    p.add_argument(
        "--position",
        type=position_m,
        metavar="X,Y,Z",
        help="override the position, m (the target in front of the camera: Z > 0)",
    )
    p.add_argument("--attitude-deg", type=attitude_deg, metavar="PHI,THETA,PSI", help="override the attitude, degrees")
    p.add_argument("--points", type=points_int(4), default=20, help="feature points per trial (20; at least 4)")
    p.add_argument(
        "--sigma-px",
        type=sigma_px,
        default=0.5,
        help=f"image noise, px (0.5; {_g(SIGMA_PX_RANGE[0])}..{_g(SIGMA_PX_RANGE[1])})",
    )
    p.add_argument("--trials", type=trials_int(), default=5000, help="trials of the main experiment (5000)")
    p.add_argument("--sweep-trials", type=trials_int(), default=500, help="trials per sweep point (500)")
    p.add_argument(
        "--methods",
        default="hull,exchange,exchange:gdop,all",
        help="comma-separated selection methods, each optionally METHOD:CRITERION "
        "(default hull,exchange,exchange:gdop,all)",
    )
    p.add_argument("--seed", type=seed_int, default=0, help="root seed (0; 0..2**63-1)")
    p.add_argument(
        "--out", default="out/validate", help="output folder (out/validate): results.sqlite, summary.json, figures"
    )
    add_exec_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..campaign.errors import ConfigError
    from ..studies.validate import DEFAULT_DEPTHS, Scenario, campaign_config, validate

    if args.scenario is not None and args.position is not None and args.attitude_deg is not None:
        raise CliError("--scenario: --position and --attitude-deg replace its whole pose, so it would do nothing")
    pos, att = SCENARIOS[args.scenario or "paper"]
    if args.position is not None:  # every point of the target (and of the depth sweep's targets) in front
        size = Scenario.target_size
        radius = ((size / 2) ** 2 * 2 + (max(DEFAULT_DEPTHS) / 2) ** 2) ** 0.5
        if not args.position[2] > radius:
            raise CliError(
                f"--position: Z = {args.position[2]:g} m puts the target (radius {radius:.3g} m, the depth sweep's "
                f"included) partly behind the camera; Z must exceed {radius:.3g} m"
            )
    sc = Scenario(
        position=tuple(args.position or pos),
        attitude_deg=tuple(args.attitude_deg or att),
        n_points=args.points,
        sigma_px=args.sigma_px,
    )
    if args.points < 4:
        raise CliError("--points must be at least 4")
    if args.seed < 0:
        raise CliError("--seed must be >= 0")
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not methods:
        raise CliError("--methods: no method given")
    try:  # the limits of the whole campaign (all grids together), named by the options that set them
        trials = campaign_trials(campaign_config(sc, methods, args.trials, args.seed, sweep_trials=args.sweep_trials))
    except ConfigError as exc:
        if "trials" in str(exc).split(":")[0]:
            raise CliError(f"--trials / --sweep-trials: {exc}") from None
        raise
    workers = None if args.scheduler else cap_workers(args.workers, trials)
    out = Path(args.out)
    t0 = time.perf_counter()
    try:
        res = validate(
            sc,
            methods,
            trials=args.trials,
            seed=args.seed,
            sweep_trials=args.sweep_trials,
            out=out,
            resume=args.resume,
            workers=workers,
            scheduler=args.scheduler,
            progress=progress_mode(args),
            commit_seconds=args.commit_seconds,
        )
    except KeyboardInterrupt:
        print(
            f"hullnav validate: interrupted; the finished trials are stored in {out}/results.sqlite — "
            "continue with the same arguments and --resume",
            file=sys.stderr,
        )
        return 130
    res["timing"]["total_seconds"] = time.perf_counter() - t0
    from ..report.validation import figures

    out.mkdir(parents=True, exist_ok=True)
    res["figures"] = figures(res, out)
    (out / "summary.json").write_text(json.dumps(res, indent=1))
    if not args.quiet:
        print(
            f"{'method':14s} {'k':>5s} {'pos meas/pred':>14s} {'att meas/pred':>14s} {'outliers':>8s}  (tracking start)"
        )
        for m in res["methods"]:
            s = res["main"]["truth"][m]
            print(
                f"{m:14s} {s['mean_k']:5.1f} {s['position_ratio']:14.3f} {s['attitude_ratio']:14.3f} {s['outliers']:8d}"
            )
        print(f"wrote {out}/summary.json and {len(res['figures'])} figures")
    return 0
