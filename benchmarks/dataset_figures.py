"""Figures of a built dataset, as the dataset cards quote them.

    python benchmarks/dataset_figures.py dog-mocap [--home ~/.cache/motionhub]
    python benchmarks/dataset_figures.py human-vr-tracks
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from hub.constants import DATASET_REPO_IDS, MOTIONHUB_META_FILE  # noqa: E402
from hub.datasets.validate import fk_from_pose, read_frames, validate_dataset  # noqa: E402
from hub.skeleton import Skeleton  # noqa: E402
from hub.store import HubStore  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("name", choices=["dog-mocap", "human-vr-tracks"])
    parser.add_argument("--home", type=Path)
    args = parser.parse_args()
    root = HubStore(args.home).existing_dataset_dir(DATASET_REPO_IDS[args.name])
    info = json.loads((root / "meta/info.json").read_text())
    meta = json.loads((root / MOTIONHUB_META_FILE).read_text())
    frames = read_frames(root)
    skeleton = Skeleton.from_json(root / "meta/skeleton.json")
    fps = info["fps"]
    print(f"dataset: {root}\nepisodes: {info['total_episodes']}, frames: {info['total_frames']}, fps: {fps}, "
          f"duration: {info['total_frames'] / fps / 60:.1f} min, tasks: {info['total_tasks']}")  # fmt: skip
    print(f"validate: {'OK' if validate_dataset(root).ok else 'FAILED'}")
    by_task: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    by_source: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    for e in meta["episodes"]:
        by_task[e["task"]][0] += 1
        by_task[e["task"]][1] += e["frames"]
        by_source[e["source"]][0] += 1
        by_source[e["source"]][1] += e["frames"]
    print("| task | episodes | frames | minutes |\n|---|---|---|---|")
    for task, (n, f) in sorted(by_task.items()):
        print(f"| {task} | {n} | {f} | {f / fps / 60:.2f} |")
    print("| source | episodes | frames | minutes |\n|---|---|---|---|")
    for source, (n, f) in sorted(by_source.items()):
        print(f"| {source} | {n} | {f} | {f / fps / 60:.2f} |")
    if args.name == "dog-mocap":
        fk = fk_from_pose(skeleton, frames["observation.state"])
        err = np.abs(fk - frames["observation.joint_positions"].reshape(len(fk), -1, 3)).max()
        traj = frames["observation.root_trajectory"]
        speed = np.hypot(traj[:, 3], traj[:, 4])
        print(f"FK of stored rotations vs stored positions: max {err:.2e} m")
        print(f"hips height (root-centric z): median {np.median(frames['observation.state'][:, -1]):.3f} m, "
              f"5-95 % {np.percentile(frames['observation.state'][:, -1], 5):.3f}-{np.percentile(frames['observation.state'][:, -1], 95):.3f} m")
        print(f"planar speed: median {np.median(speed):.2f} m/s, 95th percentile {np.percentile(speed, 95):.2f} m/s")
        print("foot contact fraction (LF, RF, LH, RH): " + ", ".join(f"{v:.2f}" for v in frames["observation.foot_contacts"].mean(axis=0)))
    else:
        body = frames["reference.mask"].reshape(-1) > 0.5
        mask = frames["observation.tracker_mask"]
        t = frames["observation.trackers"].reshape(len(mask), 6, 9)
        names = [x["name"] for x in meta["trackers"]]
        print(f"frames with the full body: {body.sum()} ({body.mean():.1%}); real VR frames: {(~body).sum()}")
        print("tracker coverage in the real VR episodes: " + ", ".join(f"{n} {mask[~body, k].mean():.1%}" for k, n in enumerate(names)))
        print(f"headset height (full-body frames): median {np.median(t[body, 0, 2]):.2f} m; pelvis tracker {np.median(t[body, 3, 2]):.2f} m")
        scales = defaultdict(list)
        for e in meta["episodes"]:
            if e.get("retarget_scale"):
                scales[e["source"]].append(e["retarget_scale"])
        print("retarget scale (canonical / source leg length): " + ", ".join(f"{s} {min(v):.2f}-{max(v):.2f}" for s, v in sorted(scales.items())))


if __name__ == "__main__":
    main()
