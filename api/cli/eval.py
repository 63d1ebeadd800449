"""``motionhub eval``: run evaluation suites and look at their Rerun reports.

Examples:
    motionhub eval list
    motionhub eval run datasets                  # into the store: $MOTIONHUB_HOME/eval/datasets (the web page lists it)
    motionhub eval run datasets --out elsewhere/
    motionhub eval view ~/.cache/motionhub/eval/datasets/report.rrd
"""

from __future__ import annotations

import argparse
import os
import subprocess
from pathlib import Path

from hub.errors import MotionhubError
from hub.store import HubStore


def add_parser(sub: argparse._SubParsersAction) -> None:
    noun = sub.add_parser(
        "eval",
        help="run evaluation suites and view their reports",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    verbs = noun.add_subparsers(dest="verb", metavar="VERB", required=True)
    lst = verbs.add_parser("list", help="list the evaluation suites")
    lst.set_defaults(handler=run_list)
    run = verbs.add_parser("run", help="run a suite: writes results.json, results.md and report.rrd")
    run.add_argument("suite", help="suite name (see: motionhub eval list)")
    run.add_argument(
        "--out", type=Path, help="output folder (default: the store's eval/SUITE, where the web page finds it)"
    )
    run.add_argument("--home", type=Path, help="hub store folder (default: $MOTIONHUB_HOME or ~/.cache/motionhub)")
    run.add_argument(
        "--write-cards", action="store_true", help="write the figures into the evaluated models' cards (model-index)"
    )
    run.set_defaults(handler=run_suite)
    view = verbs.add_parser("view", help="open a .rrd report in the Rerun viewer (or print how to)")
    view.add_argument("file", type=Path, help="a report.rrd")
    view.set_defaults(handler=run_view)


def run_list(args: argparse.Namespace) -> int:
    from eval.registry import suites

    for name, fn in suites().items():
        print(f"{name:12s} {(fn.__doc__ or '').strip().splitlines()[0] if fn.__doc__ else ''}")
    return 0


def run_suite(args: argparse.Namespace) -> int:
    from eval.registry import suite
    from eval.reports import write_report
    from hub.store import content_revision
    from model_zoo.registry import method_of_repo, refresh_card

    store = HubStore(args.home)
    result = suite(args.suite)(store)
    if args.write_cards:  # the cards change, the weights do not; the revisions reported are taken after
        for repo, evaluation in result.evaluations.items():
            refresh_card(method_of_repo(repo), store.model_dir(repo), evaluation)
            result.revisions[repo] = content_revision(store.model_dir(repo))
            print(f"wrote the evaluation into the card of {repo}")
    paths = write_report(result, args.out or store.root / "eval" / args.suite)
    print(paths["markdown"].read_text())
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0 if all(result.checks.values()) else 1


def run_view(args: argparse.Namespace) -> int:
    if not args.file.exists():
        raise MotionhubError(f"{args.file} does not exist; run a suite first: motionhub eval run datasets")
    if not os.environ.get("DISPLAY"):
        print(
            f"no display here: open the report elsewhere with: rerun {args.file}  (or pip install rerun-sdk; rerun {args.file.name})"
        )
        return 0
    subprocess.Popen(["rerun", str(args.file)])
    print(f"opened {args.file} in the Rerun viewer")
    return 0
