"""The ``hullnav`` command line.

Each sub-command lives in its own module exposing ``add_parser(subparsers)`` (which registers
the sub-command and sets ``func``); ``main`` wires them together.  User errors print one line to
stderr and exit with status 2, never a traceback.
"""

from __future__ import annotations

import importlib
import importlib.util
import sqlite3
import sys

from .common import CliError, HullnavArgumentParser, fail

#: Sub-command modules, in the order ``hullnav --help`` lists them.
COMMANDS = ["reproduce", "campaign", "dop", "select", "validate", "speedplus", "demo", "approach"]


def build_parser(only: str | None = None) -> HullnavArgumentParser:
    """The whole parser; ``only``: with that sub-command alone (what ``main`` parses a command line
    with: argparse spends about 10 ms per sub-command building it)."""
    from .. import __version__

    parser = HullnavArgumentParser(
        prog="hullnav",
        description="Feature-point selection and DOP for monocular relative navigation.",
    )
    parser.add_argument("--version", action="version", version=f"hullnav {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=HullnavArgumentParser)
    sub.required = True
    for name in COMMANDS if only is None else [only]:
        importlib.import_module(f".{name}", __name__).add_parser(sub)
    return parser


#: Commands that draw figures (matplotlib, the ``[plot]`` extra): checked before anything runs, so a
#: missing matplotlib is one line and nothing written, not a traceback after a whole campaign.
PLOTTING = {"reproduce", "validate", "speedplus", "demo", "approach"}
PLOT_HINT = "matplotlib is not installed (it draws the figures): pip install 'hullnav[plot]'"


def needs_matplotlib(args) -> bool:
    if args.command in PLOTTING:
        return True
    if args.command == "campaign":
        return getattr(args, "action", None) in ("run", "report")
    return args.command == "select" and bool(getattr(args, "plot", None))


def main(argv: list[str] | None = None) -> int:
    from ..core.errors import HullnavError

    first = (sys.argv[1:] if argv is None else argv)[:1]
    parser = build_parser(first[0] if first and first[0] in COMMANDS else None)
    args = parser.parse_args(argv)
    if needs_matplotlib(args) and importlib.util.find_spec("matplotlib") is None:
        return fail(f"hullnav {args.command}: error: {PLOT_HINT}")
    try:
        return int(args.func(args) or 0)
    except ModuleNotFoundError as exc:  # a figure drawn where the check above did not expect one
        if not (exc.name or "").startswith("matplotlib"):
            raise
        return fail(f"hullnav {args.command}: error: {PLOT_HINT}")
    except (CliError, HullnavError) as exc:
        return fail(f"hullnav {args.command}: error: {exc}")
    except OSError as exc:
        return fail(f"hullnav {args.command}: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "))
    except sqlite3.Error as exc:  # a store error the campaign layer did not name (it names most)
        return fail(f"hullnav {args.command}: error: results store: {type(exc).__name__}: {exc}")
    except MemoryError:
        return fail(f"hullnav {args.command}: error: out of memory (see the input limits in docs/hostile.md)")
    except KeyboardInterrupt:
        return fail(f"hullnav {args.command}: interrupted", code=130)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
