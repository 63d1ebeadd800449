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

from api.cli import datasets, demo, eval, mapping, models, motion, retarget, serve
from hub.errors import MotionhubError
from model_zoo.registry import methods

NOUNS = (motion, datasets, models, mapping, retarget, eval, serve, demo)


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
    for m in methods():  # the verbs a method brings (model_zoo.registry.Command)
        for command in m.commands() if m.commands else ():
            cmd = sub.add_parser(
                command.name,
                help=command.help,
                description=command.description,
                formatter_class=argparse.RawDescriptionHelpFormatter,
            )
            command.add_arguments(cmd)
            cmd.set_defaults(handler=command.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.debug else logging.WARNING, format="%(message)s")
    logging.getLogger("motionhub").setLevel(logging.DEBUG if args.debug else logging.INFO)
    # motionhub datasets are state-only: lerobot's warning that torchcodec (a video decoder) cannot
    # load its FFmpeg libraries on this machine does not apply to them.
    logging.getLogger("lerobot.utils.import_utils").setLevel(logging.DEBUG if args.debug else logging.ERROR)
    try:
        return int(args.handler(args) or 0)
    except MotionhubError as exc:
        if args.debug:
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
