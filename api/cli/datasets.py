"""``motionhub datasets``: build, list, inspect, validate, publish and view datasets.

Examples:
    motionhub datasets build dog-mocap --source ../shared/data/quadruped/ai4animation_mann_dog_bvh
    motionhub datasets build human-vr-tracks --source ../shared/data/human
    motionhub datasets build icub-retargets --source ../shared/data/human
    motionhub datasets build icub-retargets --ray              # the clips retargeted on a local Ray, all CPUs
    motionhub datasets build icub-retargets --ray HEAD:6379    # ... on a Ray cluster (see the README)
    motionhub datasets list
    motionhub datasets info dog-mocap
    motionhub datasets validate ~/.cache/motionhub/datasets/motionhub/dog-mocap
    motionhub datasets push dog-mocap --repo-id my-org/dog-mocap
    motionhub datasets pull my-org/dog-mocap
    motionhub datasets view dog-mocap --episode 0 --save dog0.rrd
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from hub.constants import MOTIONHUB_META_FILE
from hub.datasets import dataset_kind, dataset_names, dataset_spec, repo_id_of
from hub.datasets.build import build_dataset
from hub.datasets.validate import validate_dataset
from hub.distributed import add_runner_arguments, runner_from_args
from hub.store import HubStore
from model_zoo.registry import dataset_kinds

log = logging.getLogger("motionhub.datasets")


def add_parser(sub: argparse._SubParsersAction) -> None:
    noun = sub.add_parser(
        "datasets",
        help="build, list, validate, publish and view datasets",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    verbs = noun.add_subparsers(dest="verb", metavar="VERB", required=True)

    build = verbs.add_parser("build", help="build a dataset into the hub store")
    build.add_argument("name", choices=dataset_names(dataset_kinds()), help="dataset to build")
    build.add_argument("--source", type=Path, help="source folder (default: ../shared/data/..., else the demo motions)")
    build.add_argument("--out", type=Path, help="hub store folder (default: $MOTIONHUB_HOME or ~/.cache/motionhub)")
    build.add_argument("--clips", help="comma-separated clip names: build a subset (for quick checks)")
    build.add_argument(
        "--with-unpublishable",
        action="store_true",
        help="also take sources whose licence forbids sharing converted copies (the dataset is then refused by push)",
    )
    build.add_argument(
        "--writer",
        choices=("fast", "plain"),
        default="fast",
        help="episode writer (both write with lerobot; default fast)",
    )
    add_runner_arguments(build)
    build.set_defaults(handler=run_build)

    lst = verbs.add_parser("list", help="list the datasets in the hub store")
    lst.add_argument("--home", type=Path, help="hub store folder")
    lst.set_defaults(handler=run_list)

    info = verbs.add_parser("info", help="features, episodes, tasks and licences of a built dataset")
    info.add_argument("name", help="dataset name (dog-mocap) or repo id (org/name)")
    info.add_argument("--home", type=Path, help="hub store folder")
    info.set_defaults(handler=run_info)

    validate = verbs.add_parser("validate", help="check a dataset folder; exits 1 on any failure")
    validate.add_argument("path", type=Path, help="a dataset folder (holding meta/info.json)")
    validate.set_defaults(handler=run_validate)

    from api.cli import datasets_publish

    datasets_publish.add_parsers(verbs)


def run_build(args: argparse.Namespace) -> int:
    runner = runner_from_args(args)
    store = HubStore(args.out)
    kinds = dataset_kinds()
    options = {"store": store} if "store" in dataset_kind(args.name, kinds).options else {}
    clips = args.clips.split(",") if args.clips else None
    spec = dataset_spec(
        args.name, args.source, clips=clips, kinds=kinds, with_unpublishable=args.with_unpublishable, **options
    )
    path = build_dataset(spec, store, mode=args.writer, kinds=kinds, runner=runner)
    print(
        f"built {spec.repo_id} ({len(spec.episode_info)} episodes, {sum(e['frames'] for e in spec.episode_info)} frames) at {path}"
    )
    return 0


def run_list(args: argparse.Namespace) -> int:
    store = HubStore(args.home)
    repos = store.list_datasets()
    if not repos:
        print(f"no datasets in {store.root}; build one with: motionhub datasets build dog-mocap")
    for repo in repos:
        info = json.loads((store.dataset_dir(repo) / "meta" / "info.json").read_text())
        print(f"{repo:32s} {info['total_episodes']:5d} episodes {info['total_frames']:8d} frames @ {info['fps']} fps")
    return 0


def run_info(args: argparse.Namespace) -> int:
    store = HubStore(args.home)
    root = store.existing_dataset_dir(repo_id_of(args.name))
    info = json.loads((root / "meta" / "info.json").read_text())
    meta = json.loads((root / MOTIONHUB_META_FILE).read_text())
    print(f"{repo_id_of(args.name)} at {root}")
    print(
        f"  episodes {info['total_episodes']}, frames {info['total_frames']}, fps {info['fps']}, tasks {info['total_tasks']}, robot_type {info.get('robot_type')}"
    )
    print(
        f"  built from {'the procedural demo motions' if meta.get('from_demo') else 'real source data'}; publishable: {meta.get('publishable')}"
    )
    for key, ft in info["features"].items():
        names = ft.get("names") or []
        print(
            f"  {key:32s} {ft['dtype']:8s} {str(tuple(ft['shape'])):8s} {', '.join(map(str, names[:4]))}{' ...' if len(names) > 4 else ''}"
        )
    for s in meta.get("sources", {}).values():
        print(f"  source: {s['name']}: {s['licence']}{'' if s['publishable'] else ' (NOT publishable)'}")
    return 0


def run_validate(args: argparse.Namespace) -> int:
    report = validate_dataset(args.path, dataset_kinds())
    print(report.text())
    return 0 if report.ok else 1
