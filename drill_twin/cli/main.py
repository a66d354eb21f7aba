"""``drill-twin``: one command, one module per subcommand.

Each subcommand module defines ``add_parser(subparsers)`` and ``run(args) -> int``.
Exit codes: 0 success, 1 the run failed, 2 bad input (options, case file, parameters),
130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from drill_twin.run.exits import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_OK

SUBCOMMANDS = ("simulate", "observe", "identify", "demo", "rig", "evaluate", "replay", "report",
               "sweep", "map",
               "paper")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="drill-twin",
        description="Digital twin of a rotary drilling rig's torsional (stick-slip) dynamics. "
                    "SI units inside; speeds are shown in rpm.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in SUBCOMMANDS:
        importlib.import_module(f"drill_twin.cli.{name}").add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from drill_twin.cli.common import BadInput

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or EXIT_OK)
    except BadInput as exc:
        print(f"drill-twin {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"\ndrill-twin {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
