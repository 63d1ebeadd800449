"""``motionhub datasets push|pull|view``."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from hub.store import HubStore


def add_parsers(verbs: argparse._SubParsersAction) -> None:
    push = verbs.add_parser(
        "push", help="upload a built dataset with huggingface_hub (HF_ENDPOINT, HF_TOKEN) and tag it v3.0"
    )
    push.add_argument("name", help="dataset name (dog-mocap) or repo id in the store")
    push.add_argument("--repo-id", required=True, help="destination ORG/NAME")
    push.add_argument("--home", type=Path, help="hub store folder")
    push.add_argument("--private", action="store_true", help="create the repo private")
    push.add_argument(
        "--allow-unpublishable",
        action="store_true",
        help="publish even data whose licence forbids it (Human3.6M); you must hold that right",
    )
    push.set_defaults(handler=run_push)

    pull = verbs.add_parser("pull", help="download a dataset repo into the hub store")
    pull.add_argument("repo_id", help="ORG/NAME")
    pull.add_argument("--revision", help="branch, tag or commit (default: main)")
    pull.add_argument("--home", type=Path, help="hub store folder")
    pull.set_defaults(handler=run_pull)

    view = verbs.add_parser("view", help="a Rerun recording of one episode (opens the viewer, or saves with --save)")
    view.add_argument("name", help="dataset name or repo id in the store")
    view.add_argument("--episode", type=int, default=0, help="episode index (default 0)")
    view.add_argument("--save", type=Path, help="write the recording to this .rrd file instead of opening a viewer")
    view.add_argument("--home", type=Path, help="hub store folder")
    view.set_defaults(handler=run_view)


def run_push(args: argparse.Namespace) -> int:
    from hub.datasets import repo_id_of
    from hub.datasets.publish import push_dataset

    root = HubStore(args.home).existing_dataset_dir(repo_id_of(args.name))
    url = push_dataset(root, args.repo_id, allow_unpublishable=args.allow_unpublishable, private=args.private)
    print(f"pushed {root} to {args.repo_id} ({url}), tagged v3.0")
    return 0


def run_pull(args: argparse.Namespace) -> int:
    from hub.datasets.publish import pull_dataset

    path = pull_dataset(args.repo_id, HubStore(args.home), revision=args.revision)
    print(f"pulled {args.repo_id} to {path}")
    return 0


def run_view(args: argparse.Namespace) -> int:
    import subprocess
    import tempfile

    from hub.datasets import repo_id_of
    from hub.datasets.view import record_episode
    from model_zoo.registry import dataset_kinds

    root = HubStore(args.home).existing_dataset_dir(repo_id_of(args.name))
    out = args.save or Path(tempfile.gettempdir()) / f"{root.name}_episode_{args.episode}.rrd"
    record_episode(root, args.episode, out, dataset_kinds())
    if args.save or not os.environ.get("DISPLAY"):
        print(f"wrote {out}; open it with: rerun {out}")
        return 0
    subprocess.Popen(["rerun", str(out)])
    print(f"opened {out} in the Rerun viewer")
    return 0
