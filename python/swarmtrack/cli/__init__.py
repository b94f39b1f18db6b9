"""The `swarmtrack` command. Each subcommand lives in its own module with `add_parser` and `run`.

Bad user input ends with one line on stderr and exit status 2; no traceback.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from swarmtrack.errors import FormatError

SUBCOMMANDS = ("synth", "check", "track", "compare", "demo", "bench", "fetch-models")


class UserError(Exception):
    """An error in what the user asked for, reported as one line."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="swarmtrack", description=(
        "Markerless 3D human motion capture: PF, APF, PSOPF and APSOPF over one body model and likelihood."))
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in SUBCOMMANDS:
        try:
            module = importlib.import_module(f"swarmtrack.cli.{name.replace('-', '_')}")
        except ModuleNotFoundError as exc:
            if exc.name != f"swarmtrack.cli.{name.replace('-', '_')}":
                raise
            continue
        p = module.add_parser(sub)
        p.set_defaults(run=module.run)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except (UserError, FormatError, FileNotFoundError, ValueError) as exc:
        print(f"swarmtrack {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"swarmtrack {args.command}: interrupted; finished work is kept", file=sys.stderr)
        return 130
