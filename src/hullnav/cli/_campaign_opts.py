"""Options shared by the commands that run a campaign (``reproduce``, ``validate``, ``campaign run``, ...)."""

from __future__ import annotations

from .common import COMMIT_SECONDS, MAX_WORKERS, _g, cap_workers, commit_seconds, workers_int


def add_exec_options(p) -> None:
    g = p.add_argument_group("execution")
    x = g.add_mutually_exclusive_group()
    x.add_argument(
        "--workers",
        type=workers_int,
        metavar="N",
        help="local worker processes (default: the number of usable cores; 1 runs in this process); a run "
        f"starts at most min(N, its trials, 2 x the usable cores, {MAX_WORKERS})",
    )
    x.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster, e.g. tcp://host:8786 (needs hullnav[distributed])",
    )
    g.add_argument(
        "--resume",
        action="store_true",
        help="continue the campaign stored in --out: run only the missing trials "
        "(refused if the configuration differs)",
    )
    g.add_argument(
        "--commit-seconds",
        type=commit_seconds,
        default=5.0,
        metavar="S",
        help=f"commit finished trials to the store at least every S seconds (5; {_g(COMMIT_SECONDS[0])}.."
        f"{_g(COMMIT_SECONDS[1])}); a kill loses at most that",
    )
    y = g.add_mutually_exclusive_group()
    y.add_argument("--quiet", action="store_true", help="no progress output")
    y.add_argument(
        "--progress",
        choices=("bar", "lines"),
        help="progress style (default: a bar on a terminal, periodic lines otherwise)",
    )


def progress_mode(args) -> str | None:
    return "quiet" if args.quiet else args.progress


def campaign_trials(cfg: dict) -> int:
    """The trials of a normalised campaign configuration, all experiments together."""
    from ..campaign.config import expand

    return sum(e.trials for e in expand(cfg))


def workers_for(args, cfg: dict) -> int | None:
    """``--workers`` capped at what the campaign can use: at most one worker per trial (and at most
    MAX_WORKERS); None with ``--scheduler`` (Dask decides)."""
    if getattr(args, "scheduler", None):
        return None
    return cap_workers(args.workers, campaign_trials(cfg))
