"""``motionhub map FILE --out OUT.bvh|.json``: a human motion mapped to the dog with Dog Code, offline.

FILE is a full-body human motion (a BVH of a supported human skeleton) or a tracker JSON
(``model_zoo/dogcode/inputs.py``: ``{"fps": 30, "trackers": [[[x, y, z, qx, qy, qz, qw] x 6] ...]}``).
The BVH written is on the MANN dog skeleton (Y up, centimetres), as Blender and Unity import it.

Example:
    motionhub map ../shared/data/human/cmu_subject131/131_01.bvh --out dog.bvh
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hub.errors import MotionhubError, SourceFormatError
from hub.store import HubStore


def add_parser(sub: argparse._SubParsersAction) -> None:
    cmd = sub.add_parser(
        "map",
        help="map a human motion to the dog (Dog Code), offline",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    cmd.add_argument("file", type=Path, help="a human BVH or a tracker JSON")
    cmd.add_argument(
        "--out",
        type=Path,
        required=True,
        help="OUT.bvh (MANN dog skeleton) or OUT.json (poses, root, limb-control state)",
    )
    cmd.add_argument(
        "--model", default="motionhub/dogcode", help="checkpoint repo id in the store (default motionhub/dogcode)"
    )
    cmd.add_argument("--home", type=Path, help="hub store folder")
    cmd.set_defaults(handler=run_map)


def read_trackers(path: Path):
    from hub.formats import read_motion
    from model_zoo.dogcode.inputs import trackers_from_array, trackers_from_motion

    if not path.exists():
        raise SourceFormatError("no such file", path=path)
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise SourceFormatError(f"invalid JSON: {exc.msg}", path=path, line=exc.lineno) from None
        if not isinstance(data, dict) or "trackers" not in data or "fps" not in data:
            raise SourceFormatError("a tracker JSON needs 'fps' and 'trackers'", path=path, field="trackers")
        return trackers_from_array(data["trackers"], data["fps"])
    from hub.motion import Motion

    motion = read_motion(path)
    if not isinstance(motion, Motion):
        raise SourceFormatError(
            f"a {type(motion).__name__} is not a full-body human motion: Dog Code needs six trackers "
            "(a 3-point VR recording lacks the pelvis and feet)",
            path=path,
        )
    return trackers_from_motion(motion)


def run_map(args: argparse.Namespace) -> int:
    from hub.formats import write_bvh
    from hub.io import atomic_path
    from hub.skeleton import Skeleton
    from model_zoo.dogcode.inference import Mapper, dog_motion_to_motion, load_model

    if args.out.suffix.lower() not in (".bvh", ".json"):
        raise MotionhubError(f"--out must end in .bvh or .json, got {args.out.name}")
    store = HubStore(args.home)
    path = store.model_dir(args.model)
    if not (path / "config.json").exists():
        raise MotionhubError(f"{args.model} is not in {store.root}; train it with: motionhub models train dogcode")
    model = load_model(path)
    mapper = Mapper(model, Skeleton.from_dict(model.skeleton))
    positions, rotations, fps = read_trackers(args.file)
    dog = mapper.map(positions, rotations, fps)
    if args.out.suffix.lower() == ".bvh":
        with atomic_path(args.out) as tmp:
            write_bvh(dog_motion_to_motion(dog, mapper.retargeter.skeleton), tmp)
    else:
        with atomic_path(args.out) as tmp:
            tmp.write_text(
                json.dumps(
                    {
                        "fps": dog.fps,
                        "names": dog.names,
                        "poses": dog.poses.round(6).tolist(),
                        "root": [[float(x), float(y), float(h)] for (x, y), h in zip(dog.root_xy, dog.heading)],
                        "sitting": dog.sitting.round(4).tolist(),
                        "planted": dog.planted.tolist(),
                    }
                )
            )
    print(
        f"mapped {args.file.name}: {len(positions)} frames at {fps:g} fps -> {len(dog.poses)} dog frames at {dog.fps} fps -> {args.out}"
    )
    return 0
