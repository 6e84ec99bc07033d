"""``hullnav campaign``: run, report and export your own Monte Carlo campaigns (TOML configs)."""

from __future__ import annotations

import sys
from pathlib import Path

from ._campaign_opts import add_exec_options, progress_mode, workers_for
from .common import CliError


def add_parser(sub) -> None:
    p = sub.add_parser(
        "campaign",
        help="run, report and export Monte Carlo campaigns from a TOML config",
        description="Monte Carlo campaigns: a grid of experiments (pose x number of points x "
        "methods) x trials, stored in DIR/results.sqlite, resumable, local or on Dask. "
        "See docs/campaigns.md.",
    )
    cs = p.add_subparsers(dest="action", metavar="ACTION", parser_class=type(p))
    cs.required = True
    r = cs.add_parser("run", help="run (or --resume) a campaign", description="Run a campaign configuration.")
    r.add_argument("config", metavar="CONFIG.toml")
    r.add_argument("--out", metavar="DIR", help="output directory (default: <config name>-results)")
    r.add_argument("--no-report", action="store_true", help="do not write the figures and report afterwards")
    add_exec_options(r)
    r.set_defaults(func=_run)
    c = cs.add_parser("check", help="validate a configuration and count its experiments")
    c.add_argument("config", metavar="CONFIG.toml")
    c.set_defaults(func=_check)
    rp = cs.add_parser("report", help="figures, summary.json and report.md from a campaign directory")
    rp.add_argument("dir", metavar="DIR")
    rp.add_argument("--out", metavar="DIR2", help="where to write them (default: DIR)")
    rp.set_defaults(func=_report)
    e = cs.add_parser("export", help="export the results table to CSV or Parquet")
    e.add_argument("dir", metavar="DIR")
    e.add_argument("--format", choices=("csv", "parquet"), default="csv")
    e.add_argument("-o", "--output", metavar="FILE", help="output file (default: DIR/results.csv or .parquet)")
    e.set_defaults(func=_export)


def _store_dir(d: str) -> Path:
    p = Path(d)
    if not (p / "results.sqlite").exists() and not (p.is_file() and p.suffix == ".sqlite"):
        raise CliError(f"{d}: no campaign here (expected {p / 'results.sqlite'})")
    return p


def _run(args) -> int:
    from ..campaign import load, run

    cfg = load(args.config)
    out = Path(args.out or f"{Path(args.config).stem}-results")
    try:
        run(
            cfg,
            out,
            resume=args.resume,
            workers=workers_for(args, cfg),
            scheduler=args.scheduler,
            progress=progress_mode(args),
            commit_seconds=args.commit_seconds,
        )
    except KeyboardInterrupt:
        print(
            f"hullnav campaign: interrupted; continue with `hullnav campaign run {args.config} --out {out} --resume`",
            file=sys.stderr,
        )
        return 130
    if not args.no_report:
        from ..report.campaign import generic_report  # matplotlib: imported only once the run is done,

        # so a refused second writer is refused at once
        generic_report(out)
        if not args.quiet:
            print(f"wrote {out}/report.md and summary.json")
    return 0


def _check(args) -> int:
    from ..campaign import expand, load

    cfg = load(args.config)
    exps = expand(cfg)
    rows = sum(len(e.methods) * e.trials for e in exps)
    trials = sum(e.trials for e in exps)
    per = f"{cfg['trials']} trials" if all(e.trials == cfg["trials"] for e in exps) else "their grids' trials"
    print(f"{args.config}: ok — {len(exps)} experiments x {per} = {trials} trials, {rows} result rows")
    return 0


def _report(args) -> int:
    from ..report.campaign import generic_report

    d = _store_dir(args.dir)
    generic_report(d, args.out)
    print(f"wrote {Path(args.out or d) / 'report.md'}")
    return 0


def _export(args) -> int:
    from ..campaign.store import Store

    d = _store_dir(args.dir)
    out = Path(args.output or (d / f"results.{args.format}"))
    with Store(d, create=False) as st:
        n = st.export_csv(out) if args.format == "csv" else st.export_parquet(out)
    print(f"wrote {n} rows to {out}")
    return 0
