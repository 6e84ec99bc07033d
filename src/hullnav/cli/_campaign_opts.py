"""Options shared by ``hullnav reproduce`` and ``hullnav campaign run``."""

from __future__ import annotations

from .common import positive_float, positive_int


def add_exec_options(p) -> None:
    g = p.add_argument_group("execution")
    x = g.add_mutually_exclusive_group()
    x.add_argument(
        "--workers",
        type=positive_int,
        metavar="N",
        help="local worker processes (default: the number of usable cores; 1 runs in this process)",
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
        type=positive_float,
        default=5.0,
        metavar="S",
        help="commit finished trials to the store at least every S seconds (5); a kill loses at most that",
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
