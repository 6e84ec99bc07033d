"""``hullnav reproduce``: the paper's Monte Carlo study (section 4) end to end, figures 5-11 and a report."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ._campaign_opts import add_exec_options, progress_mode, workers_for
from .common import CliError, seed_int, trials_int


def add_parser(sub) -> None:
    p = sub.add_parser(
        "reproduce",
        help="rerun the paper's Monte Carlo study: figures 5-11, report.md, summary.json",
        description="Run Ning, Zhang & Wang (2019)'s Monte Carlo study (Table 1 camera, random points on a "
        "1 m x 1 m target, 300 trials per point count) as a resumable campaign and write "
        "fig5.png ... fig11.png, report.md, summary.json and results.sqlite into --out.",
    )
    p.add_argument("--quick", action="store_true", help="30 trials and coarser sweeps (a few minutes on 2 cores)")
    p.add_argument(
        "--trials",
        type=trials_int(),
        metavar="N",
        help="trials per experiment (default 300; --quick 30; all experiments together at most the campaign "
        "limit MAX_TRIALS)",
    )
    p.add_argument("--seed", type=seed_int, default=2019, metavar="S", help="root seed (2019; 0..2**63-1)")
    p.add_argument("--out", metavar="DIR", help="output directory (default: reproduction, or reproduction-quick)")
    add_exec_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..campaign import run as run_campaign
    from ..campaign.results import Results
    from ..campaign.store import Store
    from ..studies import paper

    if args.seed < 0:
        raise CliError("--seed must be >= 0")
    out = Path(args.out or ("reproduction-quick" if args.quick else "reproduction"))
    cfg = paper.study_config(quick=args.quick, trials=args.trials, seed=args.seed)
    mode = progress_mode(args)
    try:
        info = run_campaign(
            cfg,
            out,
            resume=args.resume,
            workers=workers_for(args, cfg),
            scheduler=args.scheduler,
            progress=mode,
            commit_seconds=args.commit_seconds,
        )
    except KeyboardInterrupt:
        print(
            f"hullnav reproduce: interrupted; the finished trials are stored — continue with "
            f"`hullnav reproduce{' --quick' if args.quick else ''} --out {out} --resume`",
            file=sys.stderr,
        )
        return 130
    (out / "config.json").write_text(json.dumps(cfg, indent=1) + "\n")
    with Store(out, create=False) as st:
        res = Results(st)
    from ..report.paper import paper_report  # matplotlib: only after the run (a refused writer stays quick)

    s = paper_report(res, out)
    if mode != "quiet":
        zp, za = s["zeta_p"], s["zeta_a"]

        def fr(z):
            return " / ".join(
                "–" if z[n]["frac_below_1.1"] is None else f"{100 * z[n]['frac_below_1.1']:.0f}%" for n in z
            )

        print(f"share of zeta < 1.1 at n = {', '.join(zp)}: zeta_p {fr(zp)}, zeta_A {fr(za)} (paper: about 80%)")
        print(f"wrote {out}/report.md, summary.json, fig5.png ... fig11.png ({info['wall_seconds']:.0f} s this run)")
    return 0
