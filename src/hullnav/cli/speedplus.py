"""``hullnav speedplus``: a SPEED+-style benchmark on rendered frames with exact truth."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from ._campaign_opts import add_exec_options, progress_mode
from .common import CliError, cap_workers, points_int, seed_int, trials_int

QUICK_FRAMES = 99


def add_parser(sub) -> None:
    p = sub.add_parser(
        "speedplus",
        help="SPEED+-style benchmark: render, detect, reject outliers, select, estimate; Kelvins score + NEES",
        description="Render frames of a spacecraft model with exact truth (random attitudes, ranges 3-40 m, Sun "
        "angles, the Earth behind a share of them), run the image front-end, outlier rejection, each "
        "selection method and the pose estimate, and score each method with the Kelvins 2021 score "
        "and the coverage of its 6-D covariance (NEES). Runs as a resumable campaign (results.sqlite "
        "in --out; --resume, --workers, --scheduler) and writes summary.json and the figures. Needs "
        "the render extra: pip install 'hullnav[render]'.",
    )
    p.add_argument("--quick", action="store_true", help=f"{QUICK_FRAMES} frames (about 3 minutes on 2 cores)")
    p.add_argument("--frames", type=trials_int(), default=300, help="frames over all range bands (300)")
    p.add_argument("--target", default="tango", help="the target model (tango, or another shipped target)")
    p.add_argument(
        "--methods",
        default="all,hull,exchange,optimal,random",
        help="comma-separated selection methods, each optionally METHOD:CRITERION (default all,hull,exchange,optimal,random)",
    )
    p.add_argument("--k", type=points_int(4), default=8, help="points a selection keeps (8; at least 4)")
    p.add_argument("--no-generic", action="store_true", help="landmarks only (no ORB features)")
    p.add_argument(
        "--examples", type=int, default=3, choices=range(0, 11), metavar="N", help="example frames drawn (3)"
    )
    p.add_argument("--seed", type=seed_int, default=0, help="root seed (0; 0..2**63-1)")
    p.add_argument("--out", default="out/speedplus", help="output folder (out/speedplus)")
    add_exec_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..studies.speedplus import speedplus

    try:
        from ..scene import targets
    except ImportError as exc:
        raise CliError(f"the render extra is not installed ({exc.name}): pip install 'hullnav[render]'") from None
    if args.target not in list(targets.TARGETS):
        raise CliError(f"--target: unknown target {args.target!r} (known: {', '.join(list(targets.TARGETS))})")
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not methods:
        raise CliError("--methods: no method given")
    frames = QUICK_FRAMES if args.quick else args.frames
    out = Path(args.out)
    scene = {"target": args.target, "k": args.k, "generic": not args.no_generic}
    t0 = time.perf_counter()
    try:
        res = speedplus(
            frames,
            methods,
            seed=args.seed,
            scene=scene,
            out=out,
            resume=args.resume,
            workers=None if args.scheduler else cap_workers(args.workers, frames),
            scheduler=args.scheduler,
            progress=progress_mode(args),
            commit_seconds=args.commit_seconds,
        )
    except KeyboardInterrupt:
        print(
            f"hullnav speedplus: interrupted; the finished frames are stored in {out}/results.sqlite — "
            "continue with the same arguments and --resume",
            file=sys.stderr,
        )
        return 130
    res["timing"]["total_seconds"] = time.perf_counter() - t0
    from ..report.speedplus import figures

    out.mkdir(parents=True, exist_ok=True)
    res["figures"] = figures(res, out, scene=res["scene"], seed=args.seed, examples=args.examples)
    (out / "summary.json").write_text(json.dumps(res, indent=1))
    if not args.quiet:
        print(f"{'method':12s} {'ok':>5s} {'score':>8s} {'pos':>8s} {'ori':>8s} {'NEES':>7s} {'in 95%':>7s}")
        for m in res["methods"]:
            s = res["summary"][m]
            print(
                f"{m:12s} {s['ok']:5d} {s['score']:8.4f} {s['score_position']:8.4f} {s['score_orientation']:8.4f} "
                f"{s['nees_mean']:7.2f} {s['nees_share']:7.1%}"
            )
        print(f"wrote {out}/summary.json and {len(res['figures'])} figures")
    return 0
