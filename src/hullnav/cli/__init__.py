"""The ``hullnav`` command line.

Each sub-command lives in its own module exposing ``add_parser(subparsers)`` (which registers
the sub-command and sets ``func``); ``main`` wires them together.  User errors print one line to
stderr and exit with status 2, never a traceback.
"""

from __future__ import annotations

import importlib
import sys

from .common import CliError, HullnavArgumentParser, fail

#: Sub-command modules, in the order ``hullnav --help`` lists them.
COMMANDS = ["reproduce", "campaign", "dop", "select", "validate", "demo", "approach"]


def build_parser() -> HullnavArgumentParser:
    from .. import __version__

    parser = HullnavArgumentParser(
        prog="hullnav",
        description="Feature-point selection and DOP for monocular relative navigation.",
    )
    parser.add_argument("--version", action="version", version=f"hullnav {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=HullnavArgumentParser)
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f".{name}", __name__).add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from ..core.errors import HullnavError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (CliError, HullnavError) as exc:
        return fail(f"hullnav {args.command}: error: {exc}")
    except OSError as exc:
        return fail(f"hullnav {args.command}: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "))
    except KeyboardInterrupt:
        return fail(f"hullnav {args.command}: interrupted", code=130)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
