"""The ``motionhub`` command line: one module per noun, each with ``add_parser(subparsers)``.

    motionhub motion info FILE
    motionhub motion export FILE --to bvh --out OUT.bvh
    motionhub demo

Errors of motionhub's own type print one paragraph and exit 1; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import logging
import sys

from api.cli import demo, motion
from hub.errors import MotionhubError

NOUNS = (motion, demo)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="motionhub",
        description="Cross-morphology motion hub: datasets, models, evaluation and a service.",
        epilog="Run 'motionhub <command> --help' for the options of a command.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for noun in NOUNS:
        noun.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.debug else logging.INFO, format="%(message)s")
    try:
        return int(args.handler(args) or 0)
    except MotionhubError as exc:
        if args.debug:
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
