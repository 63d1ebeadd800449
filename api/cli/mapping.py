"""``motionhub map FILE --out OUT.bvh|.json [--model REPO]``: a motion mapped offline by a checkpoint of the store.

The method of the checkpoint (``model_zoo.registry``) reads FILE and maps it; the default model is the first
registered method that maps files (Dog Code: a full-body human BVH, or a tracker JSON
``{"fps": 30, "trackers": [[[x, y, z, qx, qy, qz, qw] x 6] ...]}``, to the MANN dog). The BVH written is Y up,
centimetres, as Blender and Unity import it; the JSON is the method's document.

Example:
    motionhub map ../shared/data/human/cmu_subject131/131_01.bvh --out dog.bvh
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hub.errors import InputError, UnknownNameError
from hub.store import HubStore
from model_zoo.registry import load_checkpoint, method_of_repo, methods


def _default_model() -> str:
    for m in methods():
        if m.map_file is not None:
            return m.repo_id(m.variants[0])
    raise UnknownNameError("no registered method maps motion files")


def add_parser(sub: argparse._SubParsersAction) -> None:
    cmd = sub.add_parser(
        "map",
        help="map a motion file with a model of the store (default: the first method that maps files), offline",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    cmd.add_argument("file", type=Path, help="the input motion, of a kind the model's method reads")
    cmd.add_argument(
        "--out", type=Path, required=True, help="OUT.bvh (the mapped skeleton) or OUT.json (the method's document)"
    )
    cmd.add_argument("--model", help=f"checkpoint repo id in the store (default: {_default_model()})")
    cmd.add_argument("--home", type=Path, help="hub store folder")
    cmd.set_defaults(handler=run_map)


def run_map(args: argparse.Namespace) -> int:
    from hub.formats import write_bvh
    from hub.io import atomic_path

    if args.out.suffix.lower() not in (".bvh", ".json"):
        raise InputError(f"--out must end in .bvh or .json, got {args.out.name}")
    repo = args.model or _default_model()
    owner = method_of_repo(repo)
    if owner.map_file is None:
        raise UnknownNameError(f"{repo} ({owner.name}) does not map motion files")
    model, _ = load_checkpoint(HubStore(args.home), repo)
    mapped = owner.map_file(model, args.file)
    with atomic_path(args.out) as tmp:
        if args.out.suffix.lower() == ".bvh":
            write_bvh(mapped.motion, tmp)
        else:
            tmp.write_text(json.dumps(mapped.document))
    print(f"mapped {args.file.name} with {repo}: {mapped.summary} -> {args.out}")
    return 0
