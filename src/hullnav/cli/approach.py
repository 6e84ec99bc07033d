"""``hullnav approach``: an approach from 20 m to 2 m; pose error and estimator time per selection method."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .common import (
    MAX_WORKERS,
    SIGMA_PX_RANGE,
    CliError,
    _g,
    cap_workers,
    integer,
    number,
    points_int,
    seed_int,
    sigma_px,
    trials_int,
    workers_int,
)

#: Limits of the approach's numbers (docs/cli.md): ranges and sizes in metres, durations in seconds.
RANGE_M = (1e-2, 1e5)
SIZE_M = (1e-2, 1e3)
MAX_SECONDS = 86_400.0  # --approach-s, --hold-s: a day
MIN_SPAN_PX = 5.0  # the target spans at least this many pixels at --start (else no feature is resolved)
MAX_BASILISK_FRAMES = 10_000  # camera frames of one Basilisk run: --frame-hz x (--approach-s + --hold-s)

#: Options of one engine only: (dest, option) -> the engine that reads it.  Given to the other engine,
#: they would do nothing, and are refused.
KINEMATIC_ONLY = {
    "frames": "--frames",
    "points": "--points",
    "target_size": "--target-size",
    "depth": "--depth",
    "sigma_px": "--sigma-px",
    "outliers": "--outliers",
    "trials": "--trials",
    "init": "--init",
}
BASILISK_ONLY = {
    "quick": "--quick",
    "runs": "--runs",
    "frame_hz": "--frame-hz",
    "approach_s": "--approach-s",
    "hold_s": "--hold-s",
    "reproducible": "--reproducible",
    "workers": "--workers",
    "scheduler": "--scheduler",
    "resume": "--resume",
}


#: The fastest camera the Basilisk engine can serve: one frame per frame budget (select + estimate,
#: ScenarioConfig.frame_budget_s = 10 ms; a test checks the two agree).  A constant: importing
#: Basilisk to read it would cost seconds on every command line.
FRAME_HZ_MAX = 100.0
FRAME_HZ_MIN = 1e-3  # one frame in 1000 s (and a run needs at least 2 frames: checked with the durations)


def add_parser(sub) -> None:
    from ..campaign.config import MAX_EXPERIMENTS
    from ..studies.approach import DEFAULT_METHODS, ApproachConfig

    c = ApproachConfig()
    p = sub.add_parser(
        "approach",
        help="approach sequence: pose error and estimator time vs range per method",
        description="A chaser approaches the target from --start to --end metres while the target "
        "rotates slowly. Each frame: project the features, add noise and mismatches, reject "
        "outliers, select with each method, estimate the pose. Writes approach_error.png, "
        "approach_time.png and summary.json. Options of the other engine are refused.",
    )
    rng = number(*RANGE_M, unit="m")
    size = number(*SIZE_M, unit="m")
    p.add_argument("--out", default="out/approach", help="output folder (out/approach)")
    p.add_argument(
        "--start",
        type=rng,
        default=None,
        help=f"initial range, m (20; basilisk: 50; {_g(RANGE_M[0])}..{_g(RANGE_M[1])})",
    )
    p.add_argument("--end", type=rng, default=None, help="final range, m (2; beyond the target's own radius)")
    k = p.add_argument_group("kinematic engine")
    k.add_argument(
        "--frames",
        type=integer(2, MAX_EXPERIMENTS, "the campaign limit MAX_EXPERIMENTS"),
        default=None,
        help=f"frames, geometrically spaced in range ({c.frames}; 2..{MAX_EXPERIMENTS})",
    )
    k.add_argument("--points", type=points_int(6), default=None, help=f"feature points on the target ({c.n_points})")
    k.add_argument(
        "--target-size",
        type=size,
        default=None,
        help=f"side of the square target, m ({c.target_size:g}; {_g(SIZE_M[0])}..{_g(SIZE_M[1])})",
    )
    k.add_argument(
        "--depth",
        type=number(0.0, SIZE_M[1], unit="m"),
        default=None,
        help=f"target extent along its z axis, m (0: planar; at most {_g(SIZE_M[1])})",
    )
    k.add_argument(
        "--sigma-px",
        type=sigma_px,
        default=None,
        help=f"image noise, px ({c.sigma_px:g}; {_g(SIGMA_PX_RANGE[0])}..{_g(SIGMA_PX_RANGE[1])})",
    )
    k.add_argument(
        "--outliers",
        type=number(0.0, 0.6, hi_open=True),
        default=None,
        help=f"fraction of mismatches ({c.outlier_fraction:g}; in [0, 0.6))",
    )
    k.add_argument(
        "--trials",
        type=trials_int(),
        default=None,
        help=f"noise draws per frame ({c.trials}; --frames x --trials at most the campaign limit MAX_TRIALS)",
    )
    k.add_argument(
        "--init",
        choices=("consensus", "cold", "tracking"),
        default=None,
        help="estimator start: the RANSAC pose, the core's DLT (cold) or the previous frame (consensus)",
    )
    p.add_argument(
        "--methods",
        default=None,
        help=f"comma-separated selection methods (kinematic: {','.join(DEFAULT_METHODS)}; basilisk: "
        "all,hull,hull@predicted,exchange:gdop,optimal:gdop,random)",
    )
    p.add_argument("--seed", type=seed_int, default=0, help="seed (0; 0..2**63-1)")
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
    b.add_argument("--runs", type=trials_int(), default=None, help="approaches per method (1 quick, else 10)")
    b.add_argument(
        "--frame-hz",
        type=number(FRAME_HZ_MIN, FRAME_HZ_MAX, unit="Hz"),
        default=None,
        help=f"camera frame rate, Hz (1; {FRAME_HZ_MIN:g}..{FRAME_HZ_MAX:g}: one frame per 10 ms frame budget; and at "
        f"most {MAX_BASILISK_FRAMES} frames a run)",
    )
    b.add_argument(
        "--approach-s",
        type=number(1.0, MAX_SECONDS, unit="s"),
        default=None,
        help=f"duration of the approach, s (240; 1..{MAX_SECONDS:g})",
    )
    b.add_argument(
        "--hold-s",
        type=number(0.0, MAX_SECONDS, unit="s"),
        default=None,
        help=f"time held at the final range, s (20; 0..{MAX_SECONDS:g})",
    )
    b.add_argument(
        "--reproducible",
        action="store_true",
        help="the 10 ms frame budget is only accounted, not the time limit of the searches (exchange, "
        "optimal): the numbers then do not depend on the machine's load",
    )
    x = b.add_mutually_exclusive_group()
    x.add_argument(
        "--workers",
        type=workers_int,
        default=None,
        help=f"local worker processes (1: this process); at most min(N, --runs, 2 x the usable cores, {MAX_WORKERS}) "
        "start",
    )
    x.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster, e.g. tcp://host:8786")
    b.add_argument(
        "--resume",
        action="store_true",
        help="continue the campaign stored in --out (only the missing runs; refused if the set-up differs)",
    )
    p.set_defaults(func=run)


def _refuse_other_engine(args) -> None:
    other = KINEMATIC_ONLY if args.engine == "basilisk" else BASILISK_ONLY
    for dest, opt in other.items():
        v = getattr(args, dest, None)
        if v is not None and v is not False:
            engine = "kinematic" if args.engine == "basilisk" else "basilisk"
            raise CliError(f"{opt}: an option of the {engine} engine; with --engine {args.engine} it would do nothing")


def _check_ranges(start: float, end: float, radius: float, size: float, focal_px: float) -> None:
    """--start beyond --end; --end beyond the target's radius (else a point is behind the camera);
    at --start the target spans at least MIN_SPAN_PX pixels."""
    if not start > end:
        raise CliError(f"--start ({start:g} m) must be beyond --end ({end:g} m)")
    if not end > radius:
        raise CliError(
            f"--end: at {end:g} m the target (radius {radius:.3g} m) reaches behind the camera; --end must exceed "
            f"{radius:.3g} m"
        )
    span = focal_px * size / start
    if span < MIN_SPAN_PX:
        raise CliError(
            f"--start: at {start:g} m the target spans {span:.2g} px (at least {MIN_SPAN_PX:g} px are needed); "
            f"--start must be at most {focal_px * size / MIN_SPAN_PX:.4g} m"
        )


#: ScenarioConfig's defaults of the options checked before Basilisk is imported (seconds on a loaded
#: machine): a refused --frame-hz is refused at once.  A test checks they agree with ScenarioConfig.
BASILISK_DEFAULTS = {"start_m": 50.0, "end_m": 2.0, "frame_hz": 1.0, "approach_s": 240.0, "hold_s": 20.0}


def _check_basilisk_frames(args) -> None:
    d = BASILISK_DEFAULTS
    start = d["start_m"] if args.start is None else args.start
    end = d["end_m"] if args.end is None else args.end
    if not start > end:
        raise CliError(f"--start ({start:g} m) must be beyond --end ({end:g} m)")
    hz = d["frame_hz"] if args.frame_hz is None else args.frame_hz
    duration = (d["approach_s"] if args.approach_s is None else args.approach_s) + (
        d["hold_s"] if args.hold_s is None else args.hold_s
    )
    frames = hz * duration
    if frames > MAX_BASILISK_FRAMES:
        raise CliError(
            f"--frame-hz: {hz:g} Hz over {duration:g} s (--approach-s + --hold-s) is {frames:.4g} frames a run, "
            f"more than the limit of {MAX_BASILISK_FRAMES}"
        )
    if frames < 2:
        raise CliError(
            f"--frame-hz: {hz:g} Hz over {duration:g} s (--approach-s + --hold-s) is less than 2 frames a run"
        )


def run_basilisk(args) -> int:
    _check_basilisk_frames(args)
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
    import numpy as np

    radius = float(np.linalg.norm(np.asarray(scen.features().points), axis=1).max())
    _check_ranges(scen.start_m, scen.end_m, radius, 2 * radius, float(scen.focal_px))
    workers = None if args.scheduler else cap_workers(1 if args.workers is None else args.workers, runs)
    try:
        res = run_campaign(
            args.out,
            scen,
            list(methods),
            runs=runs,
            seed=args.seed,
            resume=args.resume,
            workers=workers,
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
    _refuse_other_engine(args)
    if args.engine == "basilisk":
        return run_basilisk(args)
    from ..campaign.config import MAX_TRIALS
    from ..studies.approach import DEFAULT_METHODS, ApproachConfig, run_approach

    if args.methods is None:
        args.methods = ",".join(DEFAULT_METHODS)
    c = ApproachConfig()
    pick = lambda v, d: d if v is None else v  # noqa: E731
    start, end = pick(args.start, c.start_m), pick(args.end, c.end_m)
    frames, trials = pick(args.frames, c.frames), pick(args.trials, c.trials)
    size, depth = pick(args.target_size, c.target_size), pick(args.depth, c.depth)
    if frames * trials > MAX_TRIALS:
        raise CliError(
            f"--frames x --trials: {frames} x {trials} = {frames * trials} pose estimates per method, more than "
            f"the campaign limit MAX_TRIALS = {MAX_TRIALS}"
        )
    radius = ((size / 2) ** 2 * 2 + (depth / 2) ** 2) ** 0.5  # the farthest corner from the target's origin
    _check_ranges(start, end, radius, size, c.focal_mm * 1e3 / c.pixel_um)
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not methods:
        raise CliError("--methods: no method given")
    cfg = ApproachConfig(
        start_m=start,
        end_m=end,
        frames=frames,
        n_points=pick(args.points, c.n_points),
        target_size=size,
        depth=depth,
        sigma_px=pick(args.sigma_px, c.sigma_px),
        outlier_fraction=pick(args.outliers, c.outlier_fraction),
        trials=trials,
        init=pick(args.init, c.init),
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
