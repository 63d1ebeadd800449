"""Figures of a built dataset, as the dataset cards quote them.

python benchmarks/dataset_figures.py dog-mocap [--home ~/.cache/motionhub]
python benchmarks/dataset_figures.py human-vr-tracks
python benchmarks/dataset_figures.py icub-retargets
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
from hub.datasets.frames import read_frames  # noqa: E402
from hub.datasets.validate import validate_dataset  # noqa: E402
from hub.kinematics import pose_fk  # noqa: E402
from hub.skeleton import Skeleton  # noqa: E402
from hub.store import HubStore  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("name", choices=["dog-mocap", "human-vr-tracks", "icub-retargets"])
    parser.add_argument("--home", type=Path)
    parser.add_argument("--per-clip", action="store_true", help="icub-retargets: also a table per clip (not mirrored)")
    args = parser.parse_args()
    root = HubStore(args.home).existing_dataset_dir(DATASET_REPO_IDS[args.name])
    info = json.loads((root / "meta/info.json").read_text())
    meta = json.loads((root / MOTIONHUB_META_FILE).read_text())
    frames = read_frames(root)
    skeleton = Skeleton.from_json(root / "meta/skeleton.json")
    fps = info["fps"]
    print(
        f"dataset: {root}\nepisodes: {info['total_episodes']}, frames: {info['total_frames']}, fps: {fps}, "
        f"duration: {info['total_frames'] / fps / 60:.1f} min, tasks: {info['total_tasks']}"
    )
    report = validate_dataset(root)
    print(f"validate: {'OK' if report.ok else 'FAILED'}")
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
        frames_in: dict[str, float] = defaultdict(float)
        for e in meta["episodes"]:
            for behaviour, fraction in e["behaviours"].items():
                frames_in[behaviour] += fraction * e["frames"]
        print("| behaviour (per frame) | minutes |\n|---|---|")
        for behaviour, f in sorted(frames_in.items(), key=lambda kv: -kv[1]):
            print(f"| {behaviour} | {f / fps / 60:.2f} |")
        print("| source task (motion_imitation's name) -> task (measured) | episodes |\n|---|---|")
        pairs: dict[tuple[str, str], int] = defaultdict(int)
        for e in meta["episodes"]:
            pairs[(e["source_task"], e["task"])] += 1
        for (source, task), n in sorted(pairs.items()):
            print(f"| {source} -> {task} | {n} |")
        fk = pose_fk(skeleton, frames["observation.state"])[0]
        err = np.abs(fk - frames["observation.joint_positions"].reshape(len(fk), -1, 3)).max()
        traj = frames["observation.root_trajectory"]
        speed = np.hypot(traj[:, 3], traj[:, 4])
        print(f"FK of stored rotations vs stored positions: max {err:.2e} m")
        print(
            f"hips height (root-centric z): median {np.median(frames['observation.state'][:, -1]):.3f} m, "
            f"5-95 % {np.percentile(frames['observation.state'][:, -1], 5):.3f}-{np.percentile(frames['observation.state'][:, -1], 95):.3f} m"
        )
        print(f"planar speed: median {np.median(speed):.2f} m/s, 95th percentile {np.percentile(speed, 95):.2f} m/s")
        print(
            "foot contact fraction (LF, RF, LH, RH): "
            + ", ".join(f"{v:.2f}" for v in frames["observation.foot_contacts"].mean(axis=0))
        )
    elif args.name == "icub-retargets":
        icub_figures(root, meta, frames, report, args.per_clip)
    else:
        body = frames["reference.mask"].reshape(-1) > 0.5
        mask = frames["observation.tracker_mask"]
        t = frames["observation.trackers"].reshape(len(mask), 6, 9)
        names = [x["name"] for x in meta["trackers"]]
        print(f"frames with the full body: {body.sum()} ({body.mean():.1%}); real VR frames: {(~body).sum()}")
        print(
            "tracker coverage in the real VR episodes: "
            + ", ".join(f"{n} {mask[~body, k].mean():.1%}" for k, n in enumerate(names))
        )
        print(
            f"headset height (full-body frames): median {np.median(t[body, 0, 2]):.2f} m; pelvis tracker {np.median(t[body, 3, 2]):.2f} m"
        )
        scales = defaultdict(list)
        for e in meta["episodes"]:
            if e.get("retarget_scale"):
                scales[e["source"]].append(e["retarget_scale"])
        print(
            "retarget scale (canonical / source leg length): "
            + ", ".join(f"{s} {min(v):.2f}-{max(v):.2f}" for s, v in sorted(scales.items()))
        )


def icub_figures(root: Path, meta: dict, frames: dict, report, per_clip: bool) -> None:
    from hub.robots.icub import ADHERENT_JOINTS, ICub

    for name, ok, detail in report.checks[-4:]:
        print(f"{'PASS' if ok else 'FAIL'} {name}: {detail}")
    err = frames["retarget.orientation_error_deg"]
    print(
        f"link-orientation error over all matched links and frames: median {np.median(err):.1f} deg, p95 {np.percentile(err, 95):.1f} deg"
    )
    print("| link | median deg | p95 deg |\n|---|---|---|")
    for k, seg in enumerate(meta["orientation_targets"]):
        print(f"| {seg} | {np.median(err[:, k]):.1f} | {np.percentile(err[:, k], 95):.1f} |")
    failed = int((frames["retarget.ik_converged"] < 0.5).sum())
    print(f"IK not converged: {failed} of {len(err)} frames ({failed / len(err):.2%})")
    robot = ICub(root / meta["urdf"])
    joints = frames["observation.state"]
    span = (joints.max(axis=0) - joints.min(axis=0)) / (robot.upper - robot.lower)
    at_limit = ((joints <= robot.lower + 1e-4) | (joints >= robot.upper - 1e-4)).mean(axis=0)
    print(
        "joints most often at a limit: "
        + ", ".join(f"{ADHERENT_JOINTS[k]} {at_limit[k]:.1%}" for k in np.argsort(-at_limit)[:5])
    )
    print(f"share of the joint range used: median {np.median(span):.0%}")
    print(
        f"feet contacts: left {frames['observation.feet_contacts'][:, 0].mean():.1%}, right {frames['observation.feet_contacts'][:, 1].mean():.1%}, "
        f"double support {(frames['observation.feet_contacts'].sum(axis=1) == 2).mean():.1%}"
    )
    by_task = defaultdict(list)
    for e in meta["episodes"]:
        by_task[e["task"]].append(e)
    print(
        "| task | episodes | base height m (median) | robot speed m/s (median, range) | human speed m/s (median) | orientation error median / p95 deg |"
    )
    print("|---|---|---|---|---|---|")
    for task, eps in sorted(by_task.items()):
        speed = [e["walking_speed_mps"] for e in eps]
        print(
            f"| {task} | {len(eps)} | {np.median([e['base_height_m'] for e in eps]):.3f} | {np.median(speed):.2f} ({min(speed):.2f}-{max(speed):.2f}) | "
            f"{np.median([e['human_speed_mps'] for e in eps]):.2f} | {np.median([e['orientation_error_deg_median'] for e in eps]):.1f} / "
            f"{np.median([e['orientation_error_deg_p95'] for e in eps]):.1f} |"
        )
    if per_clip:
        print(
            "| clip | task | frames | base height m | robot speed m/s | human speed m/s | orientation error median / p95 deg |\n|---|---|---|---|---|---|---|"
        )
        for e in meta["episodes"]:
            if not e["mirrored"]:
                print(
                    f"| {e['clip']}{' ' + str(e['clip_frames_50hz']) if e['source'] == 'cmu-14' else ''} | {e['task']} | {e['frames']} | {e['base_height_m']:.3f} | "
                    f"{e['walking_speed_mps']:.2f} | {e['human_speed_mps']:.2f} | {e['orientation_error_deg_median']:.1f} / {e['orientation_error_deg_p95']:.1f} |"
                )


if __name__ == "__main__":
    main()
